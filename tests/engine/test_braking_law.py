"""The braking law p_v in the engine: the parallel kernel against the literal reference, the
rule that chooses it, the invariants, and NaSch unchanged when the law is constant."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from kernel_helpers import (
    BRAKE_PROBABILITIES,
    FILLS,
    LENGTHS,
    SEEDS,
    assert_parallel_invariants,
    random_start,
    run_parallel_both,
)
from nasch._ordering import after_acceleration
from nasch.engine.driver import DRIVERS
from nasch.engine.rng import probability_threshold, seed_lanes
from nasch.engine.update import (
    MODE_RANDOM,
    PARALLEL,
    PARALLEL_BY_VELOCITY,
    RANDOM_SEQUENTIAL,
    advance_by_velocity,
    make_rule,
    random_buffer_words,
    two_thresholds,
)
from nasch.params import Params
from nasch.simulate import simulate, spacetime

#: Laws by kind: the select path (two thresholds, one on an interval of velocities) and the
#: table path (three values, non-interval sets, an entry 1, which is 2**32).
VDR = (0.5, 0.1, 0.1, 0.1)
CRUISE = (0.3, 0.3, 0.3, 0.0)
INTERIOR = (0.2, 0.7, 0.7, 0.2)
THREE = (0.6, 0.25, 0.05, 0.4)
ALTERNATING = (0.5, 0.1, 0.5, 0.1)
WITH_ONE = (1.0, 0.2, 0.2, 0.2)
WITH_ZERO = (0.0, 0.4, 0.4, 0.4)


@pytest.mark.parametrize(
    ("length", "cars", "vmax", "law"),
    [
        (37, 11, 3, VDR),
        (64, 40, 3, CRUISE),
        (50, 21, 3, INTERIOR),
        (45, 15, 3, THREE),
        (45, 30, 3, ALTERNATING),
        (60, 25, 3, WITH_ONE),
        (60, 25, 3, WITH_ZERO),
        (50, 1, 3, VDR),  # one car: its car ahead is itself
        (20, 20, 3, VDR),  # full ring: every car at rest
        (30, 0, 3, VDR),  # no cars
        (3000, 2100, 3, THREE),  # many blocks
        (3000, 900, 3, VDR),
        (70, 32, 3, VDR),  # exactly one block
        (80, 33, 3, CRUISE),  # one block and the last car alone
    ],
)
def test_kernel_equals_reference_step_for_step(length, cars, vmax, law):
    for _ in run_parallel_both(length, cars, vmax, law, steps=60, seed=length + cars):
        pass


def test_two_thresholds_picks_the_select_only_where_it_is_exact():
    t = 2**32
    assert two_thresholds(np.array([5, 1, 1, 1])) == (1, 2, 1, 5)  # VDR: p_1.. differ from p_0
    assert two_thresholds(np.array([3, 3, 3, 0])) == (3, 0, 0, 3)  # cruise control
    assert two_thresholds(np.array([2, 7, 7, 2])) == (1, 1, 7, 2)
    assert two_thresholds(np.array([2, 2, 2]))[1] == 2  # constant: every velocity inside
    for table in ([5, 1, 5, 1], [1, 2, 3, 3], [t, 1, 1, 1], [1, 1, t]):
        assert two_thresholds(np.array(table))[1] == -1, table  # the table path


def test_make_rule_keeps_nasch_on_its_kernel():
    for p in (0.3, [0.3, 0.3, 0.3], (0.0,) * 3, [1.0] * 3):
        rule = make_rule(Params(vmax=2, p=p, length=50, cars=10))
        want = make_rule(Params(vmax=2, p=float(np.ravel(p)[0]), length=50, cars=10))
        assert rule.scheme == PARALLEL and rule.mode == want.mode
        assert np.array_equal(rule.thresholds, want.thresholds)
    law = make_rule(Params(vmax=2, p=[1.0, 0.25, 0.0], length=50, cars=10))
    assert law.scheme == PARALLEL_BY_VELOCITY and law.mode == MODE_RANDOM
    assert law.thresholds.tolist() == [2**32, probability_threshold(0.25), 0]  # exact ends
    rs = make_rule(Params(vmax=2, p=[1.0, 0.25, 0.0], length=50, cars=10), "random-sequential")
    assert rs.scheme == RANDOM_SEQUENTIAL and rs.thresholds.tolist() == law.thresholds.tolist()
    # A ring shorter than vmax caps the velocity, but a start may hold any v <= vmax: the
    # table keeps every velocity of the law.
    short = make_rule(Params(vmax=5, p=[0.2] * 5 + [0.0], length=4, cars=2))
    assert short.vmax == 4 and short.thresholds.shape == (6,)


def test_step_dispatches_a_law_to_its_kernel():
    params = Params(vmax=3, p=list(VDR), length=90, cars=37)
    rule = make_rule(params)
    pos, vel = random_start(90, 37, 3, 3)
    state = seed_lanes(np.random.SeedSequence(3))
    x, v, s = pos.copy(), vel.copy(), state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    for _ in range(20):
        dx, dpos = np.empty_like(x), np.empty_like(pos)
        got = DRIVERS[rule.scheme].step(rule, x, dx, v, s, rbuf)
        want = advance_by_velocity(pos, dpos, vel, 90, 3, rule.thresholds, state, rbuf)
        assert got == want
        x, pos = dx, dpos
        assert np.array_equal(x, pos) and np.array_equal(v, vel) and np.array_equal(s, state)


@settings(max_examples=60, deadline=None)
@given(
    length=LENGTHS,
    fill=FILLS,
    law=st.lists(st.sampled_from(BRAKE_PROBABILITIES), min_size=4, max_size=4),
    seed=SEEDS,
)
def test_one_update_invariants(length, fill, law, seed):
    cars = round(fill * length)
    assume(len(set(law)) > 1)  # a constant law is NaSch, run by the NaSch kernel
    for old, _, pos, vel in run_parallel_both(length, cars, 3, law, steps=3, seed=seed):
        assert_parallel_invariants(old, pos, vel, cars, 3, length, check_order=False)


@settings(max_examples=20, deadline=None)
@given(
    law=st.lists(st.sampled_from([0.0, 1.0]), min_size=3, max_size=3).filter(
        lambda q: len(set(q)) == 2
    ),
)
def test_law_of_zeros_and_ones_is_deterministic(law):
    # p_v in {0, 1}: the brake decisions do not depend on the numbers, so under the
    # parallel update any two seeds give the same trajectory from the same start.
    kw = dict(steps=15, warmup=0, init="..1..2...0.1....2..0..1...2.....1..0.2.")
    a = spacetime(2, law, seed=1, **kw)
    assert np.array_equal(a, spacetime(2, law, seed=2, **kw))


def test_constant_law_is_nasch_bit_for_bit():
    kw = dict(length=300, density=0.3, steps=400, warmup=100, seed=7)
    for update in ("parallel", "random-sequential"):
        a = simulate(3, 0.25, update=update, **kw).to_json()
        b = simulate(3, [0.25] * 4, update=update, **kw).to_json()
        assert a == b


def test_both_orderings_see_the_law_through_the_same_run():
    # R2341 is the state after the next acceleration: from the same run (same seed) its
    # velocity distribution is R1 applied to that after the move, whatever the law.
    kw = dict(length=400, density=0.2, steps=500, warmup=200, seed=5)
    a = simulate(3, list(VDR), ordering="R1234", **kw)
    b = simulate(3, list(VDR), ordering="R2341", **kw)
    assert a.flow.value == b.flow.value
    want = after_acceleration(a.velocity_distribution.value)
    np.testing.assert_allclose(b.velocity_distribution.value, want, rtol=0, atol=1e-15)
    assert b.velocity_distribution.value[0] == 0.0 < a.velocity_distribution.value[0]


def test_vdr_brakes_cars_at_rest_more():
    # VDR (p_0 = 0.9) against NaSch at p = 0.1: more stopped cars, lower flow, each by many
    # standard errors on a ring of 1000 cells (seed 2): the law reaches R3.
    kw = dict(length=1000, density=0.2, steps=2000, warmup=1000, seed=2)
    nasch = simulate(3, 0.1, **kw)
    vdr = simulate(3, [0.9, 0.1, 0.1, 0.1], **kw)
    assert vdr.flow.value < nasch.flow.value - 4 * (vdr.flow.stderr + nasch.flow.stderr)
    v0, n0 = vdr.velocity_distribution, nasch.velocity_distribution
    assert v0.value[0] > n0.value[0] + 4 * (v0.stderr[0] + n0.stderr[0])
