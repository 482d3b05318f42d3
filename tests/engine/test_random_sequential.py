"""The random-sequential update: its literal reference, invariants, the exact vmax=1 flow."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kernel_helpers import (
    BRAKE_PROBABILITIES,
    FILLS,
    LENGTHS,
    SEEDS,
    VMAXES,
    BlockStream,
    cells_of,
    random_start,
)
from nasch.engine.driver import DRIVERS
from nasch.engine.rng import LANES, fill_uint32, probability_threshold, seed_lanes
from nasch.engine.update import (
    MODE_ALWAYS,
    MODE_RANDOM,
    RANDOM_SEQUENTIAL,
    advance_random_sequential,
    brake_mode,
    make_rule,
    random_buffer_words,
)
from nasch.params import ParameterError, Params
from nasch.simulate import simulate, spacetime
from reference import (
    assert_valid_configuration,
    reference_random_sequential_step,
    reference_random_sequential_step_fixed,
    ring_gaps,
)


def _run_both(length, cars, vmax, p, steps, seed, by_velocity=None):
    pos, vel = random_start(length, cars, vmax, seed, roll=True)
    state = seed_lanes(np.random.SeedSequence(seed))
    shadow = state.copy()
    mode = brake_mode(p)
    thresholds = np.full(vmax + 1, probability_threshold(p) if mode == MODE_RANDOM else 0, np.int64)
    if by_velocity is not None:  # a braking law p_v: the kernel reads thresholds[v]
        thresholds = np.array([probability_threshold(q) for q in by_velocity], dtype=np.int64)
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    cells, labels = cells_of(pos, vel, length), cells_of(pos, np.arange(cars), length)
    for _ in range(steps):
        draw = BlockStream(shadow)  # each step starts a fresh block
        log: list = []
        if mode == MODE_RANDOM:
            cells, labels, c_ref, m_ref = reference_random_sequential_step(
                cells, labels, vmax, draw, thresholds.tolist() if by_velocity else
                int(thresholds[0]), log,
            )  # fmt: skip
        else:
            cells, labels, c_ref, m_ref = reference_random_sequential_step_fixed(
                cells, labels, vmax, draw, mode == MODE_ALWAYS, log
            )
        old = pos.copy()
        dst = np.empty_like(pos)
        crossed, moved = advance_random_sequential(
            pos, dst, vel, length, vmax, mode, thresholds, state, rbuf
        )
        pos = dst
        assert np.array_equal(labels[pos], np.arange(cars))  # every car where the reference has it
        assert np.array_equal(cells[pos], vel)
        assert (crossed, moved) == (c_ref, m_ref)
        # The generator advanced exactly by the blocks the reference read.
        assert np.array_equal(state, shadow)
        yield old, pos, vel, log


@pytest.mark.parametrize(
    ("length", "cars", "vmax", "p"),
    [
        (37, 11, 2, 0.5),
        (64, 40, 5, 0.25),
        (50, 1, 3, 0.3),  # one car: its car ahead is itself
        (20, 20, 2, 0.5),  # full ring
        (30, 0, 2, 0.5),  # no cars
        (45, 15, 3, 0.0),  # car choices only
        (45, 15, 3, 1.0),
        (300, 210, 4, 0.7),  # many blocks per step
    ],
)
def test_kernel_equals_reference_step_for_step(length, cars, vmax, p):
    updates = 0
    for *_, log in _run_both(length, cars, vmax, p, steps=25, seed=length + cars):
        updates += len(log)
    assert updates == 25 * cars


@pytest.mark.parametrize(
    "law",
    [
        [0.9, 0.1, 0.1, 0.1],  # slow-to-start (VDR)
        [0.3, 0.3, 0.3, 0.0],  # cruise control
        [0.6, 0.25, 0.05, 0.4],  # any law
    ],
)
def test_kernel_reads_the_threshold_of_the_velocity_before_r1(law):
    # A braking law p_v: the same kernel, reading thresholds[v] (v before R1).
    updates = 0
    for *_, log in _run_both(60, 25, 3, 0.5, steps=25, seed=9, by_velocity=law):
        updates += len(log)
    assert updates == 25 * 25


def test_p0_and_p1_draw_no_brake_numbers():
    # 20 cars need 20 car numbers per step (a rejection has probability 20 / 2**32): one
    # block of 32 numbers at p = 0 or 1, two blocks (20 car + 20 brake numbers) otherwise.
    pos, vel = random_start(40, 20, 2, 1, roll=True)
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    after = {}
    for p in (0.0, 1.0, 0.5):
        state = seed_lanes(np.random.SeedSequence(5))
        mode = brake_mode(p)
        th = np.full(3, probability_threshold(p) if mode == MODE_RANDOM else 0, np.int64)
        advance_random_sequential(pos.copy(), np.empty_like(pos), vel.copy(), 40, 2, mode, th,
                                  state, rbuf)  # fmt: skip
        after[p] = state
    one = seed_lanes(np.random.SeedSequence(5))
    fill_uint32(one, np.empty(LANES, dtype=np.uint64), LANES)
    assert np.array_equal(after[0.0], one) and np.array_equal(after[1.0], one)
    fill_uint32(one, np.empty(LANES, dtype=np.uint64), LANES)
    assert np.array_equal(after[0.5], one)


@settings(max_examples=50, deadline=None)
@given(length=LENGTHS, fill=FILLS, vmax=VMAXES, p=st.sampled_from(BRAKE_PROBABILITIES), seed=SEEDS)
def test_one_step_invariants(length, fill, vmax, p, seed):
    cars = round(fill * length)
    for _, pos, vel, log in _run_both(length, cars, vmax, p, steps=3, seed=seed):
        assert_valid_configuration(pos, vel, cars, vmax)
        if cars:
            gap = ring_gaps(pos, length)
            # No overtaking: going round from car 0 the cars come in index order, i.e. the
            # forward distances from each car to the next wind around the ring exactly once.
            assert int(np.sum(gap + 1)) == length
        # Every elementary update (the kernel equals the reference, asserted in _run_both):
        # 0 <= v <= vmax and never farther than the headway in front at that moment.
        assert all(0 <= v <= min(vmax, d) for _, v, d in log)


def test_step_dispatches_random_sequential():
    params = Params(vmax=3, p=0.4, length=90, cars=37)
    rule = make_rule(params, "random-sequential")
    assert rule.scheme == RANDOM_SEQUENTIAL
    pos, vel = random_start(90, 37, 3, 3, roll=True)
    state = seed_lanes(np.random.SeedSequence(3))
    x, v, s = pos.copy(), vel.copy(), state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    for _ in range(10):
        dx, dpos = np.empty_like(x), np.empty_like(pos)
        got = DRIVERS[rule.scheme].step(rule, x, dx, v, s, rbuf)
        want = advance_random_sequential(
            pos, dpos, vel, 90, 3, MODE_RANDOM, rule.thresholds, state, rbuf
        )
        assert got == want
        x, pos = dx, dpos
        assert np.array_equal(x, pos) and np.array_equal(v, vel) and np.array_equal(s, state)
    with pytest.raises(ValueError, match="scheme must be one of"):
        make_rule(params, "sequential")


@pytest.mark.parametrize(("length", "cars", "p"), [(20, 7, 0.5), (13, 9, 0.25)])
def test_vmax1_flow_is_the_uniform_measure_flow(length, cars, p):
    """For vmax = 1 the stationary measure is uniform: f = (1 - p) N (L - N) / (L (L - 1)).

    16 replicas (seed 11) of 20000 steps; the estimate must lie within K = 4 standard errors
    (a correct kernel fails this with probability 6e-5).
    """
    r = simulate(1, p, length=length, cars=cars, steps=20000, warmup=500, replicas=16,
                 seed=11, update="random-sequential")  # fmt: skip
    exact = (1 - p) * cars * (length - cars) / (length * (length - 1))
    assert abs(r.flow.value - exact) < 4 * r.flow.stderr
    # The parallel update differs from it (pMF, not MF, is exact there) by many errors.
    par = simulate(1, p, length=length, cars=cars, steps=20000, warmup=500, replicas=16, seed=11)
    assert abs(par.flow.value - exact) > 10 * par.flow.stderr


def test_reproducible_per_seed_and_for_any_threads():
    import numba

    kw = dict(length=60, density=0.3, steps=300, warmup=50, replicas=4, update="random-sequential")
    a = simulate(2, 0.3, seed=4, threads=1, **kw)
    b = simulate(2, 0.3, seed=4, threads=min(2, numba.config.NUMBA_NUM_THREADS), **kw)
    c = simulate(2, 0.3, seed=5, threads=1, **kw)
    assert a.to_json() == b.to_json()
    assert np.array_equal(a.final_positions, b.final_positions)
    assert a.to_json() != c.to_json()
    d = spacetime(2, 0.3, length=30, density=0.3, steps=20, seed=4, update="random-sequential")
    e = spacetime(2, 0.3, length=30, density=0.3, steps=20, seed=4, update="random-sequential")
    f = spacetime(2, 0.3, length=30, density=0.3, steps=20, seed=4)
    assert np.array_equal(d, e) and not np.array_equal(d, f)
    assert np.all((d >= 0).sum(axis=1) == 9)


def test_update_is_validated_and_recorded():
    kw = dict(length=30, cars=9, steps=20, warmup=5, seed=1)
    with pytest.raises(ParameterError, match="update must be one of parallel, random-sequential"):
        simulate(2, 0.3, update="sequential", **kw)
    with pytest.raises(ParameterError, match="update must be one of"):
        spacetime(2, 0.3, update=None, **kw)
    with pytest.raises(ParameterError, match="ordering='R2341' needs update='parallel'"):
        simulate(2, 0.3, update="random-sequential", ordering="R2341", **kw)
    rs = simulate(2, 0.3, update="random-sequential", **kw)
    assert rs.update == "random-sequential" and rs.to_json()["update"] == "random-sequential"
    assert rs.time_headway is None and rs.to_json()["time_headway"] is None
    par = simulate(2, 0.3, **kw)
    assert par.update == "parallel" and "update" not in par.to_json()
    assert par.time_headway is not None
