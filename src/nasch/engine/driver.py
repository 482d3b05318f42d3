"""The drivers: warm-up and measurement of independent replicas, in parallel threads.

Each driver loop is written once, as an inlined function that takes the update kernel as a
first-class function (``step(rule, src, dst, vel, state, rbuf)``, :mod:`.update`). The
compiled entry points below bind one kernel each, so a run compiles the kernel of its rule
only (NaSch does not compile the braking-law or random-sequential kernels). They are spelled
out, one line each, because numba cannot cache a function that takes a kernel as an argument
or closes over one (its cache key would hold the kernel object's address).

An entry point advances one replica ``r`` and releases the GIL; :func:`for_replicas` runs
the replicas on a pool of threads. Nothing is reduced across replicas inside compiled code,
and each replica owns its generator and its slice of every accumulator, so the counts (hence
every estimate) are bit-identical whatever the number of threads. Accumulators have a
leading ``(replica, block)`` shape; step ``t`` of the measurement belongs to block
``t * blocks // steps``.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numba
import numpy as np

from ._jit import jit
from .measure import compute_gaps, measure_cars, measure_cells, measure_jams
from .update import (
    PARALLEL,
    PARALLEL_BY_VELOCITY,
    RANDOM_SEQUENTIAL,
    random_buffer_words,
    step_by_velocity,
    step_parallel,
    step_random_sequential,
)

__all__ = [
    "DRIVERS",
    "Drivers",
    "for_replicas",
    "private_buffer",
    "run_replicas",
    "run_spacetime",
    "run_until_stop",
]


@jit()
def private_buffer(words):
    """Return a buffer of ``words`` uint64 with a cache line of padding on each side.

    Small buffers of two threads can share a cache line (adjacent allocations, or adjacent
    rows of one array). The generator state and its output buffer are rewritten every 32
    cars, so sharing a line made two threads slower than one (false sharing, measured 0.75x).
    The padding keeps each thread's words on lines of its own.

    Parameters
    ----------
    words : int
        Length of the buffer.

    Returns
    -------
    ndarray of uint64, shape (words,)
        Uninitialised; a view into an allocation 8 words longer on each side.
    """
    return np.empty(words + 16, dtype=np.uint64)[8 : 8 + words]


# Copies are loops: numba's slice assignment compiles a shape check whose error message
# (string formatting) took 4 s of the first run's compilation.
@jit(inline="always")
def _load(config, r):
    """Replica ``r``'s positions, velocities and generator state, as private copies."""
    src = config.pos[r].copy()
    v = config.vel[r].copy()
    states = config.states
    state = private_buffer(states[r].size).reshape(states[r].shape)
    for a in range(states.shape[1]):
        for b in range(states.shape[2]):
            state[a, b] = states[r, a, b]
    return src, np.empty_like(src), v, state, private_buffer(random_buffer_words())


@jit(inline="always")
def _store(config, r, src, v, state):
    """Write replica ``r``'s configuration and generator state back into ``config``."""
    states = config.states
    for a in range(states.shape[1]):
        for b in range(states.shape[2]):
            states[r, a, b] = state[a, b]
    for i in range(src.shape[0]):
        config.pos[r, i] = src[i]
        config.vel[r, i] = v[i]


@jit(inline="always")
def _no_cells(pos, vel, length, shift_acc, vmax, cells, corr, clusters, size, base):
    """Do nothing: the cell pass of a run that measures no correlations and no clusters."""


@jit(inline="always")
def _measure(step, cell_pass, config, rule, plan, counters, r, warmup, t0, t1):
    """Advance replica ``r`` ``warmup`` steps, then measure steps ``t0 <= t < t1``.

    Parameters
    ----------
    step : compiled function
        The update kernel, ``step(rule, src, dst, vel, state, rbuf) -> (crossed, moved)``.
    cell_pass : compiled function
        :func:`measure_cells` (the plan's ``do_cells``), else :func:`_no_cells`, so that a
        run without cell observables does not compile that pass.
    config : Config
        ``pos``/``vel`` (replicas, cars) hold the configurations and receive the new ones;
        ``states`` advance in place; ``last`` (replicas,) carries the step of the last
        detector passage (-1: none yet) from one segment to the next.
    rule : Rule
    plan : Plan
        What to measure; ``plan.steps`` is the length of the whole measurement (it fixes
        the blocks), so a run can be made in segments.
    counters : Counters
        Accumulators, added to.
    r, warmup, t0, t1 : int

    Notes
    -----
    Every step: ``moved`` (cells travelled by all cars), ``crossings`` and ``time_headway``
    (steps between successive cars passing the bond between cell ``length - 1`` and cell 0;
    the last bin counts longer ones) with ``headway_steps``, their sum (unclipped). Every
    ``every``-th step (counted in ``samples``): ``hist``/``pairs`` (:func:`measure_cars`;
    ``hist`` of width 1 when gaps are not wanted), :func:`measure_jams` if ``do_jams``,
    ``cell_pass``.
    """
    # By name: a counter added to Counters does not shift the others.
    moved, hist, pairs = counters.moved, counters.hist, counters.pairs
    crossings, time_headway = counters.crossings, counters.time_headway
    headway_steps, jams, jam_dist = counters.headway_steps, counters.jams, counters.jam_distances
    samples, corr, clusters = counters.samples, counters.corr, counters.clusters
    length, vmax = rule.length, rule.vmax
    steps, every = plan.steps, plan.every
    do_jams, do_cells, shift_acc = plan.do_jams, plan.do_cells, plan.shift_acc
    cluster_size, cluster_base = plan.cluster_size, plan.cluster_base
    blocks = hist.shape[1]
    tmax = time_headway.shape[2] - 1
    pad = max(corr.shape[2] - 1, cluster_size - 1, 0)
    src, dst, v, state, rbuf = _load(config, r)
    cells = np.zeros(length + pad if do_cells else 1, dtype=np.int64)
    gaps = np.empty_like(src)
    idx = np.empty_like(src)
    sub = np.zeros((4, max(jams.shape[2], jam_dist.shape[2])), dtype=np.int64)
    for _ in range(warmup):
        step(rule, src, dst, v, state, rbuf)
        src, dst = dst, src
    prev = config.last[r]
    for t in range(t0, t1):
        b = t * blocks // steps
        c, m = step(rule, src, dst, v, state, rbuf)
        src, dst = dst, src
        moved[r, b] += m
        if c > 0:
            crossings[r, b] += c
            if prev >= 0:
                time_headway[r, b, min(t - prev, tmax)] += 1
                headway_steps[r, b] += t - prev
            prev = t
        if t % every == 0:
            samples[r, b] += 1
            compute_gaps(src, length, gaps)
            pairs[r, b] += measure_cars(gaps, v, hist[r, b])
            if do_jams:
                measure_jams(gaps, src, v, length, jams[r, b], jam_dist[r, b], idx, sub)
            cell_pass(
                src, v, length, shift_acc, vmax, cells, corr[r, b], clusters[r, b],
                cluster_size, cluster_base,
            )  # fmt: skip
    config.last[r] = prev
    _store(config, r, src, v, state)


@jit(inline="always")
def _spacetime(step, config, rule, warmup, out):
    """Warm up replica 0 of ``config``, then record ``out.shape[0]`` steps of it.

    ``out[t, x]`` = velocity or -1 (empty). Row 0 is the configuration after the warm-up;
    each later row one step of ``rule`` on. ``config`` receives the final state.
    """
    src, dst, v, state, rbuf = _load(config, 0)
    for _ in range(warmup):
        step(rule, src, dst, v, state, rbuf)
        src, dst = dst, src
    for t in range(out.shape[0]):
        if t > 0:
            step(rule, src, dst, v, state, rbuf)
            src, dst = dst, src
        out[t, :] = -1
        for i in range(src.shape[0]):
            out[t, src[i]] = v[i]
    _store(config, 0, src, v, state)


@jit(inline="always")
def _until_stop(step, config, rule, r, t0, t1, first):
    """Run steps ``t0 <= t < t1`` of replica ``r`` while it has had no car at rest.

    ``first`` (int64, replicas): the number of steps after which a car first had velocity 0
    (0: already in the initial configuration, checked at ``t0 == 0``), -1 while none has.
    A replica with ``first >= 0`` is left as it is; the others advance until a car stops
    or ``t1`` is reached, so a run can be made in segments (the free-flow lifetime).
    """
    if first[r] >= 0:
        return
    src, dst, v, state, rbuf = _load(config, r)
    if t0 == 0 and src.shape[0] > 0 and v.min() == 0:
        first[r] = 0
    t = t0
    while first[r] < 0 and t < t1:
        step(rule, src, dst, v, state, rbuf)
        src, dst = dst, src
        t += 1
        if v.min() == 0:
            first[r] = t
    _store(config, r, src, v, state)


# The entry points: one per driver loop and kernel (see the module docstring for why).
@jit(nogil=True)
def _measure_parallel(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_parallel, _no_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _measure_cells_parallel(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_parallel, measure_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _measure_by_velocity(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_by_velocity, _no_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _measure_cells_by_velocity(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_by_velocity, measure_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _measure_random_sequential(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_random_sequential, _no_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _measure_cells_random_sequential(config, rule, plan, counters, r, warmup, t0, t1):
    _measure(step_random_sequential, measure_cells, config, rule, plan, counters, r, warmup, t0, t1)


@jit(nogil=True)
def _spacetime_parallel(config, rule, warmup, out):
    _spacetime(step_parallel, config, rule, warmup, out)


@jit(nogil=True)
def _spacetime_by_velocity(config, rule, warmup, out):
    _spacetime(step_by_velocity, config, rule, warmup, out)


@jit(nogil=True)
def _spacetime_random_sequential(config, rule, warmup, out):
    _spacetime(step_random_sequential, config, rule, warmup, out)


@jit(nogil=True)
def _until_stop_parallel(config, rule, r, t0, t1, first):
    _until_stop(step_parallel, config, rule, r, t0, t1, first)


@jit(nogil=True)
def _until_stop_by_velocity(config, rule, r, t0, t1, first):
    _until_stop(step_by_velocity, config, rule, r, t0, t1, first)


@jit(nogil=True)
def _until_stop_random_sequential(config, rule, r, t0, t1, first):
    _until_stop(step_random_sequential, config, rule, r, t0, t1, first)


class Drivers(NamedTuple):
    """One update kernel and the compiled entry points that run it."""

    step: Callable  # the kernel: step(rule, src, dst, vel, state, rbuf) -> (crossed, moved)
    measure: Callable  # without the cell pass (plan.do_cells false)
    measure_cells: Callable  # with it
    spacetime: Callable
    until_stop: Callable


#: The driver table: ``Rule.scheme`` (a kernel id of :mod:`.update`) -> its entry points.
DRIVERS: dict[int, Drivers] = {
    PARALLEL: Drivers(
        step_parallel,
        _measure_parallel,
        _measure_cells_parallel,
        _spacetime_parallel,
        _until_stop_parallel,
    ),
    PARALLEL_BY_VELOCITY: Drivers(
        step_by_velocity,
        _measure_by_velocity,
        _measure_cells_by_velocity,
        _spacetime_by_velocity,
        _until_stop_by_velocity,
    ),
    RANDOM_SEQUENTIAL: Drivers(
        step_random_sequential,
        _measure_random_sequential,
        _measure_cells_random_sequential,
        _spacetime_random_sequential,
        _until_stop_random_sequential,
    ),
}


def for_replicas(call: Callable[[int], None], replicas: int) -> None:
    """Run ``call(r)`` for every replica ``r``, on numba's current number of threads.

    ``call`` is a compiled entry point that releases the GIL, so the threads run in
    parallel. Replicas are independent, so the order in which threads take them does not
    change any result.

    Parameters
    ----------
    call : callable
        ``call(r)`` advances replica ``r``.
    replicas : int
        Number of replicas; at most this many threads run.

    Raises
    ------
    Exception
        The first exception any replica's call raised, re-raised here.
    """
    threads = min(numba.get_num_threads(), replicas)
    if threads <= 1:
        for r in range(replicas):
            call(r)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        # list(): re-raise the first exception of any replica here.
        list(pool.map(call, range(replicas)))


def run_replicas(config, rule, plan, counters, warmup, t0, t1) -> None:
    """Advance every replica ``warmup`` steps, then measure steps ``t0 <= t < t1``.

    Arguments as for :func:`_measure` (one call covers all replicas of ``config``).

    Parameters
    ----------
    config : Config
        ``pos``/``vel`` (replicas, cars) hold the configurations and receive the new ones;
        ``states`` advance in place; ``last`` (replicas,) carries the step of the last
        detector passage (-1: none yet) from one segment to the next.
    rule : Rule
        The update kernel and its parameters (:func:`.update.make_rule`).
    plan : Plan
        What to measure; ``plan.steps`` is the length of the whole measurement (it fixes
        the blocks), so a run can be made in segments.
    counters : Counters
        Accumulators, added to.
    warmup : int
        Unmeasured steps before the measured ones.
    t0, t1 : int
        The measured steps ``t0 <= t < t1`` of the whole measurement.
    """
    drivers = DRIVERS[rule.scheme]
    measure = drivers.measure_cells if plan.do_cells else drivers.measure
    for_replicas(
        lambda r: measure(config, rule, plan, counters, r, warmup, t0, t1), config.pos.shape[0]
    )


def run_spacetime(config, rule, warmup, out) -> None:
    """Warm up replica 0 of ``config``, then record ``out.shape[0]`` steps of it.

    ``out[t, x]`` (int32) = velocity or -1 (empty). Row 0 is the configuration after the
    warm-up; each later row one step of ``rule`` on. ``config`` receives the final state.

    Parameters
    ----------
    config : Config
        Replica 0 is the ring recorded.
    rule : Rule
        The update kernel and its parameters.
    warmup : int
        Steps run before row 0.
    out : ndarray of int32, shape (steps, length)
        Receives the diagram.
    """
    DRIVERS[rule.scheme].spacetime(config, rule, warmup, out)


def run_until_stop(config, rule, t0, t1, first) -> None:
    """Run steps ``t0 <= t < t1`` of every replica that has had no car at rest so far.

    Parameters
    ----------
    config : Config
        The replicas' rings, advanced in place.
    rule : Rule
        The update kernel and its parameters.
    t0, t1 : int
        The steps to run, of the whole run (a run can be made in segments).
    first : ndarray of int64, shape (replicas,)
        The number of steps after which a car first had velocity 0 (0: already in the
        initial configuration, checked at ``t0 == 0``), -1 while none has; set here.
    """
    until_stop = DRIVERS[rule.scheme].until_stop
    for_replicas(lambda r: until_stop(config, rule, r, t0, t1, first), config.pos.shape[0])
