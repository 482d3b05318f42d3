"""Distance between jams and time headway (Sec. 4.5): sum rules, and against simulation.

For vmax = 1 the distance between stopped cars follows from the exact measure, so the
simulation must agree within ``K`` standard errors. COMF's time headway is an approximation
at every vmax; its tests check what holds exactly (normalisation, mean = 1/flow of COMF) and
how close it comes at vmax = 1.
"""

from __future__ import annotations

import numpy as np
import pytest

from nasch.params import ParameterError
from nasch.simulate import simulate
from nasch.theory import comf, exact_vmax1, jam_distances, time_headway

#: Standard errors allowed between an exact theory and the simulation.
K = 4.0


@pytest.mark.parametrize(("vmax", "c"), [(1, 0.1), (1, 0.3), (1, 0.7), (2, 0.3), (5, 0.2)])
def test_mean_distance_is_the_inverse_density_of_stopped_cars(vmax, c):
    # Stopped cars are a fraction g_0 of the cars: one per 1 / (c g_0) cells on average.
    d = jam_distances(vmax, 0.5, c, d_max=3000)
    g0 = (exact_vmax1(1, 0.5, c) if vmax == 1 else comf(vmax, 0.5, c)).g[0]
    assert d.sum() == pytest.approx(1.0, abs=1e-10)
    assert np.arange(1, d.size + 1) @ d == pytest.approx(1 / (c * g0), rel=1e-9)


def test_jam_spacing_is_the_distance_distribution_beyond_one_cell():
    d = jam_distances(1, 0.5, 0.3, d_max=400)
    s = jam_distances(1, 0.5, 0.3, d_max=400, spacing=True)
    assert s.sum() == pytest.approx(1.0, abs=1e-10)
    assert np.allclose(s, d[1:] / d[1:].sum(), rtol=1e-12, atol=0)


def test_distance_one_at_vmax1_is_the_probability_of_headway_zero():
    # d = 1: the stopped car has headway 0 (probability P_0 / pi given it stopped, pi the
    # probability to stop) and the car ahead stops (probability pi, independently): P_0.
    pn = exact_vmax1(1, 0.5, 0.3).headway_distribution
    assert jam_distances(1, 0.5, 0.3)[0] == pytest.approx(pn[0], rel=1e-12)


@pytest.mark.parametrize(("vmax", "c"), [(1, 0.1), (1, 0.3), (2, 0.5), (5, 0.1), (5, 0.2)])
def test_time_headway_sums_to_one_and_its_mean_is_the_inverse_flow(vmax, c):
    dist, rest = time_headway(vmax, 0.5, c, t_max=2000 if vmax == 1 else 300)
    assert dist.sum() + rest == pytest.approx(1.0, abs=1e-12)
    assert rest < 1e-9
    # Stationarity of COMF's chain: the mean time between passages is 1 / J.
    mean = np.arange(1, dist.size + 1) @ dist
    assert mean == pytest.approx(1 / comf(vmax, 0.5, c).flow, rel=1e-8)


def test_time_headway_at_vmax1_is_at_least_two_steps():
    dist, _ = time_headway(1, 0.5, 0.3, t_max=50)
    assert dist[0] == 0.0 and dist[1] > 0.0


def test_outside_zero_one_is_refused():
    with pytest.raises(ParameterError):
        time_headway(1, 0.0, 0.3)
    with pytest.raises(ParameterError):
        jam_distances(1, 0.5, 1.0)


def _z(est, theory, k: int, first: int = 0) -> np.ndarray:
    """(simulation - theory) / standard error of the entries ``first .. k - 1``."""
    sl = slice(first, k)
    return (np.asarray(est.value)[sl] - theory[sl]) / np.asarray(est.stderr)[sl]


@pytest.fixture(scope="module")
def vmax1_run():
    # seed 45: 16 independent rings of 2000 cells; the exact measure is that of the infinite
    # ring, and the finite-ring corrections (O(1/L)) are far below the error bars here.
    return simulate(
        1, 0.5, density=0.3, length=2000, steps=20000, warmup=4000, replicas=16, seed=45,
        observables=["flow", "detector", "jams", "jam_spacing", "time_headway"],
    )  # fmt: skip


def test_vmax1_distance_between_stopped_cars_is_exact(vmax1_run):
    r = vmax1_run
    d = jam_distances(1, 0.5, 0.3, d_max=len(r.jam_distances.value))
    assert np.abs(_z(r.jam_distances, d, 30)).max() < K
    s = jam_distances(1, 0.5, 0.3, d_max=len(r.jam_spacing.value) + 1, spacing=True)
    assert np.abs(_z(r.jam_spacing, s, 30)).max() < K


def test_vmax1_comf_time_headway_agrees_with_the_simulation(vmax1_run):
    # Not derived as exact (the leader's moves are taken as independent of its past), but at
    # vmax = 1 no deviation is resolved, here nor with 10x the statistics (docs/theory.md).
    r = vmax1_run
    th, _ = time_headway(1, 0.5, 0.3, t_max=len(r.time_headway.value))
    assert r.time_headway.value[0] == 0.0 == th[0]  # t = 1 never happens at vmax = 1
    assert np.abs(_z(r.time_headway, th, 30, first=1)).max() < K
    assert r.mean_time_headway.value == pytest.approx(1 / r.local_flow.value, rel=1e-3)


def test_vmax5_comf_time_headway_misses_the_simulation():
    # At vmax = 5 COMF puts too much weight on short headways (free cars in a platoon): the
    # simulated P(1) at c = 0.1 is 0.10, COMF's 0.18 (seed 3, 4 rings of 1000 cells).
    r = simulate(5, 0.5, density=0.1, length=1000, steps=5000, warmup=2000, replicas=4, seed=3)
    th, _ = time_headway(5, 0.5, 0.1, t_max=len(r.time_headway.value))
    assert r.time_headway.value[0] == pytest.approx(0.10, abs=0.01)
    assert th[0] == pytest.approx(0.18, abs=0.01)
    assert np.abs(_z(r.time_headway, th, 5)).min() > K
