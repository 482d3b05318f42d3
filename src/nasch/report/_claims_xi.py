"""Sec. 4.3 from simulation: the p^(-1/2) law of the correlation length at c = 1/(vmax+1).

With error bars on the fitted slope (vmax = 1 against the exact result; vmax = 2 and 5,
where the paper asserts "the same behaviour").
"""

from __future__ import annotations

import numpy as np

from ..theory import correlation_length
from ._compare import FAILS, HOLDS, PARTLY, Claim, fmt
from ._data import ReportData
from ._xi import XI_FIT_PMAX, Slope, fit_rows, loglog_slope, weighted_slope, xi_rows

__all__ = ["c_xi_sim_vmax1", "c_xi_vmax"]

#: A fitted slope agrees with a value when it is within this many of its standard errors.
K_SLOPE = 3.0


def _slope_text(s: Slope) -> str:
    chi = f", χ²/dof = {s.chi2 / s.dof:.3g}" if s.dof > 0 else ""
    return f"{s.slope:.4f} ± {s.stderr:.4f}{chi}"


def _fit_range(rows) -> str:
    return f"p = {rows['p'].min():g}..{rows['p'].max():g} ({len(rows)} points)"


def _unrelaxed(rows) -> str:
    bad = rows[(rows["p"] <= XI_FIT_PMAX + 1e-12) & ~rows["relaxed"]]
    if bad.empty:
        return ""
    return "; not relaxed, left out: " + ", ".join(
        f"p={r.p:g} (drift {r.drift_flow:.1f} s.e.)" for r in bad.itertuples()
    )


def _effort(data: ReportData, rows) -> str:
    r = rows.iloc[0]
    return (f"{int(r['groups']) if 'groups' in rows else '?'} groups x "
            f"{int(r['replicas'])} rings of {int(r['length'])} cells per point")  # fmt: skip


def c_xi_sim_vmax1(data: ReportData) -> Claim:
    """Evaluate Sec. 4.3 from simulation: ξ(c=1/2) ∝ p^(-1/2) for p→0 (vmax=1).

    The weighted slope of ln ξ against ln p over the relaxed points with p <= ``XI_FIT_PMAX``
    (:func:`loglog_slope`) against the same fit to the exact ξ at those p; criterion: |slope_sim
    - slope_exact| < ``K_SLOPE`` standard errors and |slope_exact + 1/2| < 0.01 (partly: the
    second only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``xi_vmax``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, has no vmax=1 point, or fewer than two relaxed ones with p
        <= ``XI_FIT_PMAX`` (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    rows = xi_rows(data, 1)
    fit = fit_rows(rows)
    if fit["p"].nunique() < 2:
        raise LookupError(f"fewer than two relaxed vmax=1 points with p <= {XI_FIT_PMAX:g}")
    sim = loglog_slope(fit)
    exact = np.array([correlation_length(float(p), 0.5) for p in fit["p"]])
    # The exact values through the same weighted fit: the slope the simulation should give
    # at these p, curvature of the crossover included.
    ref = weighted_slope(np.log(fit["p"]), np.log(exact), fit["xi_stderr"] / fit["xi"]).slope
    all_exact = np.array([correlation_length(float(p), 0.5) for p in rows["p"]])
    z = (rows["xi"] - all_exact) / rows["xi_stderr"]
    rel = rows["xi"] / all_exact - 1
    agree = abs(sim.slope - ref) < K_SLOPE * sim.stderr
    law = abs(ref + 0.5) < 0.01
    verdict = HOLDS if agree and law else (PARTLY if law else FAILS)
    return Claim(
        "4.3",
        "ξ(c=1/2) ∝ p^(-1/2) for p→0, from simulation (vmax=1)",
        f"simulated ξ (fit of ln|C(r)|, jackknife errors over {_effort(data, rows)}); weighted "
        f"least-squares slope of ln ξ vs ln p over p ≤ {XI_FIT_PMAX:g} (error from the "
        "points' errors), against the same fit to the exact ξ at those p; criterion "
        f"|slope_sim - slope_exact| < {K_SLOPE:g} s.e. and |slope_exact + 1/2| < 0.01",
        f"simulation slope {_slope_text(sim)} over {_fit_range(fit)}; exact ξ at the same p: "
        f"{ref:.4f}; simulated ξ vs exact at every p: max {fmt(float(np.nanmax(np.abs(z))))} "
        f"s.e., max relative {fmt(float(np.nanmax(np.abs(rel))))}" + _unrelaxed(rows),
        verdict,
    )


def c_xi_vmax(data: ReportData) -> Claim:
    """Evaluate Sec. 4.3 for vmax = 2, 5: ξ ∝ p^(-1/2) at c = 1/(vmax+1) too.

    ξ from the envelope of C(r), weighted slope over p <= ``XI_FIT_PMAX``; criterion per vmax:
    |slope + 1/2| < ``K_SLOPE`` standard errors (partly: it is not, but the local slope between
    the two smallest p is closer to -1/2 by more than ``K_SLOPE`` of its standard errors; a vmax
    with fewer than two relaxed points fails). Holds if both vmax hold, fails if one fails.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``xi_vmax``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no point at vmax = 2 or 5
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    parts, verdicts, effort = [], [], ""
    for vmax in (2, 5):
        rows = xi_rows(data, vmax)
        effort = _effort(data, rows)
        fit = fit_rows(rows)
        if fit["p"].nunique() < 2:
            parts.append(f"vmax={vmax}: fewer than two relaxed points with p ≤ {XI_FIT_PMAX:g}")
            verdicts.append(FAILS)
            continue
        s = loglog_slope(fit)
        # The local slope between the two smallest p: where the effective exponent goes.
        low = fit.iloc[:2]
        loc = loglog_slope(low)
        if abs(s.slope + 0.5) < K_SLOPE * s.stderr:
            verdicts.append(HOLDS)
        elif abs(loc.slope + 0.5) + K_SLOPE * loc.stderr < abs(s.slope + 0.5):
            verdicts.append(PARTLY)
        else:
            verdicts.append(FAILS)
        parts.append(
            f"vmax={vmax} (c=1/{vmax + 1}): slope {_slope_text(s)} over {_fit_range(fit)}; "
            f"local slope p={low['p'].iloc[0]:g}..{low['p'].iloc[1]:g}: "
            f"{loc.slope:.4f} ± {loc.stderr:.4f}; ξ(p={fit['p'].iloc[0]:g}) = "
            f"{fit['xi'].iloc[0]:.3g} ± {fit['xi_stderr'].iloc[0]:.2g} → {verdicts[-1]}"
            + _unrelaxed(rows)
        )
    verdict = (HOLDS if all(v == HOLDS for v in verdicts)
               else FAILS if FAILS in verdicts else PARTLY)  # fmt: skip
    return Claim(
        "4.3",
        "For vmax > 1 the correlation length at c = 1/(vmax+1) shows the same behaviour, "
        "ξ ∝ p^(-1/2) for p→0",
        "simulated ξ from the envelope of C(r) (its peaks at r = k(vmax+1); the fit over every "
        f"r measures the shape inside the period), jackknife errors over {effort}; weighted "
        f"least-squares slope of ln ξ vs ln p over p ≤ {XI_FIT_PMAX:g}; criterion "
        f"|slope + 1/2| < {K_SLOPE:g} s.e. per vmax (partly: it is not, but the local slope "
        "between the two smallest p is closer to -1/2 by more than 3 of its s.e.: the "
        "exponent is still approaching -1/2)",
        "; ".join(parts),
        verdict,
    )
