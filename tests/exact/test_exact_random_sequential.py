"""The random-sequential chain of small rings: the uniform vmax=1 measure, the simulation."""

from __future__ import annotations

import numpy as np
import pytest

from nasch.exact import exact_stationary
from nasch.params import ParameterError
from nasch.simulate import simulate


@pytest.mark.parametrize(
    ("length", "cars", "p"), [(6, 3, 0.5), (7, 2, 0.25), (9, 5, 0.75), (10, 1, 0.1), (8, 8, 0.5)]
)
def test_vmax1_flow_is_the_uniform_measure_flow_exactly(length, cars, p):
    r = exact_stationary(1, p, length=length, cars=cars, update="random-sequential")
    exact = (1 - p) * cars * (length - cars) / (length * (length - 1))
    assert abs(r.flow - exact) < 1e-12
    # Uniform measure: every configuration of the cars alike, so P_n is the hypergeometric
    # headway law, e.g. P_0 = (N - 1) / (L - 1).
    if cars > 1:
        assert abs(r.headway_distribution[0] - (cars - 1) / (length - 1)) < 1e-12
    assert r.extra["update"] == "random-sequential" and r.to_json()["update"] == r.extra["update"]


@pytest.mark.parametrize(("vmax", "length", "cars", "p"), [(2, 8, 3, 0.5), (3, 10, 4, 0.25)])
def test_flow_of_the_moves_equals_the_flow_of_the_stored_velocities(vmax, length, cars, p):
    # Two routes to the flow: the mean distance of an elementary update (times N / L) and the
    # stationary mean of the stored velocities (sum v_i is stationary).
    r = exact_stationary(vmax, p, length=length, cars=cars, update="random-sequential")
    assert abs(r.flow - r.g @ np.arange(vmax + 1) * cars / length) < 1e-12
    assert r.residual < 1e-12
    par = exact_stationary(vmax, p, length=length, cars=cars)
    assert abs(par.flow - r.flow) > 1e-3  # a different chain
    assert "update" not in par.to_json()


def test_vmax2_equals_the_simulation():
    """L = 8, N = 3, vmax = 2, p = 0.5: 16 replicas (seed 2) within K = 4 standard errors."""
    r = exact_stationary(2, 0.5, length=8, cars=3, update="random-sequential")
    sim = simulate(2, 0.5, length=8, cars=3, steps=20000, warmup=500, replicas=16, seed=2,
                   update="random-sequential")  # fmt: skip
    assert abs(sim.flow.value - r.flow) < 4 * sim.flow.stderr
    for a in range(3):
        assert abs(sim.g.value[a] - r.g[a]) < 4 * sim.g.stderr[a]
    for n in range(len(r.headway_distribution)):
        assert abs(sim.headway_distribution.value[n] - r.headway_distribution[n]) < (
            4 * sim.headway_distribution.stderr[n] + 1e-12
        )


def test_update_is_validated():
    with pytest.raises(ParameterError, match="update must be one of parallel, random-sequential"):
        exact_stationary(1, 0.5, length=6, cars=3, update="sequential")
    with pytest.raises(ParameterError, match="ordering='R2341' needs update='parallel'"):
        exact_stationary(1, 0.5, length=6, cars=3, update="random-sequential", ordering="R2341")
