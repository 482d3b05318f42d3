"""The compiled update: invariants of one step, equality with the literal reference, the RNG."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.core.registry import CPUDispatcher

import nasch.engine as engine
from kernel_helpers import (
    BRAKE_PROBABILITIES,
    FILLS,
    LENGTHS,
    SEEDS,
    VMAXES,
    assert_parallel_invariants,
    random_start,
    run_parallel_both,
)
from nasch.engine import driver, measure, rng, update
from nasch.engine.driver import DRIVERS
from nasch.engine.rng import LANES, fill_uint32, probability_threshold, seed_lanes
from nasch.engine.update import (
    MODE_ALWAYS,
    MODE_NEVER,
    MODE_RANDOM,
    advance,
    brake_mode,
    make_rule,
    random_buffer_words,
)
from nasch.params import Params

MASK = 2**64 - 1


def _xoshiro_scalar(s: list[int], count: int) -> list[int]:
    """xoshiro256++ written from its definition with Python integers."""

    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    out = []
    for _ in range(count):
        out.append((rotl((s[0] + s[3]) & MASK, 23) + s[0]) & MASK)
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
    return out


def test_every_lane_is_xoshiro256plusplus():
    state = seed_lanes(np.random.SeedSequence(7))
    lanes = [[int(x) for x in state[:, lane]] for lane in range(LANES)]
    out = np.empty(5 * LANES, dtype=np.uint64)
    fill_uint32(state, out, out.size)
    for lane in range(LANES):
        assert out[lane::LANES].tolist() == _xoshiro_scalar(lanes[lane], 5)


def test_probability_threshold_realises_p():
    assert probability_threshold(0.25) == 2**30
    assert probability_threshold(1 - 1e-15) == 2**32 - 1
    assert [brake_mode(p) for p in (0.0, 0.3, 1.0)] == [MODE_NEVER, MODE_RANDOM, MODE_ALWAYS]
    out = np.empty(1 << 16, dtype=np.uint64)
    fill_uint32(seed_lanes(np.random.SeedSequence(1)), out, out.size)
    frac = (out.view(np.uint32) < probability_threshold(0.3)).mean()
    # Binomial standard error sqrt(0.3 * 0.7 / 131072) = 1.3e-3; 4 standard errors.
    assert abs(frac - 0.3) < 4 * 1.3e-3


@pytest.mark.parametrize(
    ("length", "cars", "vmax", "p"),
    [
        (37, 11, 2, 0.5),
        (64, 40, 5, 0.25),
        (50, 1, 3, 0.3),  # one car: its car ahead is itself
        (20, 20, 2, 0.5),  # full ring
        (30, 0, 2, 0.5),  # no cars
        (45, 15, 3, 0.0),
        (45, 15, 3, 1.0),
        (3000, 2100, 4, 0.7),  # many random-number blocks
        (70, 32, 2, 0.4),  # exactly one block
        (80, 33, 3, 0.4),  # one block and the last car alone
        (100, 64, 2, 0.5),  # two whole blocks
    ],
)
def test_kernel_equals_reference_step_for_step(length, cars, vmax, p):
    for _ in run_parallel_both(length, cars, vmax, p, steps=60, seed=length + cars):
        pass


@settings(max_examples=60, deadline=None)
@given(length=LENGTHS, fill=FILLS, vmax=VMAXES, p=st.sampled_from(BRAKE_PROBABILITIES), seed=SEEDS)
def test_one_update_invariants(length, fill, vmax, p, seed):
    cars = round(fill * length)
    for old_pos, _, pos, vel in run_parallel_both(length, cars, vmax, p, steps=3, seed=seed):
        assert_parallel_invariants(old_pos, pos, vel, cars, vmax, length)


@settings(max_examples=20, deadline=None)
@given(length=st.integers(2, 40), fill=FILLS, vmax=st.integers(1, 5))
def test_p0_is_deterministic(length, fill, vmax):
    cars = round(fill * length)
    run = run_parallel_both(length, cars, vmax, 0.0, 5, 1)
    first = [(x.copy(), v.copy()) for _, _, x, v in run]
    # The same start with other generator states: identical trajectories.
    pos, vel = random_start(length, cars, vmax, 1)
    for seed in (2, 3):
        x, v = pos.copy(), vel.copy()
        state = seed_lanes(np.random.SeedSequence(seed))
        rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
        for t in range(5):
            dst = np.empty_like(x)
            advance(x, dst, v, length, vmax, MODE_NEVER, 0, state, rbuf)
            x = dst
            assert np.array_equal(x, first[t][0]) and np.array_equal(v, first[t][1])


def test_step_dispatches_the_rule_to_its_kernel():
    params = Params(vmax=3, p=0.4, length=90, cars=37)
    rule = make_rule(params)
    assert rule.thresholds.shape == (4,) and rule.thresholds[0] == probability_threshold(0.4)
    pos, vel = random_start(90, 37, 3, 3)
    state = seed_lanes(np.random.SeedSequence(3))
    x, v, s = pos.copy(), vel.copy(), state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    for _ in range(20):
        dx, dpos = np.empty_like(x), np.empty_like(pos)
        got = DRIVERS[rule.scheme].step(rule, x, dx, v, s, rbuf)
        want = advance(pos, dpos, vel, 90, 3, MODE_RANDOM, probability_threshold(0.4), state, rbuf)
        assert got == want
        x, pos = dx, dpos
        assert np.array_equal(x, pos) and np.array_equal(v, vel) and np.array_equal(s, state)


def test_compiled_signatures_stay_small():
    sizes = {
        f"{m.__name__}.{name}": len(inspect.signature(f.py_func).parameters)
        for m in (driver, measure, rng, update)
        for name, f in vars(m).items()
        if isinstance(f, CPUDispatcher)
    }
    assert sizes and max(sizes.values()) <= 12, sizes
    assert len(inspect.signature(engine.run_replicas).parameters) <= 10
