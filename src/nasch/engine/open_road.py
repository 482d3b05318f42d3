"""The open road: one parallel update with an entrance and an exit, and its replica driver.

Cells ``0 .. length - 1``; cars drive towards larger cells. A road holds a varying number of
cars, so each replica keeps them in buffers of capacity ``length``: ``pos[:n]`` (int32,
increasing: car ``i + 1`` is ahead of car ``i``, car ``n - 1`` is the front car, the one
nearest the exit) and ``vel[:n]``, with ``n = count[r]``.

One step, every decision taken from the configuration at the start of the step:

* **entrance**: if cell 0 is empty, a car enters it with probability ``alpha``, with
  velocity ``vmax`` (after the moves: it stands in cell 0 at the end of the step);
* **bulk**: every car but the front one applies R1-R4 against the car ahead, as on a ring;
* **exit**: the front car accelerates, ``u = min(v + 1, vmax)`` (nothing ahead on the
  road). If ``x + u >= length`` it can reach beyond the last cell: with probability
  ``beta`` it leaves (no braking: leaving replaces its move); otherwise the exit acts as a
  car at rest just beyond the road, ``u = length - 1 - x``, then R3 and R4 as usual. If
  ``x + u < length`` it brakes (R3) and moves as any car.

At ``vmax = 1`` this is exactly the exactly solved model: a car in cell ``length - 1``
leaves with probability ``beta`` and stays otherwise; every other car hops to an empty
next cell with probability ``1 - p``; a car enters an empty cell 0 with probability
``alpha`` (``docs/simulation.md``, "Open roads").

Random numbers: per step one generator step first for the boundary (32-bit number 0 for the
entrance, 1 for the exit), then one per car as :func:`.update.advance` draws them (a block
of :data:`.update.BLOCK` cars per generator step; none for ``p`` = 0 or 1). A probability
is realised as ``u < threshold`` with an int64 threshold, ``0`` never and ``2**32`` always.

A braking law ``p_v`` (:data:`MODE_LAW`) draws the numbers of MODE_RANDOM, one per car, also
where some ``p_v`` are 0 or 1; a car brakes when its number is below ``thresholds[v]``, ``v``
its velocity at the start of the step (``vsrc``, the cells it moved in the previous step).
A car that enters has velocity ``vmax`` after the step, so in its first step on the road it
brakes with probability ``p_vmax``, as a car that arrived at full speed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._jit import jit
from .driver import for_replicas, private_buffer
from .rng import step_lanes
from .update import (
    BLOCK,
    MODE_ALWAYS,
    MODE_RANDOM,
    brake_mode,
    random_buffer_words,
    two_thresholds,
)

__all__ = [
    "MODE_LAW",
    "OpenConfig",
    "OpenCounters",
    "OpenPlan",
    "OpenRule",
    "advance_open",
    "allocate_open_counters",
    "make_open_rule",
    "probability_threshold",
    "run_open",
]


#: Kernel mode of a braking law that depends on the velocity (beside :data:`.update.MODE_NEVER`,
#: :data:`.update.MODE_ALWAYS` and :data:`.update.MODE_RANDOM` of a constant one).
MODE_LAW = 3


class OpenConfig(NamedTuple):
    """The state of ``replicas`` open roads, updated in place by :func:`run_open`."""

    pos: np.ndarray  # int32 (replicas, length): pos[r, :count[r]] increasing cells
    vel: np.ndarray  # int32 (replicas, length)
    count: np.ndarray  # int64 (replicas,): cars on the road
    states: np.ndarray  # uint64 (replicas, 4, LANES)
    last: np.ndarray  # int64 (replicas,): step of the last exit, -1: none yet


class OpenRule(NamedTuple):
    """The open-road update (see :func:`make_open_rule`)."""

    length: int
    vmax: int
    mode: int  # MODE_NEVER (p = 0), MODE_ALWAYS (p = 1), MODE_RANDOM or MODE_LAW (p_v)
    threshold: int  # brake when the car's number is below this (MODE_RANDOM)
    enter: int  # int64 threshold of alpha: 0 never, 2**32 always
    leave: int  # int64 threshold of beta
    thresholds: np.ndarray  # int64 (vmax + 1,): threshold of p_v by the velocity before R1


class OpenPlan(NamedTuple):
    """What :func:`run_open` measures."""

    steps: int  # length of the whole measurement; step t belongs to block t*blocks//steps
    every: int  # the profiles every every-th step


class OpenCounters(NamedTuple):
    """int64 accumulators of shape ``(replicas, blocks, ...)``."""

    exits: np.ndarray  # cars that left, every step
    entries: np.ndarray  # cars that entered, every step
    car_steps: np.ndarray  # sum over steps of the cars on the road (car-updates)
    occupation: np.ndarray  # (length,): cars in cell x, every every-th step
    speed: np.ndarray  # (length,): sum of the velocities of the cars in cell x, sampled
    samples: np.ndarray  # steps at which the profiles were measured
    time_headway: np.ndarray  # (T + 1,): steps between successive exits, last bin ">= T"


def probability_threshold(prob: float) -> int:
    """Return the threshold below which a uniform 32-bit ``u`` has probability ``prob``.

    Parameters
    ----------
    prob : float
        A probability in [0, 1].

    Returns
    -------
    int
        ``threshold`` with ``u < threshold`` of probability ``prob``; 0 and 1 are exact
        (``0`` never, ``2**32`` always).
    """
    if prob >= 1.0:
        return 2**32
    return int(min(max(round(prob * 2.0**32), 0), 2**32 - 1))


def make_open_rule(
    vmax: int, p: float | tuple[float, ...], length: int, alpha: float, beta: float
) -> OpenRule:
    """Make the rule of one open road for the compiled kernels.

    ``p`` is one number (NaSch: :data:`.update.MODE_NEVER`, :data:`.update.MODE_ALWAYS` or
    :data:`.update.MODE_RANDOM`, exactly the kernel of a constant law) or a braking law
    ``p_0..p_vmax`` that depends on the velocity (:data:`MODE_LAW`: ``thresholds[v]`` from
    ``p_v``, 0 and ``2**32`` exact, and one random number per car as in MODE_RANDOM).

    Parameters
    ----------
    vmax : int
        Maximum velocity.
    p : float or tuple of float
        Braking probability, or a braking law of ``vmax + 1`` values (a constant one runs
        as its one number).
    length : int
        Cells of the road.
    alpha, beta : float
        Entrance and exit probabilities per step.

    Returns
    -------
    OpenRule
        The mode and thresholds of the braking, and the entrance and exit thresholds.

    Raises
    ------
    ValueError
        If a law that depends on the velocity does not have ``vmax + 1`` values.
    """
    if isinstance(p, tuple | list | np.ndarray) and len(set(p)) > 1:
        if len(p) != vmax + 1:
            raise ValueError(f"a braking law needs vmax + 1 = {vmax + 1} values, got {len(p)}")
        thresholds = np.array([probability_threshold(q) for q in p], dtype=np.int64)
        mode, threshold = MODE_LAW, 0
    else:
        p = float(p[0]) if isinstance(p, tuple | list | np.ndarray) else float(p)
        mode = brake_mode(p)
        threshold = probability_threshold(p) if mode == MODE_RANDOM else 0
        thresholds = np.full(vmax + 1, threshold, dtype=np.int64)
    return OpenRule(
        length=int(length),
        vmax=int(vmax),
        mode=int(mode),
        threshold=threshold,
        enter=probability_threshold(alpha),
        leave=probability_threshold(beta),
        thresholds=thresholds,
    )


def allocate_open_counters(replicas: int, blocks: int, length: int, hist_max: int) -> OpenCounters:
    """Allocate zeroed counters for :func:`run_open`.

    Parameters
    ----------
    replicas, blocks : int
        The leading shape ``(replicas, blocks)`` of every counter.
    length : int
        Cells of the road: the length of the profiles.
    hist_max : int
        Largest time headway kept; the last bin counts longer ones too.

    Returns
    -------
    OpenCounters
        int64 counters, all zero.
    """

    def z(*shape):
        return np.zeros((replicas, blocks, *shape), dtype=np.int64)

    return OpenCounters(
        exits=z(),
        entries=z(),
        car_steps=z(),
        occupation=z(length),
        speed=z(length),
        samples=z(),
        time_headway=z(hist_max + 1),
    )


@jit(inline="always")
def _open_car(x, nxt, v, vmax, brake):
    """R1-R4 for a car at ``x`` with the car ahead at ``nxt``; int32 scalars (as ``_car``)."""
    i32 = np.int32
    g = i32(nxt - x - i32(1))
    v = i32(min(i32(v + i32(1)), vmax, g))
    v = i32(v - i32(brake & (v > 0)))
    return i32(x + v), v


# uint64 indices, as in update._random_range: the loop then vectorises.
@jit(inline="always")
def _bulk_random(src, dst, vsrc, vdst, r32, a, hi, off, vmax, threshold):
    moved = 0
    one = np.uint64(1)
    ua = np.uint64(a)
    uo = np.uint64(off)
    vm = np.int32(vmax)
    th = np.uint32(threshold)
    for i in range(ua, np.uint64(hi)):
        y, v = _open_car(src[i], src[i + one], vsrc[i], vm, r32[i - ua] < th)
        dst[i + uo] = y
        vdst[i + uo] = v
        moved += v
    return moved


@jit(inline="always")
def _bulk_law(src, dst, vsrc, vdst, r32, a, hi, off, vmax, thresholds):
    """:func:`_bulk_random` with the threshold of each car's velocity before R1 (any law)."""
    moved = 0
    one = np.uint64(1)
    ua = np.uint64(a)
    uo = np.uint64(off)
    vm = np.int32(vmax)
    for i in range(ua, np.uint64(hi)):
        v0 = vsrc[i]
        # int64: the thresholds run from 0 (never) to 2**32 (always), exactly.
        brake = np.int64(r32[i - ua]) < thresholds[np.uint64(v0)]
        y, v = _open_car(src[i], src[i + one], v0, vm, brake)
        dst[i + uo] = y
        vdst[i + uo] = v
        moved += v
    return moved


@jit(inline="always")
def _bulk_interval(src, dst, vsrc, vdst, r32, a, hi, off, vmax, two):
    """:func:`_bulk_law` for a law of two thresholds, one on an interval of velocities.

    ``two`` is that of :func:`.update.two_thresholds` (VDR, cruise control): a select, not
    a gather, as the ring's ``_interval_range``.
    """
    moved = 0
    one = np.uint64(1)
    ua = np.uint64(a)
    uo = np.uint64(off)
    vm = np.int32(vmax)
    lo = np.int32(two[0])
    width = np.uint32(two[1])
    t_in = np.uint32(two[2])
    t_out = np.uint32(two[3])
    for i in range(ua, np.uint64(hi)):
        v0 = vsrc[i]
        th = t_in if np.uint32(v0 - lo) <= width else t_out
        y, v = _open_car(src[i], src[i + one], v0, vm, r32[i - ua] < th)
        dst[i + uo] = y
        vdst[i + uo] = v
        moved += v
    return moved


@jit()
def _bulk_by_velocity(src, dst, vsrc, vdst, n, off, rule, state, rbuf):
    """Update cars ``0 .. n - 2`` under a braking law, block by block as MODE_RANDOM draws.

    Returns the cells they moved and whether the front car brakes (its number, its
    ``p_v``).
    """
    r32 = rbuf.view(np.uint32)
    vmax = rule.vmax
    thresholds = rule.thresholds
    two = two_thresholds(thresholds)
    full = (n - 1) // BLOCK
    moved = 0
    # Two loops, not one with the choice inside (as the ring's advance_by_velocity): LLVM
    # then vectorises both.
    if two[1] >= 0:
        for blk in range(full):
            step_lanes(state, rbuf, 0)
            a = blk * BLOCK
            moved += _bulk_interval(src, dst, vsrc, vdst, r32, a, a + BLOCK, off, vmax, two)
        step_lanes(state, rbuf, 0)
        a = full * BLOCK
        moved += _bulk_interval(src, dst, vsrc, vdst, r32, a, n - 1, off, vmax, two)
    else:
        for blk in range(full):
            step_lanes(state, rbuf, 0)
            a = blk * BLOCK
            moved += _bulk_law(src, dst, vsrc, vdst, r32, a, a + BLOCK, off, vmax, thresholds)
        step_lanes(state, rbuf, 0)
        a = full * BLOCK
        moved += _bulk_law(src, dst, vsrc, vdst, r32, a, n - 1, off, vmax, thresholds)
    brake = np.int64(r32[n - 1 - a]) < thresholds[vsrc[n - 1]]
    return moved, brake


@jit(inline="always")
def _bulk_fixed(src, dst, vsrc, vdst, hi, off, vmax, always):
    moved = 0
    one = np.uint64(1)
    uo = np.uint64(off)
    vm = np.int32(vmax)
    for i in range(np.uint64(0), np.uint64(hi)):
        y, v = _open_car(src[i], src[i + one], vsrc[i], vm, always)
        dst[i + uo] = y
        vdst[i + uo] = v
        moved += v
    return moved


@jit()
def advance_open(src, dst, vsrc, vdst, n, rule, state, rbuf):
    """Run one parallel step of an open road: ``src``/``vsrc[:n]`` -> ``dst``/``vdst[:n_new]``.

    Parameters
    ----------
    src, dst : ndarray of int32, shape (length,)
        Old and new positions (distinct buffers; the first ``n`` entries of ``src`` hold
        the cars, increasing).
    vsrc, vdst : ndarray of int32, shape (length,)
        Old and new velocities (the new ones: cells moved in this step; ``vmax`` for a car
        that entered).
    n : int
        Cars on the road at the start of the step.
    rule : OpenRule
        The road's update (:func:`make_open_rule`).
    state : ndarray of uint64, shape (4, LANES)
        Generator state, advanced in place.
    rbuf : ndarray of uint64, shape (random_buffer_words(),)
        Scratch space.

    Returns
    -------
    n_new, exited, entered, moved : int
        Cars after the step, cars that left (0 or 1), entered (0 or 1), cells moved on the
        road by the cars that stayed.
    """
    r32 = rbuf.view(np.uint32)
    step_lanes(state, rbuf, 0)  # the boundary's two numbers
    u_enter = np.int64(r32[0])
    u_leave = np.int64(r32[1])
    length = rule.length
    vmax = rule.vmax
    mode = rule.mode
    threshold = rule.threshold
    off = 0
    if (n == 0 or src[0] > 0) and u_enter < rule.enter:
        off = 1
        dst[0] = 0
        vdst[0] = vmax
    if n == 0:
        return off, 0, off, 0
    # Cars 0 .. n - 2 see the car ahead in src[i + 1]; car n - 1 is the front car.
    if mode == MODE_RANDOM:
        full = (n - 1) // BLOCK  # whole blocks without the front car
        moved = 0
        for blk in range(full):
            step_lanes(state, rbuf, 0)
            a = blk * BLOCK
            moved += _bulk_random(src, dst, vsrc, vdst, r32, a, a + BLOCK, off, vmax, threshold)
        step_lanes(state, rbuf, 0)
        a = full * BLOCK
        moved += _bulk_random(src, dst, vsrc, vdst, r32, a, n - 1, off, vmax, threshold)
        brake = np.int64(r32[n - 1 - a]) < threshold
    elif mode == MODE_LAW:
        moved, brake = _bulk_by_velocity(src, dst, vsrc, vdst, n, off, rule, state, rbuf)
    else:
        moved = _bulk_fixed(src, dst, vsrc, vdst, n - 1, off, vmax, mode == MODE_ALWAYS)
        brake = mode == MODE_ALWAYS
    x = src[n - 1]
    u = min(vsrc[n - 1] + 1, vmax)
    if x + u >= length:
        if u_leave < rule.leave:
            return off + n - 1, 1, off, moved
        u = length - 1 - x  # the closed exit: a car at rest beyond the road
    if brake and u > 0:
        u -= 1
    dst[off + n - 1] = x + u
    vdst[off + n - 1] = u
    return off + n, 0, off, moved + u


def run_open(config, rule, plan, counters, warmup, t0, t1) -> None:
    """Advance every open road ``warmup`` steps, then measure steps ``t0 <= t < t1``.

    Every step: exits, entries, the cars on the road and the time headway between successive
    exits. Every ``plan.every``-th step (counted in ``samples``): the cars and the sum of
    their velocities in every cell (after the move). Replicas run on threads
    (:func:`.driver.for_replicas`) without any reduction across them, so the counts do not
    depend on the number of threads.

    Parameters
    ----------
    config : OpenConfig
        The roads, advanced in place; ``last`` carries the step of the last exit (-1: none
        yet) from one segment to the next.
    rule : OpenRule
        The road's update (:func:`make_open_rule`).
    plan : OpenPlan
        ``steps`` (the length of the whole measurement, which fixes the blocks) and
        ``every``.
    counters : OpenCounters
        Accumulators, added to.
    warmup : int
        Unmeasured steps before the measured ones.
    t0, t1 : int
        The measured steps ``t0 <= t < t1`` of the whole measurement.
    """
    for_replicas(
        lambda r: _run_one(config, rule, plan, counters, r, warmup, t0, t1), config.pos.shape[0]
    )


@jit(nogil=True)
def _run_one(config, rule, plan, counters, r, warmup, t0, t1):
    """Replica ``r`` of :func:`run_open`; releases the GIL."""
    exits, entries, car_steps, occupation, speed, samples, time_headway = counters
    steps, every = plan.steps, plan.every
    blocks = exits.shape[1]
    tmax = time_headway.shape[2] - 1
    src = config.pos[r].copy()
    dst = np.empty_like(src)
    vsrc = config.vel[r].copy()
    vdst = np.empty_like(vsrc)
    state = private_buffer(config.states[r].size).reshape(config.states[r].shape)
    # Loops, not slice assignments: see driver._load.
    for a in range(state.shape[0]):
        for b in range(state.shape[1]):
            state[a, b] = config.states[r, a, b]
    rbuf = private_buffer(random_buffer_words())
    n = config.count[r]
    for _ in range(warmup):
        n = advance_open(src, dst, vsrc, vdst, n, rule, state, rbuf)[0]
        src, dst = dst, src
        vsrc, vdst = vdst, vsrc
    prev = config.last[r]
    for t in range(t0, t1):
        b = t * blocks // steps
        n, out, inn, _ = advance_open(src, dst, vsrc, vdst, n, rule, state, rbuf)
        src, dst = dst, src
        vsrc, vdst = vdst, vsrc
        car_steps[r, b] += n
        entries[r, b] += inn
        if out > 0:
            exits[r, b] += 1
            if prev >= 0:
                time_headway[r, b, min(t - prev, tmax)] += 1
            prev = t
        if t % every == 0:
            samples[r, b] += 1
            occ = occupation[r, b]
            spd = speed[r, b]
            for i in range(n):
                occ[src[i]] += 1
                spd[src[i]] += vsrc[i]
    config.last[r] = prev
    for a in range(state.shape[0]):
        for b in range(state.shape[1]):
            config.states[r, a, b] = state[a, b]
    config.count[r] = n
    for i in range(src.shape[0]):
        config.pos[r, i] = src[i]
        config.vel[r, i] = vsrc[i]
