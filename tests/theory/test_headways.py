"""Distance between jams and time headway (Sec. 4.5): sum rules, and against simulation.

For vmax = 1 the distance between stopped cars follows from the exact measure, so the
simulation must agree within ``K`` standard errors. COMF's time headway is an approximation
at every vmax; its tests check what holds exactly (normalisation, mean = 1/flow of COMF) and
how close it comes at vmax = 1.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from nasch.exact.ring_vmax1 import stationary_weight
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


def _enumerated_distances(p: float, length: int, cars: int) -> np.ndarray:
    """The distance from a stopped car to the next one, summed over every configuration of
    the ring with the stationary weights of :func:`nasch.exact.ring_vmax1.stationary_weight`
    (car 0 tagged stopped; by symmetry it stands for every stopped car)."""
    num, den = np.zeros(length + 1), 0.0
    for gaps in itertools.product(range(length - cars + 1), repeat=cars):
        if sum(gaps) != length - cars:
            continue
        pos = np.concatenate([[0], np.cumsum(np.array(gaps) + 1)[:-1]])
        for vel in itertools.product((0, 1), repeat=cars):
            w = float(stationary_weight(np.array(gaps), np.array(vel), p))
            if w == 0.0 or vel[0] != 0:
                continue
            ahead = [i for i in range(1, cars) if vel[i] == 0]
            num[pos[ahead[0]] if ahead else length] += w
            den += w
    return num[1:] / den


@pytest.mark.parametrize(
    ("p", "length", "cars"), [(0.5, 7, 3), (0.3, 9, 4), (0.7, 8, 2), (0.5, 6, 1)]
)
def test_finite_ring_distances_equal_the_enumeration(p, length, cars):
    got = jam_distances(1, p, cars / length, d_max=length, length=length)
    assert np.allclose(got, _enumerated_distances(p, length, cars), rtol=1e-12, atol=1e-15)


def test_finite_ring_tends_to_the_infinite_ring():
    inf = jam_distances(1, 0.5, 0.3, d_max=60)
    big = jam_distances(1, 0.5, 0.3, d_max=60, length=20000)
    small = jam_distances(1, 0.5, 0.3, d_max=60, length=1000)
    # The canonical constraint is an O(1/L) correction: 20 times smaller on a 20x ring.
    assert np.abs(big - inf).max() == pytest.approx(np.abs(small - inf).max() / 20, rel=0.1)
    with pytest.raises(ParameterError):
        jam_distances(2, 0.5, 0.3, length=100)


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
    for ring in (None, 2000):  # the simulated ring and, here within the errors, the infinite
        d = jam_distances(1, 0.5, 0.3, d_max=40, length=ring)
        assert np.abs(_z(r.jam_distances, d, 40)).max() < K
        s = jam_distances(1, 0.5, 0.3, d_max=41, spacing=True, length=ring)
        assert np.abs(_z(r.jam_spacing, s, 40)).max() < K


def test_finite_ring_distances_against_a_small_ring_simulation():
    # seed 4: 40 cells, 12 cars, where the finite ring differs from the infinite by ~30 s.e.
    r = simulate(
        1, 0.5, cars=12, length=40, steps=50000, warmup=1000, replicas=16, seed=4,
        observables=["flow", "detector", "jams"], sample_every=2,
    )  # fmt: skip
    ring = jam_distances(1, 0.5, 0.3, d_max=40, length=40)
    assert np.abs(_z(r.jam_distances, ring, 20)).max() < K
    assert np.abs(_z(r.jam_distances, jam_distances(1, 0.5, 0.3, d_max=40), 20)).max() > K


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
