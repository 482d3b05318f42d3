"""The open-road kernel: equality with the literal reference, invariants, the driver."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.core.registry import CPUDispatcher

from kernel_helpers import FILLS, SEEDS, block_numbers, cells_of
from nasch.engine import open_road
from nasch.engine.open_road import (
    MODE_LAW,
    OpenConfig,
    OpenPlan,
    advance_open,
    allocate_open_counters,
    make_open_rule,
    probability_threshold,
    run_open,
)
from nasch.engine.rng import seed_lanes
from nasch.engine.update import MODE_RANDOM, random_buffer_words
from nasch.road import RoadParams
from reference import reference_open_step, reference_open_step_by_velocity


def _run_both(length, vmax, p, alpha, beta, steps, seed, fill=0.0):
    """Drive the kernel and the reference with the same numbers; yield each step."""
    rng = np.random.default_rng(seed)
    n = round(fill * length)
    pos = np.zeros(length, dtype=np.int32)
    vel = np.zeros(length, dtype=np.int32)
    pos[:n] = np.sort(rng.choice(length, size=n, replace=False))
    vel[:n] = rng.integers(0, vmax + 1, size=n)
    rule = make_open_rule(vmax, p, length, alpha, beta)
    state = seed_lanes(np.random.SeedSequence(seed))
    shadow = state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    cells = cells_of(pos[:n], vel[:n], length)
    dst, vdst = np.empty_like(pos), np.empty_like(vel)
    for _ in range(steps):
        u_enter, u_leave = (int(x) for x in block_numbers(shadow, 2))
        enter, leave = u_enter < rule.enter, u_leave < rule.leave
        old = (pos[:n].copy(), vel[:n].copy())
        if rule.mode == MODE_LAW:
            numbers = block_numbers(shadow, n) if n else np.zeros(0, dtype=np.uint32)
            n_new, exited, entered, _ = advance_open(pos, dst, vel, vdst, n, rule, state, rbuf)
            cells, ex, en = reference_open_step_by_velocity(
                cells, vmax, numbers, rule.thresholds, enter, leave
            )
        else:
            if rule.mode == MODE_RANDOM and n:
                brake = block_numbers(shadow, n) < rule.threshold
            else:
                brake = np.full(n, p == 1.0)
            n_new, exited, entered, _ = advance_open(pos, dst, vel, vdst, n, rule, state, rbuf)
            cells, ex, en = reference_open_step(cells, vmax, brake, enter, leave)
        pos, dst, vel, vdst = dst, pos, vdst, vel
        assert (exited, entered) == (ex, en)
        assert np.array_equal(cells_of(pos[:n_new], vel[:n_new], length), cells)
        yield old, n, pos[:n_new].copy(), vel[:n_new].copy(), exited, entered
        n = n_new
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
    assert make_open_rule(vmax, params.p, length, alpha, beta).mode == MODE_LAW
    moved_any = False
    for _, _, _, v, _, _ in _run_both(
        length, vmax, params.p, alpha, beta, steps=80, seed=length + vmax, fill=fill
    ):
        moved_any = moved_any or bool(np.any(v > 0))
    assert moved_any


def test_a_constant_law_is_the_nasch_rule():
    params = RoadParams(vmax=2, p=[0.3, 0.3, 0.3], length=10, alpha=0.5, beta=0.5)
    assert params.p == 0.3 and not params.velocity_dependent
    a = make_open_rule(2, params.p, 10, 0.5, 0.5)
    b = make_open_rule(2, 0.3, 10, 0.5, 0.5)
    assert a.mode == b.mode == MODE_RANDOM and a.threshold == b.threshold
    assert np.array_equal(a.thresholds, np.full(3, b.threshold))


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
def test_one_update_invariants(vmax, extra, p, alpha, beta, fill, seed):
    length = vmax + extra
    for (x0, _), n, x, v, exited, entered in _run_both(
        length, vmax, p, alpha, beta, steps=4, seed=seed, fill=fill
    ):
        assert x.size == n + entered - exited  # cars change only by entries and exits
        assert np.all(np.diff(x) > 0)  # one car per cell, order kept
        assert np.all((x >= 0) & (x < length))
        assert np.all((v >= 0) & (v <= vmax))
        stay = x0[: n - exited]
        assert np.array_equal(x[entered:] - stay, v[entered:])  # velocity = cells moved
        assert not entered or (x[0] == 0 and (n == 0 or x0[0] > 0))


def test_probability_threshold_is_exact_at_the_ends():
    assert probability_threshold(0.0) == 0 and probability_threshold(1.0) == 2**32
    assert probability_threshold(0.25) == 2**30


def _driver(replicas, length, threads, seed=5):
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        states = np.stack([seed_lanes(s) for s in np.random.SeedSequence(seed).spawn(replicas)])
        config = OpenConfig(
            np.zeros((replicas, length), dtype=np.int32),
            np.zeros((replicas, length), dtype=np.int32),
            np.zeros(replicas, dtype=np.int64),
            states,
            np.full(replicas, -1, dtype=np.int64),
        )
        counters = allocate_open_counters(replicas, 2, length, 50)
        rule = make_open_rule(2, 0.3, length, 0.6, 0.7)
        run_open(config, rule, OpenPlan(300, 3), counters, 0, 0, 150)
        run_open(config, rule, OpenPlan(300, 3), counters, 0, 150, 300)  # in two segments
        return config, counters
    finally:
        numba.set_num_threads(old)


def test_driver_counts_do_not_depend_on_threads_and_conserve_cars():
    import numba

    c1, k1 = _driver(3, 40, 1)
    c2, k2 = _driver(3, 40, min(2, numba.config.NUMBA_NUM_THREADS))
    for a, b in zip((*c1, *k1), (*c2, *k2), strict=True):
        assert np.array_equal(a, b)
    # From the empty road: the cars on it are the entries minus the exits.
    assert np.array_equal(c1.count, k1.entries.sum(axis=1) - k1.exits.sum(axis=1))
    assert np.all(c1.count > 0) and np.all(k1.exits.sum(axis=1) > 0)
    assert np.all(k1.time_headway[:, :, 0] == 0)  # two exits are at least one step apart


def test_compiled_signatures_stay_small():
    sizes = {
        name: len(inspect.signature(f.py_func).parameters)
        for name, f in vars(open_road).items()
        if isinstance(f, CPUDispatcher)
    }
    assert sizes and max(sizes.values()) <= 12, sizes
    assert len(inspect.signature(run_open).parameters) <= 10
