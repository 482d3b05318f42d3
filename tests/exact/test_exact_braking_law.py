"""Exact small rings under a braking law p_v: against the simulation on the same ring, and the
law's code path against NaSch's where the law is constant."""

from __future__ import annotations

import numpy as np
import pytest

from nasch.exact._chain import successors, successors_random_sequential, transition_matrix
from nasch.exact._space import enumerate_necklaces
from nasch.exact.enumerate import exact_stationary
from nasch.params import ParameterError
from nasch.simulate import simulate

#: (vmax, law, length, cars): VDR (p_0 = 0.5, p = 0.1) at vmax = 2 and 3, cruise control
#: (p_vmax = 0) at vmax = 2 and 3, and a law with p_vmax = 1 (its table has 2**32).
RINGS = [
    (2, [0.5, 0.1, 0.1], 10, 4),
    (3, [0.5, 0.1, 0.1, 0.1], 10, 3),
    (2, [0.3, 0.3, 0.0], 9, 4),
    (3, [0.3, 0.3, 0.3, 0.0], 9, 3),
    (2, [0.2, 0.2, 1.0], 10, 4),
]


@pytest.mark.parametrize("update", ["parallel", "random-sequential"])
@pytest.mark.parametrize(("vmax", "law", "length", "cars"), RINGS)
def test_exact_ring_equals_simulation_within_4_standard_errors(vmax, law, length, cars, update):
    exact = exact_stationary(vmax, law, length=length, cars=cars, update=update)
    sim = simulate(
        vmax, law, length=length, cars=cars, steps=100_000, warmup=1000, replicas=4, seed=3,
        update=update,
    )  # fmt: skip
    assert abs(sim.flow.value - exact.flow) < 4 * sim.flow.stderr
    dist = sim.velocity_distribution
    assert np.all(np.abs(dist.value - exact.velocity_distribution) < 4 * dist.stderr + 1e-12)
    # And the law matters: NaSch at the law's p_1 is many standard errors away.
    nasch = exact_stationary(vmax, law[1], length=length, cars=cars, update=update)
    off = np.abs(nasch.velocity_distribution - exact.velocity_distribution) / dist.stderr
    assert off.max() > 10
    assert exact.to_json()["p"] == law


@pytest.mark.parametrize("update", ["parallel", "random-sequential"])
def test_law_weights_equal_nasch_weights_for_a_constant_law(update):
    # The law's per-car weights, fed a constant tuple (Params would collapse it to a float),
    # give NaSch's transition matrix: same successors, probabilities to rounding.
    rows = enumerate_necklaces(9, 4, 2, image=update == "parallel")
    for p in (0.0, 0.3, 1.0):
        a = transition_matrix(rows, 2, p, update=update)
        b = transition_matrix(rows, 2, (p, p, p), update=update)
        assert (a != 0).sum() == (b != 0).sum()
        assert abs(a - b).max() < 1e-15


def test_impossible_decisions_leave_no_edge():
    # p_0 = 0 and p_2 = 1: a car at rest never brakes, one at vmax always does; no pattern
    # of probability zero is enumerated (it would join classes that do not communicate).
    rows = enumerate_necklaces(8, 3, 2, image=True)
    law = (0.0, 0.5, 1.0)
    _, _, prob = successors(rows, 2, law)
    assert np.all(prob > 0)
    _, _, prob, _ = successors_random_sequential(rows, 2, law)
    assert np.all(prob > 0)
    assert abs(transition_matrix(rows, 2, law).sum(axis=1) - 1).max() < 1e-14


def test_constant_law_gives_todays_numbers():
    for update in ("parallel", "random-sequential"):
        a = exact_stationary(2, 0.3, length=9, cars=4, update=update).to_json()
        b = exact_stationary(2, [0.3, 0.3, 0.3], length=9, cars=4, update=update).to_json()
        a.pop("seconds"), b.pop("seconds")
        assert a == b


def test_bad_laws_name_the_parameter():
    with pytest.raises(ParameterError, match=r"^p must be one number or a braking law of"):
        exact_stationary(2, [0.5, 0.1], length=6, cars=2)
    with pytest.raises(ParameterError, match=r"^p\[2\] must be a number in \[0, 1\]"):
        exact_stationary(2, [0.5, 0.1, -0.1], length=6, cars=2)
