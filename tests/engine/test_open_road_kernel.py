"""The open-road kernel: equality with the literal reference, invariants, the driver."""

from __future__ import annotations

import inspect

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.core.registry import CPUDispatcher

from kernel_helpers import FILLS, SEEDS, BlockStream, block_numbers, cells_of
from nasch.engine import open_road
from nasch.engine.open_road import (
    OPEN_DRIVERS,
    OpenPlan,
    advance_open,
    advance_open_by_velocity,
    advance_open_random_sequential,
    allocate_open_counters,
    empty_roads,
    road_capacity,
    road_cars,
    run_open,
)
from nasch.engine.rng import probability_threshold, seed_lanes
from nasch.engine.update import (
    MODE_ALWAYS,
    MODE_RANDOM,
    PARALLEL,
    PARALLEL_BY_VELOCITY,
    RANDOM_SEQUENTIAL,
    SCHEMES,
    make_rule,
    random_buffer_words,
)
from nasch.road import RoadParams
from reference import (
    reference_open_random_sequential_step,
    reference_open_step,
    reference_open_step_by_velocity,
)

KERNELS = {
    PARALLEL: advance_open,
    PARALLEL_BY_VELOCITY: advance_open_by_velocity,
    RANDOM_SEQUENTIAL: advance_open_random_sequential,
}


def _rule(vmax, p, length, alpha, beta, update="parallel"):
    road = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    return make_rule(road, update, alpha=alpha, beta=beta)


def _run_both(length, vmax, p, alpha, beta, steps, seed, fill=0.0, update="parallel", low=False):
    """Drive the kernel and the reference with the same numbers; yield each step.

    The cars start in the top slots of the buffers, or (``low``) from slot 0, so that the
    first entry moves them up (``_recentre``).
    """
    rng = np.random.default_rng(seed)
    n = round(fill * length)
    cap = road_capacity(length)
    pos = np.zeros(cap, dtype=np.int32)
    vel = np.zeros(cap, dtype=np.int32)
    s = 0 if low else cap - n
    pos[s : s + n] = np.sort(rng.choice(length, size=n, replace=False))
    vel[s : s + n] = rng.integers(0, vmax + 1, size=n)
    rule = _rule(vmax, p, length, alpha, beta, update)
    kernel = KERNELS[rule.scheme]
    state = seed_lanes(np.random.SeedSequence(seed))
    shadow = state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    occ = np.empty(length, dtype=np.int32)
    cells = cells_of(pos[s : s + n], vel[s : s + n], length)
    dst = np.empty_like(pos)
    for _ in range(steps):
        old = (pos[s : s + n].copy(), vel[s : s + n].copy())
        if rule.scheme == RANDOM_SEQUENTIAL:
            cells, ex, en = reference_open_random_sequential_step(
                cells, vmax, BlockStream(shadow), rule.thresholds.tolist(),
                rule.mode == MODE_RANDOM, rule.mode == MODE_ALWAYS, rule.enter, rule.leave,
            )  # fmt: skip
        else:
            u_enter, u_leave = (int(x) for x in block_numbers(shadow, 2))
            enter, leave = u_enter < rule.enter, u_leave < rule.leave
            if rule.scheme == PARALLEL_BY_VELOCITY:
                numbers = block_numbers(shadow, n) if n else np.zeros(0, dtype=np.uint32)
                cells, ex, en = reference_open_step_by_velocity(
                    cells, vmax, numbers, rule.thresholds, enter, leave
                )
            else:
                if rule.mode == MODE_RANDOM and n:
                    brake = block_numbers(shadow, n) < rule.thresholds[0]
                else:
                    brake = np.full(n, p == 1.0)
                cells, ex, en = reference_open_step(cells, vmax, brake, enter, leave)
        s_new, n_new, exited, entered = kernel(rule, pos, dst, vel, s, n, state, rbuf, occ)
        pos, dst = dst, pos
        assert (exited, entered) == (ex, en)
        assert n_new == n + entered - exited and 0 <= s_new and s_new + n_new <= cap
        x, v = pos[s_new : s_new + n_new].copy(), vel[s_new : s_new + n_new].copy()
        assert np.array_equal(cells_of(x, v, length), cells)
        yield old, n, x, v, exited, entered
        s, n = s_new, n_new
    assert np.array_equal(state, shadow)  # the same numbers drawn


@pytest.mark.parametrize(
    ("length", "vmax", "p", "alpha", "beta", "fill"),
    [
        (12, 1, 0.25, 0.6, 0.4, 0.0),
        (30, 1, 0.5, 0.9, 0.9, 0.5),
        (40, 3, 0.3, 0.7, 0.5, 0.3),
        (25, 5, 0.25, 1.0, 1.0, 0.0),
        (6, 5, 0.5, 0.5, 0.5, 0.5),  # the shortest road for vmax = 5
        (100, 2, 0.4, 0.8, 0.3, 0.9),  # several random-number blocks
        (70, 2, 0.4, 0.5, 0.6, 33 / 70),  # one block and the front car alone
        (20, 3, 0.0, 1.0, 1.0, 0.0),  # deterministic
        (20, 3, 1.0, 0.5, 0.5, 0.5),
        (20, 2, 0.5, 0.0, 0.5, 1.0),  # closed entrance, full road
        (20, 2, 0.5, 0.5, 0.0, 0.0),  # closed exit
    ],
)
def test_kernel_equals_reference_step_for_step(length, vmax, p, alpha, beta, fill):
    for _ in _run_both(length, vmax, p, alpha, beta, steps=80, seed=length + vmax, fill=fill):
        pass


@pytest.mark.parametrize(
    ("length", "vmax", "law", "alpha", "beta", "fill"),
    [
        (12, 1, (0.7, 0.2), 0.6, 0.4, 0.0),  # VDR at vmax = 1: whether the car moved
        (30, 2, (0.6, 0.1, 0.1), 0.9, 0.9, 0.5),  # VDR
        (40, 5, (0.5, 0.2, 0.2, 0.2, 0.2, 0.2), 1.0, 1.0, 0.0),  # VDR, entering cars
        (25, 3, (0.3, 0.3, 0.3, 0.0), 0.7, 0.5, 0.3),  # cruise control
        (100, 2, (0.6, 0.1, 0.1), 0.8, 0.3, 0.9),  # several random-number blocks
        (70, 2, (0.2, 0.5, 0.0), 0.5, 0.6, 33 / 70),  # three values: the table
        (20, 3, (1.0, 0.0, 0.0, 0.0), 0.5, 0.5, 0.5),  # p_v = 0 and 1 exact
        (20, 2, (0.5, 0.1, 1.0), 0.5, 0.0, 0.0),  # closed exit, p_vmax = 1
    ],
)
def test_kernel_with_a_braking_law_equals_reference_step_for_step(
    length, vmax, law, alpha, beta, fill
):
    params = RoadParams(vmax=vmax, p=law, length=length, alpha=alpha, beta=beta)
    assert params.velocity_dependent
    assert _rule(vmax, params.p, length, alpha, beta).scheme == PARALLEL_BY_VELOCITY
    moved_any = False
    for _, _, _, v, _, _ in _run_both(
        length, vmax, params.p, alpha, beta, steps=80, seed=length + vmax, fill=fill
    ):
        moved_any = moved_any or bool(np.any(v > 0))
    assert moved_any


@pytest.mark.parametrize("update", ["parallel", "random-sequential"])
@pytest.mark.parametrize("p", [0.3, (0.6, 0.1, 0.1)])
def test_cars_starting_low_in_the_buffer_are_moved_up_on_entry(update, p):
    # From slot 0 the first entry has no slot below the cars: they move to the top.
    steps = list(_run_both(30, 2, p, 1.0, 0.5, steps=60, seed=4, fill=0.4, update=update, low=True))
    assert sum(e for *_, e in steps) > 1


@pytest.mark.parametrize(
    ("length", "vmax", "p", "alpha", "beta", "fill"),
    [
        (12, 1, 0.25, 0.6, 0.4, 0.0),
        (30, 1, 0.5, 0.9, 0.9, 0.5),
        (40, 3, 0.3, 0.7, 0.5, 0.3),
        (6, 5, 0.5, 0.5, 0.5, 0.5),  # the shortest road for vmax = 5
        (100, 2, 0.4, 0.8, 0.3, 0.9),  # several blocks of numbers per step
        (20, 3, 0.0, 1.0, 1.0, 0.0),  # site choices only
        (20, 3, 1.0, 0.5, 0.5, 0.5),
        (20, 2, 0.5, 0.0, 0.5, 1.0),  # closed entrance, full road
        (20, 2, 0.5, 0.5, 0.0, 0.0),  # closed exit
        (25, 3, (0.3, 0.3, 0.3, 0.0), 0.7, 0.5, 0.3),  # cruise control
        (20, 3, (1.0, 0.0, 0.0, 0.0), 0.5, 0.5, 0.5),  # p_v = 0 and 1 exact
    ],
)
def test_random_sequential_kernel_equals_reference_step_for_step(
    length, vmax, p, alpha, beta, fill
):
    steps = list(
        _run_both(
            length, vmax, p, alpha, beta, steps=60, seed=length + vmax, fill=fill,
            update="random-sequential",
        )
    )  # fmt: skip
    assert _rule(vmax, p, length, alpha, beta, "random-sequential").scheme == RANDOM_SEQUENTIAL
    if alpha > 0 and beta > 0 and p != 1.0:  # at p = 1 a car at rest never moves again
        assert sum(e for *_, e in steps) > 0 and sum(x for *_, x, _ in steps) > 0


def test_a_constant_law_is_the_nasch_rule():
    params = RoadParams(vmax=2, p=[0.3, 0.3, 0.3], length=10, alpha=0.5, beta=0.5)
    assert params.p == 0.3 and not params.velocity_dependent
    a = _rule(2, params.p, 10, 0.5, 0.5)
    b = _rule(2, 0.3, 10, 0.5, 0.5)
    assert a.scheme == b.scheme == PARALLEL and a.mode == b.mode == MODE_RANDOM
    assert np.array_equal(a.thresholds, np.full(3, probability_threshold(0.3)))
    assert np.array_equal(a.thresholds, b.thresholds)


def test_the_ring_and_the_road_share_one_rule():
    # One encoding of the law: the road's rule is the ring's, with the two boundary
    # thresholds (exact at 0 and 1).
    from nasch.params import Params

    law = (0.6, 0.1, 1.0)
    ring = make_rule(Params(vmax=2, p=law, length=10, cars=3))
    road = _rule(2, law, 10, 1.0, 0.0)
    assert ring.scheme == road.scheme == PARALLEL_BY_VELOCITY
    assert np.array_equal(ring.thresholds, road.thresholds)
    assert (road.enter, road.leave) == (2**32, 0) and (ring.enter, ring.leave) == (0, 0)


@settings(max_examples=60, deadline=None)
@given(
    vmax=st.integers(1, 5),
    extra=st.integers(1, 30),
    p=st.sampled_from([0.0, 0.2, 0.5, 1.0]),
    alpha=st.sampled_from([0.0, 0.3, 1.0]),
    beta=st.sampled_from([0.0, 0.6, 1.0]),
    fill=FILLS,
    seed=SEEDS,
)
@pytest.mark.parametrize("update", ["parallel", "random-sequential"])
def test_one_update_invariants(vmax, extra, p, alpha, beta, fill, seed, update):
    length = vmax + extra
    for (x0, _), n, x, v, exited, entered in _run_both(
        length, vmax, p, alpha, beta, steps=4, seed=seed, fill=fill, update=update
    ):
        assert x.size == n + entered - exited  # cars change only by entries and exits
        assert np.all(np.diff(x) > 0)  # one car per cell, order kept
        assert np.all((x >= 0) & (x < length))
        assert np.all((v >= 0) & (v <= vmax))
        stay = x0[: n - exited]  # the front cars leave, the new ones enter at the rear
        if update == "parallel":
            assert entered <= 1 and exited <= 1
            assert np.array_equal(x[entered:] - stay, v[entered:])  # velocity = cells moved
            assert not entered or (x[0] == 0 and (n == 0 or x0[0] > 0))
        else:  # several elementary updates of one car: it moved at least its last move
            assert np.all(x[entered:] - stay >= 0)
            assert entered <= length + 1 and exited <= n + entered


def test_probability_threshold_is_exact_at_the_ends():
    assert probability_threshold(0.0) == 0 and probability_threshold(1.0) == 2**32
    assert probability_threshold(0.25) == 2**30


def _driver(replicas, length, threads, update="parallel", seed=5):
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        states = np.stack([seed_lanes(s) for s in np.random.SeedSequence(seed).spawn(replicas)])
        config = empty_roads(states, length)
        counters = allocate_open_counters(replicas, 2, length, 50)
        rule = _rule(2, 0.3, length, 0.6, 0.7, update)
        run_open(config, rule, OpenPlan(300, 3), counters, 0, 0, 150)
        run_open(config, rule, OpenPlan(300, 3), counters, 0, 150, 300)  # in two segments
        return config, counters
    finally:
        numba.set_num_threads(old)


@pytest.mark.parametrize("update", ["parallel", "random-sequential"])
def test_driver_counts_do_not_depend_on_threads_and_conserve_cars(update):
    c1, k1 = _driver(3, 40, 1, update)
    c2, k2 = _driver(3, 40, min(2, numba.config.NUMBA_NUM_THREADS), update)
    for a, b in zip((*c1, *k1), (*c2, *k2), strict=True):
        assert np.array_equal(a, b)
    # From the empty road: the cars on it are the entries minus the exits.
    assert np.array_equal(c1.count, k1.entries.sum(axis=1) - k1.exits.sum(axis=1))
    assert np.all(c1.count > 0) and np.all(k1.exits.sum(axis=1) > 0)
    for r in range(3):
        x, v = road_cars(c1, r)
        assert x.size == c1.count[r] and np.all(np.diff(x) > 0) and np.all(v <= 2)
    if update == "parallel":
        assert np.all(k1.time_headway[:, :, 0] == 0)  # two exits are at least one step apart


def test_every_scheme_has_an_open_road_driver():
    assert set(OPEN_DRIVERS) == set(SCHEMES.values()) | {PARALLEL_BY_VELOCITY}


def test_compiled_signatures_stay_small():
    sizes = {
        name: len(inspect.signature(f.py_func).parameters)
        for name, f in vars(open_road).items()
        if isinstance(f, CPUDispatcher)
    }
    assert sizes and max(sizes.values()) <= 12, sizes
    assert len(inspect.signature(run_open).parameters) <= 10
