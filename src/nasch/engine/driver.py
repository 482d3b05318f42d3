"""The compiled driver: warm-up and measurement of independent replicas, in parallel.

Replicas run in a ``prange`` loop, each with its own configuration, generator state and
slice of every accumulator, and nothing is reduced across replicas inside the kernel: the
counts (hence every estimate) are bit-identical whatever the number of threads.
Accumulators have a leading ``(replica, block)`` shape; step ``t`` of the measurement
belongs to block ``t * blocks // steps``.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from ._jit import jit
from .measure import compute_gaps, measure_cars, measure_cells, measure_jams
from .update import random_buffer_words, step

__all__ = ["run_replicas", "run_spacetime", "run_until_stop"]


@jit()
def _private_buffer(words):
    """A buffer of ``words`` uint64 with a cache line of padding on each side.

    Small buffers of two threads can share a cache line (adjacent allocations, or adjacent
    rows of one array). The generator state and its output buffer are rewritten every 32
    cars, so sharing a line made two threads slower than one (false sharing, measured 0.75x).
    The padding keeps each thread's words on lines of its own.
    """
    return np.empty(words + 16, dtype=np.uint64)[8 : 8 + words]


@jit(parallel=True)
def run_replicas(config, rule, plan, counters, warmup, t0, t1):
    """Advance every replica ``warmup`` steps, then measure steps ``t0 <= t < t1``.

    Parameters
    ----------
    config : Config
        ``pos``/``vel`` (replicas, cars) hold the configurations and receive the new ones;
        ``states`` advance in place; ``last`` (replicas,) carries the step of the last
        detector passage (-1: none yet) from one segment to the next.
    rule : Rule
        The update, applied through :func:`.update.step`.
    plan : Plan
        What to measure; ``plan.steps`` is the length of the whole measurement (it fixes
        the blocks), so a run can be made in segments.
    counters : Counters
        Accumulators, added to.
    warmup, t0, t1 : int

    Notes
    -----
    Every step: ``moved`` (cells travelled by all cars), ``crossings`` and ``time_headway``
    (steps between successive cars passing the bond between cell ``length - 1`` and cell 0;
    the last bin counts longer ones) with ``headway_steps``, their sum (unclipped). Every
    ``every``-th step (counted in ``samples``): ``hist``/``pairs`` (:func:`measure_cars`;
    ``hist`` of width 1 when gaps are not wanted), :func:`measure_jams` if ``do_jams``,
    :func:`measure_cells` if ``do_cells``.
    """
    pos, vel, states, last = config
    # By name: a counter added to Counters does not shift the others.
    moved, hist, pairs = counters.moved, counters.hist, counters.pairs
    crossings, time_headway = counters.crossings, counters.time_headway
    headway_steps, jams, jam_dist = counters.headway_steps, counters.jams, counters.jam_distances
    samples, corr, clusters = counters.samples, counters.corr, counters.clusters
    length, vmax = rule.length, rule.vmax
    steps, every = plan.steps, plan.every
    do_jams, do_cells, shift_acc = plan.do_jams, plan.do_cells, plan.shift_acc
    cluster_size, cluster_base = plan.cluster_size, plan.cluster_base
    replicas = pos.shape[0]
    blocks = hist.shape[1]
    tmax = time_headway.shape[2] - 1
    pad = max(corr.shape[2] - 1, cluster_size - 1, 0)
    for r in prange(replicas):
        src = pos[r].copy()
        dst = np.empty_like(src)
        v = vel[r].copy()
        state = _private_buffer(states[r].size).reshape(states[r].shape)
        state[:] = states[r]
        rbuf = _private_buffer(random_buffer_words())
        cells = np.zeros(length + pad if do_cells else 1, dtype=np.int64)
        gaps = np.empty_like(src)
        idx = np.empty_like(src)
        sub = np.zeros((4, max(jams.shape[2], jam_dist.shape[2])), dtype=np.int64)
        for _ in range(warmup):
            step(rule, src, dst, v, state, rbuf)
            src, dst = dst, src
        prev = last[r]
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
                if do_cells:
                    measure_cells(
                        src, v, length, shift_acc, vmax, cells, corr[r, b], clusters[r, b],
                        cluster_size, cluster_base,
                    )  # fmt: skip
        last[r] = prev
        states[r] = state
        pos[r, :] = src
        vel[r, :] = v


@jit()
def run_spacetime(config, rule, warmup, out):
    """Warm up replica 0 of ``config``, then record ``out.shape[0]`` steps of it.

    ``out[t, x]`` = velocity or -1 (empty). Row 0 is the configuration after the warm-up;
    each later row one step of ``rule`` on. ``config`` receives the final state.
    """
    src = config.pos[0].copy()
    dst = np.empty_like(src)
    v = config.vel[0].copy()
    state = config.states[0]
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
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
    config.pos[0, :] = src
    config.vel[0, :] = v


@jit(parallel=True)
def run_until_stop(config, rule, t0, t1, first):
    """Steps ``t0 <= t < t1`` of every replica that has had no car at rest so far.

    ``first`` (int64, replicas): the number of steps after which a car first had velocity 0
    (0: already in the initial configuration, checked at ``t0 == 0``), -1 while none has.
    A replica with ``first >= 0`` is left as it is; the others advance until a car stops
    or ``t1`` is reached, so a run can be made in segments (the free-flow lifetime).
    """
    pos, vel, states, _ = config
    replicas = pos.shape[0]
    for r in prange(replicas):
        if first[r] >= 0:
            continue
        src = pos[r].copy()
        dst = np.empty_like(src)
        v = vel[r].copy()
        state = _private_buffer(states[r].size).reshape(states[r].shape)
        state[:] = states[r]
        rbuf = _private_buffer(random_buffer_words())
        if t0 == 0 and src.shape[0] > 0 and v.min() == 0:
            first[r] = 0
        t = t0
        while first[r] < 0 and t < t1:
            step(rule, src, dst, v, state, rbuf)
            src, dst = dst, src
            t += 1
            if v.min() == 0:
                first[r] = t
        states[r] = state
        pos[r, :] = src
        vel[r, :] = v
