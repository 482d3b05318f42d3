"""The command line's JSON, recorded before the engine restructuring, must not change.

Monte Carlo outputs must be bit-identical for the same seed (the same random numbers drive
the same updates, whatever the code layout) on any x86-64 machine: the kernels count in
integers, and the estimates are formed from the counts by ``+ - * /``, ``sqrt`` and
``hypot`` in an order that numpy fixes (its pairwise summation gives the same bits whichever
SIMD extension it dispatches to; checked with ``NPY_DISABLE_CPU_FEATURES``). The fields of
:data:`DISPATCHED` are the exception: they pass through code that the CPU picks at run time
(OpenBLAS's LAPACK/BLAS kernels, libm's and numpy's ``log``), whose last bits differ from one
processor to the next; they are compared to the relative tolerance stated there, field by
field, and ``test_dispatched_tolerance_covers_the_fit`` checks that tolerance against the
fit's condition number.

Exact enumeration and theory outputs are solver results (a sparse LU, Newton iterations),
compared to 1e-11, absolute and relative: see :data:`SOLVED`. One recorded difference is
intended: every theory now cuts its geometric tails by one rule
(``nasch.theory._markov.geometric_tail``), where the methods used different off-by-one rules,
so a theory's distribution may be longer or shorter than recorded by terms below
:data:`TAIL_TERM`; those terms are checked, not ignored.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cases import CASES, OUTPUTS, run_case, spacetime_rows

RECORDED = json.loads(OUTPUTS.read_text())
#: Fields that are not results: a measured wall time, and the solver's iteration count (COMF
#: used to count only its second, polishing call; the one density walk counts the whole solve).
WALL_TIME = {"seconds", "iterations"}
#: Largest term a theory distribution may gain or lose at its tail (the unified cut-off).
TAIL_TERM = 1e-16
#: Unit round-off of float64.
U = np.finfo(np.float64).eps / 2

#: The fields of a "sim-*" case compared to a relative tolerance, with the reason; every
#: other field (counts, and the estimates formed from them) must be bit-identical (``==``).
DISPATCHED: dict[str, tuple[float, str]] = {
    "correlation_length": (
        1e-12,
        "a weighted fit of ln|C(r)| (observables.estimators._fit_xi): np.polyfit is LAPACK's "
        "dgelsd through OpenBLAS, whose kernels (picked for the CPU at run time) round "
        "differently, and ln is libm's FMA or SSE2 code or numpy's AVX-512 code, 1 ulp apart. "
        "A backward error of (m n + 1) u moves xi by the fit's condition number times that: "
        "9e-14 for the recorded fit (kappa = 91, m n = 8); 1e-12 leaves the factor 10 that "
        "test_dispatched_tolerance_covers_the_fit asks for. The jackknife stderr is null in "
        "every recorded case (compared to the same tolerance: null must stay null).",
    ),
}
#: Tolerance (absolute and relative) of the exact and theory cases, from the solvers'
#: conditioning. exact-ring: a sparse LU of the 54-state bordered system, condition 68, so
#: a forward error below kappa n u = 4e-13 on any BLAS. Theories: Newton stops at the latest
#: where the residual reaches its polish goal 1e-12; at the recorded solutions
#: ``|J^+|_inf <= 36``, so two stopping points differ by <= 4e-11 in the unknowns (logits)
#: and half that in the probabilities (the softmax's derivatives sum to <= 1/2). The
#: recorded solves end at residuals <= 5e-16 (their ``residual`` fields, compared
#: absolutely), and the largest difference measured under the OpenBLAS core types Haswell,
#: Sandybridge, Nehalem and Prescott is 1.6e-15.
SOLVED = 1e-11


def _close(a, b, path="", tails=False, rtol=SOLVED, atol=SOLVED) -> None:
    """Same structure; numbers equal to ``atol + rtol |a|`` (``np.isclose``).

    ``tails``: lists of numbers may differ in length by trailing terms below ``TAIL_TERM``.
    """
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), path
        for key in set(a) - WALL_TIME:
            _close(a[key], b[key], f"{path}.{key}", tails, rtol, atol)
    elif isinstance(a, list):
        assert isinstance(b, list), path
        if tails and a and b and all(isinstance(x, float) for x in a + b):
            n = min(len(a), len(b))
            assert all(abs(x) < TAIL_TERM for x in a[n:] + b[n:]), (path, len(a), len(b))
            a, b = a[:n], b[:n]
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]", tails, rtol, atol)
    elif isinstance(a, float) and not isinstance(b, str):
        assert isinstance(b, float), (path, a, b)  # a null (NaN) must stay null
        assert np.isclose(b, a, rtol=rtol, atol=atol), (path, a, b)
    else:
        assert a == b, (path, a, b)


def _compare_monte_carlo(recorded: dict, got: dict) -> None:
    """Every field ``==``, except those of :data:`DISPATCHED` (to their relative tolerance)."""
    assert sorted(got) == sorted(recorded)
    for key, want in recorded.items():
        if key in DISPATCHED:
            _close(want, got[key], key, rtol=DISPATCHED[key][0], atol=0.0)
        else:
            assert got[key] == want, key


@pytest.mark.parametrize("name", [n for n in CASES if not n.startswith("theory")])
def test_monte_carlo_and_exact_output_is_bit_identical(name):
    got = run_case(CASES[name])
    if name.startswith("sim"):
        _compare_monte_carlo(RECORDED[name], got)
    else:
        _close(RECORDED[name], got)


@pytest.mark.parametrize("name", [n for n in CASES if n.startswith("theory")])
def test_theory_output_is_unchanged(name):
    _close(RECORDED[name], run_case(CASES[name]), tails=True)


def test_spacetime_is_bit_identical():
    assert spacetime_rows() == RECORDED["spacetime"]


def _refit(case: dict) -> tuple[float, float, tuple[int, int]]:
    """``(xi, condition number of xi, shape of the fit)`` from a case's recorded ``C(r)``.

    The same fit as ``_fit_xi`` (the leading run of ``r >= 1`` with ``|C| > 3 se``, ``ln|C|``
    weighted by ``|C| / se``), solved as ``min |A x - b|``. The condition number of the
    slope (so of ``xi = -1 / slope``) under normwise relative perturbations of ``A`` and
    ``b`` is Wedin's bound (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
    Thm. 20.1), ``kappa(A) (2 + (kappa(A) + 1) |r| / (|A| |x|))``, times ``|x| / |slope|``
    for the one component.
    """
    corr = np.array([e["value"] for e in case["correlation"]], dtype=float)
    se = np.array([np.nan if e["stderr"] is None else e["stderr"] for e in case["correlation"]])
    r = np.arange(corr.size)
    ok = (np.abs(corr) > 3.0 * se) & (r >= 1) & np.isfinite(corr)
    stop = 1
    while stop < corr.size and ok[stop]:
        stop += 1
    c, s = corr[1:stop], se[1:stop]
    w = np.abs(c) / s if np.all(s > 0) else np.ones(c.size)
    a = np.vander(r[1:stop].astype(float), 2) * w[:, None]
    b = np.log(np.abs(c)) * w
    x = np.linalg.lstsq(a, b, rcond=None)[0]
    k2 = np.linalg.cond(a)
    resid = np.linalg.norm(b - a @ x) / (np.linalg.norm(a, 2) * np.linalg.norm(x))
    kappa = np.linalg.norm(x) / abs(x[0]) * k2 * (2.0 + (k2 + 1.0) * resid)
    return -1.0 / x[0], kappa, a.shape


def test_dispatched_tolerance_covers_the_fit():
    # The tolerance must exceed kappa x backward error ((m n + 1) u: LAPACK's least squares
    # is backward stable to a small multiple of m n u, ln adds 1 ulp to b) by a factor 10
    # for LAPACK's unstated constant. A new golden case with a worse fit fails here.
    rtol = DISPATCHED["correlation_length"][0]
    fits = 0
    for name, case in RECORDED.items():
        xi = case.get("correlation_length") if name.startswith("sim") else None
        if not xi or xi["value"] is None:
            continue
        # The jackknife error bar's error is value / stderr times larger; none is recorded.
        assert xi["stderr"] is None, (name, "a jackknife stderr needs its own tolerance")
        value, kappa, (m, n) = _refit(case)
        assert value == pytest.approx(xi["value"], rel=rtol), name  # the same fit
        assert 10.0 * kappa * (m * n + 1) * U <= rtol, (name, kappa)
        fits += 1
    assert fits >= 1  # the table is not vacuous
