"""Beyond the paper: open roads.

The simulated phase diagrams against the exact vmax = 1 solution, and the decay of the
maximal-current density profile at vmax = 5.

The vmax = 1 rows read the sweep ``open_vmax1``: Monte Carlo over an (alpha, beta) grid
(kind ``open``), the exact long road at every point (``open-limit``) and, in the
maximal-current phase, the enumeration of short roads (``open-exact``, L = 8, 10, 12). In
that phase a road of L cells carries more than the long road, by ``b/L + c/L^2``
(``docs/exact.md``, section 4); ``b`` and ``c`` are fitted to the enumerated excesses at each
point and the simulation is compared with ``J + b/L + c/L^2``. In the low- and high-density
phases the excess falls geometrically with L and is not corrected. Points on the
coexistence line ``alpha = beta`` (a wandering domain wall, slow convergence) are left out.

The exponent row reads ``open_profile``: independent runs (``copy``) of the vmax = 5 road at
``alpha = beta = 1``, p = 1/2. ``rho(x) = rho_b + A x^(-a)`` is fitted (least squares,
unweighted) to the mean profile at distances ``x`` (cell index + 1) from the entrance in
``[X_MIN, L/4)``, and the error of ``a`` is the jackknife over the runs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import curve_fit

from ..observables.result import DRIFT_LIMIT
from ._compare import FAILS, HOLDS, NOT_RELAXED, NOT_RESOLVED, PARTLY, Claim, K, fmt
from ._data import ReportData
from ._plan_open import OPEN_PROFILE, OPEN_SWEEPS

__all__ = [
    "EXPONENT",
    "EXPONENT_BOUNDS",
    "X_MIN",
    "c_open_boundaries",
    "c_open_exponent",
    "c_open_vmax1_exact",
    "fit_decay",
    "open_profile_fit",
    "open_vmax1_comparison",
    "profile_matrix",
]

SWEEP_V1, SWEEP_V5, SWEEP_PROFILE = OPEN_SWEEPS
#: The exponent of the maximal-current profile found by Cheybani, Kertész and Schreckenberg.
EXPONENT = 2.0 / 3.0
#: First distance from the entrance in the fit: beyond the "buffer" cells where the cars that
#: just entered still accelerate (a few vmax).
X_MIN = 16
#: The exponents the fit may take; a fit that ends on either bound is not a measurement.
EXPONENT_BOUNDS = (0.05, 3.0)
#: A jackknife error of the exponent above this cannot tell 2/3 from 1/2 (TASEP) or 1.
MAX_EXPONENT_ERROR = 0.1
_SHORT = ("low-density", "high-density", "maximal-current")


def _key(frame: pd.DataFrame) -> pd.MultiIndex:
    return pd.MultiIndex.from_arrays([frame["alpha"].round(9), frame["beta"].round(9)])


def open_vmax1_comparison(table: pd.DataFrame) -> pd.DataFrame:
    """Compare every simulated (alpha, beta) of the vmax = 1 sweep with the exact solution.

    Parameters
    ----------
    table : DataFrame
        The sweep ``open_vmax1``.

    Returns
    -------
    DataFrame
        One row per simulated (alpha, beta): the exact ``phase``, the long-road current
        ``limit``, the finite-road ``correction`` (maximal-current phase, else 0), the
        simulated ``current`` and ``current_stderr``, its deviation ``z`` in standard errors
        from ``limit + correction``, the bulk densities (``bulk_density``,
        ``limit_density``), the ``drift`` and the road ``length``.

    Raises
    ------
    LookupError
        If there is no simulation or no exact limit, or a simulated point lacks its limit
        or, in the maximal-current phase, its enumeration.
    """
    sim = table[table["kind"] == "open"]
    lim = table[table["kind"] == "open-limit"]
    if sim.empty or lim.empty:
        raise LookupError(f"no open-road simulation or exact limit in sweep {SWEEP_V1}")
    sim = sim.set_index(_key(sim))
    lim = lim.set_index(_key(lim))
    ex = table[table["kind"] == "open-exact"]
    ex = ex.set_index(_key(ex)) if not ex.empty else ex
    rows = []
    for key, r in sim.iterrows():
        if key not in lim.index:
            raise LookupError(f"no exact limit at alpha, beta = {key} in sweep {SWEEP_V1}")
        limit = lim.loc[key]
        corr = 0.0
        if limit["phase"] == "maximal-current":
            if ex.empty or key not in ex.index:
                raise LookupError(f"no enumeration at alpha, beta = {key} in sweep {SWEEP_V1}")
            e = ex.loc[[key]]
            lengths = e["length"].to_numpy(float)
            excess = e["current"].to_numpy(float) - limit["current"]
            design = np.stack([1.0 / lengths, 1.0 / lengths**2], axis=1)
            b, c = np.linalg.lstsq(design, excess, rcond=None)[0]
            corr = b / r["length"] + c / r["length"] ** 2
        expected = limit["current"] + corr
        rows.append(
            dict(
                alpha=key[0],
                beta=key[1],
                phase=limit["phase"],
                limit=limit["current"],
                correction=corr,
                current=r["current"],
                current_stderr=r["current_stderr"],
                z=(r["current"] - expected) / r["current_stderr"],
                bulk_density=r["bulk_density"],
                limit_density=limit["bulk_density"],
                drift=r.get("drift_current", np.nan),
                length=int(r["length"]),
            )
        )
    return pd.DataFrame(rows)


def _unrelaxed(cmp: pd.DataFrame) -> str | None:
    bad = cmp[~(cmp["drift"].abs() <= DRIFT_LIMIT)]
    if bad.empty:
        return None
    where = ", ".join(
        f"(alpha={a:g}, beta={b:g}): drift {z:.1f} s.e."
        for a, b, z in bad[["alpha", "beta", "drift"]].head(3).to_numpy()
    )
    return f"{NOT_RELAXED}: {len(bad)} point(s), {where}"


def c_open_vmax1_exact(data: ReportData) -> Claim:
    """Evaluate Beyond: the simulated vmax=1 open-road current is the exact one.

    In each phase (de Gier and Nienhuis; Evans, Rajewsky and Speer), at the points off the
    coexistence line: (J_sim - J_exact)/s.e. with J_exact the long road's current plus the
    finite-road excess in the maximal-current phase (:func:`open_vmax1_comparison`); criterion
    max |z| <= K. The verdict is "not relaxed" where a point's drift exceeds the drift limit.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``open_vmax1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, lacks an exact point, or has no point off the coexistence
        line (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    cmp = open_vmax1_comparison(data.table(SWEEP_V1))
    cmp = cmp[cmp["phase"].isin(_SHORT)]
    parts, worst = [], 0.0
    for phase in _SHORT:
        rows = cmp[cmp["phase"] == phase]
        if rows.empty:
            continue
        z = np.abs(rows["z"].to_numpy(float))
        worst = max(worst, float(np.nanmax(z)))
        parts.append(f"{phase} ({len(rows)} points): max |z| = {fmt(np.nanmax(z))}")
    if not parts:
        raise LookupError(f"no point off the coexistence line in sweep {SWEEP_V1}")
    mc = cmp[cmp["phase"] == "maximal-current"]
    if len(mc):
        parts.append(
            f"finite-road excess b/L + c/L^2 in the maximal-current phase "
            f"{fmt(mc['correction'].min())}..{fmt(mc['correction'].max())}"
        )
    verdict = HOLDS if worst <= K else FAILS
    verdict = _unrelaxed(cmp) or verdict
    length = int(cmp["length"].iloc[0])
    p = float(data.table(SWEEP_V1)["p"].iloc[0])
    return Claim(
        "Beyond: open roads",
        "vmax=1: the simulated current of an open road is the exact solution's "
        "(de Gier and Nienhuis; Evans, Rajewsky and Speer) in each phase",
        f"p={p:g}, roads of L={length}, {len(cmp)} (alpha, beta) points off the coexistence line: "
        f"(J_sim - J_exact)/s.e. with J_exact the long road's current, plus b/L + c/L^2 "
        f"fitted to the enumeration of L = 8, 10, 12 in the maximal-current phase; "
        f"criterion max |z| ≤ {K:g}",
        "; ".join(parts),
        verdict,
    )


def c_open_boundaries(data: ReportData) -> Claim:
    """Evaluate Beyond: the exact vmax=1 phase boundaries separate the simulated phases.

    The boundaries are alpha_c = beta_c = 1 - sqrt(p) and alpha = beta. Each simulated point is
    classified by its own numbers: maximal current where the current is within K s.e. of the
    (finite-road) maximal current, else low or high density by its bulk density against 1/2; the
    phase that the exact boundaries give, compared. Holds when all agree, partly when at least
    80 % do.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``open_vmax1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, lacks an exact point, or has no point off the coexistence
        line (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    cmp = open_vmax1_comparison(data.table(SWEEP_V1))
    cmp = cmp[cmp["phase"].isin(_SHORT)].copy()
    if cmp.empty:
        raise LookupError(f"no point off the coexistence line in sweep {SWEEP_V1}")
    mc = cmp[cmp["phase"] == "maximal-current"]
    j_max = float(cmp["limit"].max()) + (float(mc["correction"].mean()) if len(mc) else 0.0)
    in_mc = np.abs(cmp["current"] - j_max) <= K * cmp["current_stderr"]
    side = np.where(cmp["bulk_density"] < 0.5, "low-density", "high-density")
    cmp["seen"] = np.where(in_mc, "maximal-current", side)
    agree = cmp["seen"] == cmp["phase"]
    frac = float(agree.mean())
    wrong = cmp[~agree]
    where = ", ".join(
        f"(alpha={a:g}, beta={b:g}) {s} for {t}"
        for a, b, s, t in wrong[["alpha", "beta", "seen", "phase"]].head(3).to_numpy()
    )
    verdict = HOLDS if frac == 1.0 else PARTLY if frac >= 0.8 else FAILS
    return Claim(
        "Beyond: open roads",
        "vmax=1: the exact phase boundaries alpha_c = beta_c = 1 - √p and alpha = beta "
        "separate the phases of the simulated diagram",
        "each simulated point off alpha = beta classified from its own current and bulk density "
        f"(maximal current: J within {K:g} s.e. of the largest J_exact + b/L + c/L^2; else "
        "low/high density by rho_bulk < 1/2 or > 1/2) against the exact phase; holds when "
        "all agree, partly when ≥ 80 %",
        f"{int(agree.sum())} of {len(cmp)} agree" + (f"; differ: {where}" if where else ""),
        verdict,
    )


def profile_matrix(table: pd.DataFrame) -> np.ndarray:
    """Return the density profiles of the profile runs, one row per run.

    Parameters
    ----------
    table : DataFrame
        The sweep ``open_profile``.

    Returns
    -------
    ndarray, shape (runs, length)
        The profiles, runs in the order of ``copy``.

    Raises
    ------
    LookupError
        If there are fewer than two runs.
    """
    rows = table[table["kind"] == "open"].sort_values("copy")
    if len(rows) < 2:
        raise LookupError(f"fewer than two runs in sweep {SWEEP_PROFILE}")
    length = int(rows["length"].iloc[0])
    cols = [f"density_profile_{x}" for x in range(length)]
    return rows[cols].to_numpy(float)


def _model(x, rho_b, amp, a):
    return rho_b + amp * x ** (-a)


def fit_decay(profile: np.ndarray, x_min: int = X_MIN, x_max: int | None = None) -> np.ndarray:
    """Fit ``rho(x) = rho_b + A x^(-a)`` to a profile over ``x_min <= x < x_max``.

    ``x`` = cell index + 1. Least squares, bounded: ``0 <= rho_b <= 1``, ``A >= 0`` and ``a``
    within :data:`EXPONENT_BOUNDS`.

    Parameters
    ----------
    profile : ndarray
        Density per cell.
    x_min : int, default X_MIN
        First distance fitted.
    x_max : int, optional
        End of the fit range (excluded); default ``L/4``.

    Returns
    -------
    ndarray
        ``(rho_b, A, a)``.
    """
    x_max = len(profile) // 4 if x_max is None else x_max
    x = np.arange(x_min, x_max, dtype=float)
    y = np.asarray(profile, float)[x_min - 1 : x_max - 1]
    guess = (min(max(y[-1], 0.0), 1.0), max(y[0] - y[-1], 1e-3) * x_min ** (2 / 3), 2 / 3)
    # Bounded: a density in [0, 1], a decaying excess. A short road lets the unbounded fit
    # trade the exponent against the bulk density without end (a -> 0, rho_b -> -inf).
    bounds = ([0.0, 0.0, EXPONENT_BOUNDS[0]], [1.0, np.inf, EXPONENT_BOUNDS[1]])
    return curve_fit(_model, x, y, p0=guess, bounds=bounds, maxfev=20000)[0]


def open_profile_fit(table: pd.DataFrame) -> dict:
    """Fit the mean profile and compute the jackknife errors over the runs.

    Parameters
    ----------
    table : DataFrame
        The sweep ``open_profile``.

    Returns
    -------
    dict
        ``rho_b``, ``amplitude``, ``exponent``, the errors ``rho_b_err`` and
        ``exponent_err``, ``runs``, ``length``, the fit range ``x_min``, ``x_max`` and the
        ``mean`` profile.

    Raises
    ------
    LookupError
        If there are fewer than two runs (:func:`profile_matrix`).
    """
    profiles = profile_matrix(table)
    n = len(profiles)
    full = fit_decay(profiles.mean(axis=0))
    jack = np.array([fit_decay(np.delete(profiles, i, axis=0).mean(axis=0)) for i in range(n)])
    err = np.sqrt((n - 1) / n * ((jack - jack.mean(axis=0)) ** 2).sum(axis=0))
    length = profiles.shape[1]
    return dict(
        rho_b=full[0], amplitude=full[1], exponent=full[2], rho_b_err=err[0],
        exponent_err=err[2], runs=n, length=length, x_min=X_MIN, x_max=length // 4,
        mean=profiles.mean(axis=0),
    )  # fmt: skip


def c_open_exponent(data: ReportData) -> Claim:
    """Evaluate Beyond: the vmax=5 maximal-current profile decays as x^(-a), a ≈ 2/3.

    rho(x) - rho_bulk ~ x^(-a) from the entrance (Cheybani, Kertész and Schreckenberg), fitted
    to the mean profile (:func:`open_profile_fit`); criterion |a - 2/3| <= K jackknife errors.
    "not resolved at this size" where the error exceeds ``MAX_EXPONENT_ERROR`` or the fit ends
    on a bound.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``open_profile``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has fewer than two runs
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table(SWEEP_PROFILE)
    fit = open_profile_fit(table)
    a, err = fit["exponent"], fit["exponent_err"]
    z = abs(a - EXPONENT) / err if err > 0 else np.inf
    at_bound = np.isclose(a, EXPONENT_BOUNDS, rtol=0, atol=1e-3).any() or fit["rho_b"] < 1e-4
    if at_bound or not np.isfinite(err) or err > MAX_EXPONENT_ERROR:
        verdict = NOT_RESOLVED
    else:
        verdict = HOLDS if z <= K else FAILS
    sim = table[table["kind"] == "open"]
    return Claim(
        "Beyond: open roads",
        "vmax=5, maximal-current phase: the density profile decays from the entrance as "
        "rho(x) - rho_bulk ~ x^(-a) with a ≈ 2/3 (Cheybani, Kertész and Schreckenberg)",
        f"vmax={OPEN_PROFILE['vmax']}, p={OPEN_PROFILE['p']:g}, alpha=beta=1, L={fit['length']}, "
        f"{fit['runs']} independent runs of {int(sim['replicas'].iloc[0])} roads x "
        f"{int(sim['steps'].iloc[0])} steps; fit rho_b + A x^(-a) to the mean profile over "
        f"{fit['x_min']} ≤ x < {fit['x_max']} (x = distance from the entrance); jackknife error "
        f"over the runs; criterion |a - 2/3| ≤ {K:g} errors (not resolved where the error exceeds "
        f"{MAX_EXPONENT_ERROR:g} or the fit ends on a bound: a in {EXPONENT_BOUNDS}, rho_b ≥ 0)",
        f"a = {a:.3f} ± {err:.3f} ({fmt(z)} errors from 2/3); rho_b = {fit['rho_b']:.4f} ± "
        f"{fit['rho_b_err']:.4f}",
        verdict,
    )
