"""COMF: exact for vmax=1, the general-vmax master equation evaluated literally, COMFfinite."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError
from nasch.theory import comf, comf_finite, exact_vmax1

GRID = [(p, c) for p in (0.05, 0.5, 0.9) for c in (0.03, 0.25, 0.5, 0.75, 0.97)]


@pytest.mark.parametrize(("p", "c"), GRID)
def test_vmax1_is_exact_and_solves_eq_comfv1(p, c):
    r, e = comf(1, p, c), exact_vmax1(1, p, c)
    assert r.residual <= 1e-10
    assert abs(r.flow - e.flow) < 1e-10
    n = min(r.headway_distribution.size, e.headway_distribution.size)
    assert (
        np.max(np.abs(r.headway_distribution[:n] - e.headway_distribution[:n])) < 1e-10
    )  # (gapdist)
    if 0 < c < 1:
        for key, value in e.cluster3_occupation.items():
            assert abs(r.cluster3_occupation[key] - value) < 1e-10, key
    m = min(r.jam_sizes.size, e.jam_sizes.size)
    assert np.max(np.abs(r.jam_sizes[:m] - e.jam_sizes[:m])) < 1e-10  # COMF = 2-cluster
    # Eq. (comfv1) as printed, with g = q (1 - P_0).
    q = 1 - p
    pn = np.concatenate([r.headway_distribution, [0.0, 0.0]])
    g = q * (1 - pn[0])
    gb = 1 - g
    assert abs(g - r.g[1]) < 1e-10
    lhs = np.empty(pn.size - 1)
    lhs[0] = gb * (pn[0] + q * pn[1])
    lhs[1] = g * pn[0] + (q * g + p * gb) * pn[1] + q * gb * pn[2]
    lhs[2:] = p * g * pn[1:-2] + (q * g + p * gb) * pn[2:-1] + q * gb * pn[3:]
    assert np.max(np.abs(lhs - pn[:-1])) < 1e-10


def _literal_step(pnv, g, p, vmax):
    """One step of the COMF master equation by explicit loops over (n, v, beta, alpha)."""
    new = {}
    for (n, v), prob in pnv.items():
        v2 = min(v, n)
        outcomes = [(0, 1.0)] if v2 == 0 else [(v2, 1 - p), (v2 - 1, p)]
        for beta, w in outcomes:
            for alpha in range(vmax + 1):
                key = (n - beta + alpha, min(beta + 1, vmax))
                new[key] = new.get(key, 0.0) + prob * w * g[alpha]
    return new


@pytest.mark.parametrize("vmax", [2, 3])
@pytest.mark.parametrize(("p", "c"), [(0.1, 0.15), (0.5, 0.3), (0.75, 0.6)])
def test_general_vmax_is_stationary_under_the_literal_master_equation(vmax, p, c):
    r = comf(vmax, p, c)
    assert r.residual <= 1e-10
    pn = r.extra["P_nv"]
    pnv = {(n, v + 1): pn[n, v] for n in range(pn.shape[0]) for v in range(vmax)}
    # Self-consistency: g_alpha is the probability that a car moves alpha cells.
    moved = np.zeros(vmax + 1)
    for (n, v), prob in pnv.items():
        v2 = min(v, n)
        if v2 == 0:
            moved[0] += prob
        else:
            moved[v2] += (1 - p) * prob
            moved[v2 - 1] += p * prob
    assert np.max(np.abs(moved - r.g)) < 1e-10
    new = _literal_step(pnv, r.g, p, vmax)
    assert max(abs(new.get(k, 0.0) - pnv.get(k, 0.0)) for k in set(new) | set(pnv)) < 1e-10
    assert abs(pn.sum() - 1) < 1e-12  # (COMFnorm)
    assert abs(c * (np.arange(1, pn.shape[0] + 1) @ pn.sum(axis=1)) - 1) < 1e-10  # (COMFdensity)
    assert abs(r.flow - c * (np.arange(vmax + 1) @ r.g)) < 1e-15
    assert r.velocity_distribution[0] == 0.0 and abs(r.velocity_distribution.sum() - 1) < 1e-12
    assert abs(r.jam_sizes.sum() - 1) < 1e-12
    occ = r.cluster3_occupation
    assert abs(sum(occ.values()) - 1) < 1e-12 and min(occ.values()) >= 0
    assert abs(occ["010"] + occ["011"] + occ["110"] + occ["111"] - c) < 1e-12
    assert abs(occ["100"] + occ["101"] + occ["110"] + occ["111"] - c) < 1e-12


def test_fundamental_diagram_warm_starts_equal_cold_starts():
    dens = np.linspace(0.02, 0.98, 50)
    res = comf(2, 0.5, dens)
    assert max(r.residual for r in res) <= 1e-10
    for k in (0, 17, 49):
        assert abs(comf(2, 0.5, dens[k]).flow - res[k].flow) < 1e-10
    flows = np.array([r.flow for r in res])
    assert np.all(flows > 0) and np.argmax(flows) not in (0, 49)


def test_orderings_limits_and_errors():
    r = comf(2, 0.5, 0.3, ordering="R1234")
    assert np.array_equal(r.velocity_distribution, r.g)
    assert comf(2, 0.5, 1.0).flow == 0.0
    free = comf(2, 0.5, 0.0)
    assert free.g.tolist() == [0.0, 0.5, 0.5] and free.headway_distribution is None
    for p in (0.0, 1.0):
        with pytest.raises(ParameterError, match=r"p must be in \(0, 1\)"):
            comf(2, p, 0.3)
    with pytest.raises(ParameterError, match="density"):
        comf(2, 0.5, 1.2)
    with pytest.raises(ParameterError, match="tol"):
        comf(2, 0.5, 0.3, tol=1e-3)


def _brute_force_flow(length, cars, p):
    """Exact flow of a vmax=1 ring by the stationary vector of the full configuration chain."""
    states = list(itertools.combinations(range(length), cars))
    index = {s: i for i, s in enumerate(states)}
    trans = np.zeros((len(states), len(states)))
    for s in states:
        occ = set(s)
        movers = [x for x in s if (x + 1) % length not in occ]
        for brakes in itertools.product((0, 1), repeat=len(movers)):
            w = np.prod([p if b else 1 - p for b in brakes])
            new = set(s)
            for x, b in zip(movers, brakes, strict=True):
                if not b:
                    new.remove(x)
                    new.add((x + 1) % length)
            trans[index[s], index[tuple(sorted(new))]] += w
    a = trans.T - np.eye(len(states))
    a[-1] = 1.0
    rhs = np.zeros(len(states))
    rhs[-1] = 1.0
    pi = np.linalg.solve(a, rhs)
    free = [sum((x + 1) % length not in set(s) for x in s) for s in states]
    return (1 - p) * float(pi @ np.array(free)) / length


@pytest.mark.parametrize(("length", "cars", "p"), [(8, 3, 0.25), (10, 4, 0.5), (9, 6, 0.75)])
def test_comf_finite_sum_rules_and_position_between_infinite_and_exact_ring(length, cars, p):
    r = comf_finite(p, cars / length, length=length)
    pn = r.headway_distribution
    assert pn.size == length - cars + 1 and r.residual <= 1e-10
    assert abs(pn.sum() - 1) < 1e-12
    assert abs(np.arange(1, pn.size + 1) @ pn - length / cars) < 1e-10
    # Eq. (COMFfinite) is a finite-size correction, not the exact ring: it lies between the
    # infinite-system flow and the exact flow of the ring (full configuration chain).
    infinite = exact_vmax1(1, p, cars / length).flow
    exact_ring = _brute_force_flow(length, cars, p)
    assert infinite < r.flow < exact_ring - 1e-3


def test_comf_finite_approaches_infinite_comf():
    # The ring's largest headway M = 70 carries ~1e-16: the infinite result to round-off.
    r = comf_finite(0.5, 0.3, length=100)
    assert abs(r.flow - comf(1, 0.5, 0.3).flow) < 1e-12
    with pytest.raises(ParameterError, match="whole number"):
        comf_finite(0.5, 0.33, length=10)
    with pytest.raises(ParameterError, match="M = 2"):
        comf_finite(0.5, 0.8, length=10)
    with pytest.raises(ParameterError, match="vmax must be 1"):
        comf_finite(0.5, 0.3, length=10, vmax=2)


@pytest.mark.slow
def test_comf_and_pmf_against_monte_carlo_vmax2():
    """Paper, Sec. 5.3: COMF agrees excellently with simulations at p = 0.1; pMF improves on
    MF but stays below the simulation (p = 0.5). Simulator: L = 2000, 4 replicas, seed 2."""
    from nasch.simulate import simulate
    from nasch.theory import mean_field, paradisical_mean_field

    for c in (0.15, 0.25):
        mc = simulate(2, 0.1, length=2000, density=c, steps=10000, replicas=4, seed=2).flow
        assert abs(comf(2, 0.1, c).flow - mc.value) < 0.01 * mc.value + 4 * mc.stderr
    # ... but overestimates g_1 at intermediate density (Fig. 9, Sec. 5.4: ".1.1.1." too
    # heavy); measured c = 0.4: COMF 0.461, simulation 0.3556(5).
    mc = simulate(2, 0.1, length=2000, density=0.4, steps=10000, replicas=4, seed=3).g
    assert comf(2, 0.1, 0.4).g[1] > mc.value[1] + 0.05
    for c in (0.1, 0.2, 0.3):
        mc = simulate(2, 0.5, length=2000, density=c, steps=10000, replicas=4, seed=2).flow
        pmf = paradisical_mean_field(2, 0.5, c).flow
        assert mean_field(2, 0.5, c).flow < pmf < mc.value - 4 * mc.stderr
