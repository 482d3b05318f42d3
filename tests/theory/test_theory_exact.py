"""Exact vmax=1 results against the printed formulas and independent direct computations."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError
from nasch.theory import correlation_function, correlation_length, exact_vmax1
from nasch.theory._exact_vmax1 import _cluster2_map, pair_probabilities

GRID = [(p, c) for p in (0.01, 0.25, 0.5, 0.9) for c in (0.05, 0.3, 0.5, 0.8)]
#: Unit round-off of float64.
U = np.finfo(np.float64).eps / 2


@pytest.mark.parametrize(("p", "c"), GRID)
def test_flow_pairs_and_gaps_match_printed_closed_forms(p, c):
    q, d = 1 - p, 1 - c
    r = exact_vmax1(1, p, c)
    root = np.sqrt(1 - 4 * q * c * d)
    assert abs(r.flow - 0.5 * (1 - root)) < 1e-12  # Eq. (v1flow)
    y = (1 - root) / (2 * q)  # Eq. (2clustsol1)
    pair = r.extra["pair_probabilities"]
    assert abs(pair["10"] - y) < 1e-12 and abs(pair["00"] - (d - y)) < 1e-12
    assert abs(pair["11"] - (c - y)) < 1e-12
    p0 = (2 * q * c - 1 + root) / (2 * q * c)  # Eq. (gapdist)
    ratio = p * (1 - p0) / (p0 + p * (1 - p0))
    n = np.arange(1, r.headway_distribution.size)
    assert r.headway_distribution[-1] < 1e-15
    assert abs(r.headway_distribution[0] - p0) < 1e-12
    assert np.max(np.abs(r.headway_distribution[1:] - p0 / p * ratio**n)) < 1e-12
    assert abs(r.headway_distribution.sum() - 1) < 1e-14  # Eq. (COMFnorm)
    # The mean headway 1/c: a BLAS dot of N positive terms (round-off <= N u times the sum,
    # whichever kernel; the terms add ~3 u each), less the geometric tail cut off beyond
    # the last term: 1.6e-12 at c = 0.05 (N ~ 700), 4e-15 at c = 0.8.
    size, last = r.headway_distribution.size, r.headway_distribution[-1]
    omitted = last * (size * ratio / (1 - ratio) + ratio / (1 - ratio) ** 2)
    mean = np.arange(1, size + 1) @ r.headway_distribution
    assert abs(mean - 1 / c) <= omitted + (size + 3) * U / c
    # Stationary under one literal step of the 2-cluster master equation.
    assert r.residual < 1e-15
    assert abs(r.g[1] * c - r.flow) < 1e-15


def test_residual_detects_a_wrong_measure():
    c, p = 0.3, 0.5
    mf = {"00": 0.49, "01": 0.21, "10": 0.21, "11": 0.09}  # uncorrelated cells: not stationary
    new = _cluster2_map(mf, p)
    assert max(abs(new[k] - mf[k]) for k in mf) > 1e-3
    assert abs(sum(new.values()) - 1) < 1e-14 and abs(new["10"] + new["11"] - c) < 1e-14


@pytest.mark.parametrize(("p", "c"), GRID)
def test_transfer_matrix_relations(p, c):
    q, d = 1 - p, 1 - c
    pair = pair_probabilities(p, c)
    z = d / c  # fugacity giving density c
    t = np.array([[pair["00"], np.sqrt(z) * pair["01"]], [np.sqrt(z) * pair["10"], z * pair["11"]]])
    lam_m, lam_p = np.sort(np.linalg.eigvalsh(t))[[0, 1]]
    if abs(lam_m) > abs(lam_p):
        lam_m, lam_p = lam_p, lam_m
    assert abs(lam_p - d) < 1e-14
    # lambda_pm with A = trace (corrected); the printed A = P00 + z P10 is not the trace.
    a = pair["00"] + z * pair["11"]
    disc = np.sqrt(a * a + 4 * q * z * pair["10"] ** 2)
    assert abs((a + disc) / 2 - max(lam_p, lam_m)) < 1e-14
    assert abs((a - disc) / 2 - min(lam_p, lam_m)) < 1e-14
    a_printed = pair["00"] + z * pair["10"]
    if abs(pair["10"] - pair["11"]) > 1e-3:
        disc = np.sqrt(a_printed**2 + 4 * q * z * pair["10"] ** 2)
        assert abs((a_printed + disc) / 2 - max(lam_p, lam_m)) > 1e-4
    # The printed c lambda_+ relation holds as printed.
    b = lam_p - pair["00"]
    rhs = b * (pair["10"] ** 2 + b * pair["11"]) / (pair["10"] ** 2 + b * b / z)
    assert abs(c * lam_p - rhs) < 1e-14
    # <n_j n_(j+r)> - c^2 = c d (lambda_-/lambda_+)^r, so xi = 1/ln|lambda_+/lambda_-|.
    xi = correlation_length(p, c)
    assert abs(xi - 1 / np.log(abs(lam_p / lam_m))) < 1e-12 * max(1, xi)
    r = np.arange(8)
    assert (
        np.max(np.abs(correlation_function(p, c, r) - c * c - c * d * (lam_m / lam_p) ** r)) < 1e-14
    )


@pytest.mark.parametrize(("p", "c", "length"), [(0.5, 0.3, 8), (0.2, 0.5, 9), (0.75, 0.6, 7)])
def test_finite_ring_trace_formula_equals_direct_sum(p, c, length):
    pair = pair_probabilities(p, c)
    got = correlation_function(p, c, np.arange(length), length=length)
    weights = {}
    for conf in itertools.product((0, 1), repeat=length):
        w = np.prod([pair[f"{conf[j]}{conf[(j + 1) % length]}"] for j in range(length)])
        weights[conf] = w
    # Solve the grand-canonical fugacity by bisection on the direct sum (independent route).
    lo, hi = -20.0, 20.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        z = np.exp(mid)
        num = sum(w * z ** sum(k) * k[0] for k, w in weights.items())
        den = sum(w * z ** sum(k) for k, w in weights.items())
        lo, hi = (mid, hi) if num / den < c else (lo, mid)
    z = np.exp(0.5 * (lo + hi))
    den = sum(w * z ** sum(k) for k, w in weights.items())
    direct = [
        sum(w * z ** sum(k) * k[0] * k[r] for k, w in weights.items()) / den for r in range(length)
    ]
    assert np.max(np.abs(got - direct)) < 1e-10
    assert abs(got[0] - c) < 1e-10


def test_finite_ring_approaches_infinite():
    r = np.arange(10)
    inf = correlation_function(0.3, 0.4, r)
    assert np.max(np.abs(correlation_function(0.3, 0.4, r, length=400) - inf)) < 1e-12


def test_xi_at_half_filling_scales_as_p_to_minus_one_half():
    ps = np.array([1e-4, 1e-6, 1e-8])
    xi = np.array([correlation_length(p, 0.5) for p in ps])
    assert np.max(np.abs(xi - 1 / (2 * np.arctanh(np.sqrt(ps))))) < 1e-6 * xi.max()
    slopes = np.diff(np.log(xi)) / np.diff(np.log(ps))
    assert np.max(np.abs(slopes + 0.5)) < 1e-3
    # xi is largest at c = 1/2 (z = 1).
    cs = np.linspace(0.05, 0.95, 19)
    assert np.argmax([correlation_length(0.1, c) for c in cs]) == 9
    assert abs(exact_vmax1(1, 0.1, 0.5).extra["fugacity"] - 1) < 1e-15


@pytest.mark.parametrize(("p", "c"), GRID)
def test_jam_sizes(p, c):
    r = exact_vmax1(1, p, c)
    pair = r.extra["pair_probabilities"]
    jams = r.jam_sizes
    assert abs(jams.sum() - 1) < 1e-14
    # Mean jam length = cars per site / jams per site = c / P(1,0).
    assert abs(np.arange(1, jams.size + 1) @ jams - c / pair["10"]) < 1e-10
    # The printed 1/N_J prefactor is normalised only at c = 1/2.
    a = pair["11"] / c
    printed = (pair["01"] / (1 - c)) * a ** np.arange(jams.size) * (1 - a) / (pair["10"] / c)
    assert abs(printed.sum() - c / (1 - c)) < 1e-10


def test_edges_orderings_and_errors():
    for p in (0.0, 1.0):
        for c in (0.0, 1.0):
            assert exact_vmax1(1, p, c).flow == 0.0
    assert exact_vmax1(1, 0.0, 0.3).flow == pytest.approx(0.3, abs=1e-15)
    assert exact_vmax1(1, 1.0, 0.3).flow == 0.0
    r = exact_vmax1(1, 0.5, 0.3, ordering="R1234")
    assert np.array_equal(r.velocity_distribution, r.g)
    assert exact_vmax1(1, 0.5, 0.3).velocity_distribution.tolist() == [0.0, 1.0]
    assert len(exact_vmax1(1, 0.5, [0.1, 0.2])) == 2
    assert correlation_length(0.0, 0.5) == np.inf
    with pytest.raises(ParameterError, match="vmax must be 1"):
        exact_vmax1(2, 0.5, 0.3)
    with pytest.raises(ParameterError, match="distance"):
        correlation_function(0.5, 0.3, -1)
    with pytest.raises(ParameterError, match="distance"):
        correlation_function(0.5, 0.3, 5, length=5)


def test_transfer_matrix_needs_the_fugacity_away_from_half_filling():
    # xi from lambda_-/lambda_+ of P~(z): right at z = (1 - c)/c, wrong at z = 1 unless c = 1/2
    # (the numbers quoted in docs/simulation.md).
    def xi_at(p, c, z):
        pair = pair_probabilities(p, c)
        rz = np.sqrt(z)
        t = np.array([[pair["00"], rz * pair["01"]], [rz * pair["10"], z * pair["11"]]])
        small, large = sorted(np.linalg.eigvalsh(t), key=abs)
        return 1 / np.log(abs(large / small))

    assert abs(xi_at(0.5, 0.2, 4.0) - correlation_length(0.5, 0.2)) < 1e-12
    assert round(correlation_length(0.5, 0.2), 3) == 0.427
    assert round(xi_at(0.5, 0.2, 1.0), 3) == 0.296
    assert abs(xi_at(0.5, 0.5, 1.0) - correlation_length(0.5, 0.5)) < 1e-12
