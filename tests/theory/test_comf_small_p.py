"""COMF in free flow at small p (VDR vmax = 5, p0 = 0.5, p = 0.01, Barlovic et al.): the
nearly null-recurrent level chain, where G's round-off and the logits stalled Newton."""

import numpy as np
import pytest
import scipy.linalg
from test_comf_braking_law import _literal

from nasch.theory import _comf, _qbd, comf

VDR5 = (0.5,) + (0.01,) * 5
LOW = [0.002, 0.005, 0.02, 0.05, 0.1]
#: Unit round-off of float64.
U = np.finfo(np.float64).eps / 2


def _tail_error(r) -> float:
    """Bound on the round-off of COMF's normalisation: ``gamma_3m |s1| |L| |U| |t|``.

    The table ``P_n(v)`` is ``pi_0, pi_1, pi_1 R, pi_1 R^2, ...``, normalised by the closed
    form ``pi_0 1 + pi_1 t`` with ``t = (I - R)^-1 1`` from a dense LU (m = 25 phases). The
    LU's backward error is ``|dA| <= gamma_3m |L| |U|`` (Higham, *Accuracy and Stability of
    Numerical Algorithms*, 2nd ed., Thm. 9.3), which moves ``pi_1 t`` by at most
    ``|s1| |dA| |t|``, ``s1 = pi_1 (I - R)^-1``; every other step (the levels' products, the
    sums) is far smaller (a long-double recursion of the levels gives the same sum). Near null
    recurrence this is what grows: 2e-10 at c = 0.002, where ``cond(I - R) = 1e9`` and the
    errors measured under four OpenBLAS core types reach 7e-13; 2e-12 at c = 0.1.
    """
    st = _comf._Chain(5, VDR5, extended=False).stationary(r.g)
    a = np.eye(st.rate.shape[-1]) - st.rate.real
    perm, lower, upper = scipy.linalg.lu(a)
    t = np.linalg.solve(a, np.ones(a.shape[0]))
    m3 = 3 * a.shape[0] * U
    return m3 / (1 - m3) * float(np.abs(st.s1.real) @ np.abs(perm @ lower) @ np.abs(upper) @ t)


@pytest.fixture(scope="module")
def free_flow():
    return comf(5, VDR5, LOW)


def test_low_densities_converge_in_free_flow(free_flow):
    for c, r in zip(LOW, free_flow, strict=True):
        assert r.residual <= 1e-10
        # Free flow: every car at vmax but the few that braked (g_4 ~ p).
        assert c * (5 - 0.01) * (1 - 1e-3) < r.flow <= 5 * c
        assert r.g[5] > 0.98 and r.g[0] < 1e-10


def test_free_flow_sum_rules_and_self_consistency(free_flow):
    for c, r in zip(LOW, free_flow, strict=True):
        pn = r.extra["P_nv"]
        tail = _tail_error(r)
        norm = pn.sum()
        assert norm == pytest.approx(1.0, abs=tail)  # (COMFnorm)
        headways = np.arange(pn.shape[0]) + 1.0
        # (COMFdensity) is one of the solver's equations (c mean - 1, to its residual); the
        # closed-form mean passes through (I - R)^-1 twice.
        mean = headways @ pn.sum(axis=1)
        assert mean == pytest.approx(1.0 / c, rel=r.residual + 2 * tail)
        moved, new, dist = _literal(VDR5, r)
        # G_alpha = g_alpha: the solver's equations for alpha >= 1 hold to its residual in the
        # closed form (alpha = 0 is 1 minus the others: vmax residuals). The loops rebuild G
        # from the table, which the normalisation's error scales by ``norm`` (that error,
        # measured), and add at most (terms summed) u by sequential summation.
        solved = np.full(r.g.size, r.residual)
        solved[0] *= r.g.size - 1
        atol = solved + abs(norm - 1.0) + 2 * pn.size * U
        assert np.all(np.abs(moved - r.g) <= atol), (c, np.abs(moved - r.g), atol)
        # Stationarity scales both sides by ``norm``; what is left is R's round-off and the
        # loops' (a dozen terms per entry): ~1e-16, measured <= 1e-16 on every core type.
        step = max(abs(new.get(key, 0.0) - prob) for key, prob in dist.items())
        assert step < 1e-13  # P is stationary under the master equation, built by loops


def test_nasch_small_p_agrees_with_vdr_in_free_flow():
    # c = 0.05 stalled at a residual of 7e-9 before; in free flow cars hardly ever stop
    # (g_0 ~ 1e-15), so p0 cannot matter.
    r = comf(5, 0.01, 0.05)
    assert r.residual <= 1e-10
    assert r.flow == pytest.approx(comf(5, VDR5, 0.05).flow, abs=1e-10)


def test_g_is_stochastic_near_null_recurrence(free_flow):
    # The level blocks at the free-flow solution c = 0.002: a drift of ~1e-2 levels a step.
    r = free_flow[0]
    chain = _comf._Chain(5, VDR5, extended=False)
    m = chain.size
    a = (chain.coef[1] @ r.g).reshape(m, 3 * m)
    g = _qbd._down(a[:, 2 * m :], a[:, m : 2 * m], a[:, :m])
    # Divided by its row sums: summing again leaves at most m u (m = 25 terms).
    assert np.max(np.abs(g.sum(axis=1) - 1.0)) <= m * U
    assert np.min(g) >= 0.0
    # It solves G = A2 + A1 G + A0 G^2 (the division did not move it off the solution).
    resid = a[:, :m] + a[:, m : 2 * m] @ g + a[:, 2 * m :] @ g @ g - g
    assert np.max(np.abs(resid)) < 1e-13


def test_the_fold_keeps_the_congested_branch():
    # p = 0.01: free flow up to c = 0.125 (flow ~ 4.99 c), congested from c = 0.15.
    free, jam = comf(5, VDR5, [0.125, 0.15])
    assert free.flow == pytest.approx(0.125 * 4.99, rel=2e-3) and free.g[0] < 1e-9
    assert jam.flow < 0.55 and jam.g[0] > 0.01


@pytest.mark.slow
def test_whole_low_density_curve_converges():
    # The report's curve (122 densities; 51 failed before). Its time (about 10 s on a loaded
    # 2-core machine, 340 s before) is a benchmark figure: benchmarks/bench_theory.py --comf.
    results = comf(5, VDR5, np.linspace(0.002, 0.25, 122))
    assert max(r.residual for r in results) <= 1e-10
    assert all(0.0 < r.flow <= 5 * r.density for r in results)
