"""Beyond the paper: metastability and hysteresis of the VDR model (section "Beyond: VDR").

All three read the sweep ``vdr_hysteresis`` (:func:`nasch.report._plan._vdr_sweep`): VDR
simulations from a free-flow start (upper branch) and from a megajam (lower branch) at the
same densities, and the lifetime of the free-flow state (steps until the first stopped car).
Barlovic, Santen, Schadschneider, Schreckenberg, EPJ B 5, 793 (1998) find the two branches
apart on an interval of densities below c = 1/(vmax + 1) and one branch outside it.

The branches "differ" at a density where the free-flow flow exceeds the megajam flow by more
than ``K`` standard errors and by more than :data:`TOL`. ``TOL`` keeps apart what the noise
test alone would mix: below the interval a dissolved megajam leaves platoons whose gaps relax
by a slow random walk, a flow deficit of about 1e-4 that is many standard errors at 1e4 steps
but no second branch (the branch gap inside the interval is 0.1 to 0.35).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..figures.vdr import vdr_rows
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, fmt, nanmax
from ._data import ReportData

__all__ = ["TOL", "branches", "c_vdr_branches_differ", "c_vdr_branches_meet", "c_vdr_lifetime"]

SWEEP = "vdr_hysteresis"
SECTION = "Beyond: VDR"
#: Smallest flow difference that counts as two branches (module docstring).
TOL = 0.01
#: Where the branches are expected apart for vmax = 5, p0 = 0.5, p = 0.01 (Barlovic et al.).
EXPECTED = (0.08, 0.2)


def branches(data: ReportData) -> pd.DataFrame:
    """Return both branches on their common densities, indexed by density.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_hysteresis``.

    Returns
    -------
    DataFrame
        Columns ``up``, ``down`` (flows), ``diff``, ``se`` (combined standard error), ``z``
        and ``apart`` (the criterion of the module docstring); ``attrs["run"]`` is the
        free-flow runs' ``(warmup, steps, length)``.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks the VDR simulations from either start.
    """
    table = data.table(SWEEP)
    up, down = (vdr_rows(table, "simulate", law=True, init=i) for i in ("free-flow", "megajam"))
    if up.empty or down.empty:
        raise LookupError(f"no VDR simulation from both starts in sweep {SWEEP}")
    a = up.set_index(up["density"].round(9))
    b = down.set_index(down["density"].round(9))
    common = a.index.intersection(b.index).sort_values()
    out = pd.DataFrame(index=common)
    out["up"], out["down"] = a.loc[common, "flow"], b.loc[common, "flow"]
    out["diff"] = out["up"] - out["down"]
    out["se"] = np.hypot(a.loc[common, "flow_stderr"], b.loc[common, "flow_stderr"])
    with np.errstate(divide="ignore", invalid="ignore"):
        out["z"] = np.abs(out["diff"]) / out["se"]
    out["apart"] = (out["diff"] > K * out["se"]) & (out["diff"] > TOL)
    out.attrs["run"] = (int(up["warmup"].iloc[0]), int(up["steps"].iloc[0]),
                        int(up["length"].iloc[0]))  # fmt: skip
    return out


def _run_text(br: pd.DataFrame) -> str:
    warmup, steps, length = br.attrs["run"]
    return f"rings of L={length}, warm-up {warmup} + {steps} measured steps"


def c_vdr_branches_differ(data: ReportData) -> Claim:
    """Evaluate Beyond: VDR has two branches on one interval of densities.

    vmax=5, p0=0.5, p=0.01: from a free-flow start the flow stays above the flow from a megajam
    on one interval of densities below c = 1/6. Criterion: the densities apart
    (:func:`branches`) form one interval within ``EXPECTED`` (partly: not one interval or beyond
    it; fails: none apart).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_hysteresis``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks a branch (:func:`~nasch.report.evaluate_claims`
        makes the row "not available").
    """
    br = branches(data)
    apart = br.index[br["apart"].to_numpy()]
    where = np.nonzero(br["apart"].to_numpy())[0]
    contiguous = where.size > 0 and np.all(np.diff(where) == 1)
    inside = where.size > 0 and apart.min() >= EXPECTED[0] and apart.max() <= EXPECTED[1]
    if where.size == 0:
        numbers, verdict = f"no density apart; max Δf = {fmt(br['diff'].max())}", FAILS
    else:
        rows = br.loc[apart]
        numbers = (
            f"apart at c = {apart.min():g}..{apart.max():g} ({len(apart)} of {len(br)} "
            f"densities{'' if contiguous else ', not contiguous'}); f_free - f_jam up to "
            f"{fmt(rows['diff'].max())} (at c={rows['diff'].idxmax():g}), at least "
            f"{fmt(rows['z'].min())} s.e."
        )
        verdict = HOLDS if contiguous and inside else PARTLY
    return Claim(
        SECTION,
        "VDR (vmax=5, p0=0.5, p=0.01) has two branches: from a free-flow start the flow stays "
        "above the flow from a megajam on one interval of densities below c = 1/6",
        f"flow from --init free-flow and --init megajam, {_run_text(br)}; apart: f_free - "
        f"f_jam > {K:g} s.e. and > {TOL:g}; criterion: the densities apart form one interval "
        f"within c = {EXPECTED[0]:g}..{EXPECTED[1]:g} (partly: not one interval or beyond it). "
        "The free-flow branch is metastable: its flow is that of the observation time",
        numbers,
        verdict,
    )


def c_vdr_branches_meet(data: ReportData) -> Claim:
    """Evaluate Beyond: outside that interval the two VDR branches meet.

    Criterion: |f_free - f_jam| <= max(K s.e., ``TOL``) at every density below and above the
    interval where the branches are apart (partly: densities on one side only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_hysteresis``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, lacks a branch, or the branches are nowhere apart
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    br = branches(data)
    apart = br["apart"].to_numpy()
    if not apart.any():
        raise LookupError("the branches are nowhere apart, so there is no outside")
    lo, hi = br.index[apart].min(), br.index[apart].max()
    below, above = br[br.index < lo], br[br.index > hi]
    parts, ok = [], True
    for name, rows in (("below", below), ("above", above)):
        if rows.empty:
            parts.append(f"no density {name}")
            continue
        d = rows["diff"].abs()
        met = (d <= np.maximum(K * rows["se"], TOL)).all()
        ok &= bool(met)
        parts.append(f"{name} ({len(rows)} densities, c = {rows.index.min():g}.."
                     f"{rows.index.max():g}): max|Δf| = {fmt(d.max())} = "
                     f"{fmt(nanmax(rows['z']))} s.e.")  # fmt: skip
    both = not below.empty and not above.empty
    verdict = (HOLDS if both else PARTLY) if ok else FAILS
    return Claim(
        SECTION,
        "Outside that interval the two VDR branches meet",
        f"the same runs; meet: |f_free - f_jam| ≤ max({K:g} s.e., {TOL:g}) at every density "
        f"outside c = {lo:g}..{hi:g}; partly: densities on one side only",
        "; ".join(parts),
        verdict,
    )


def c_vdr_lifetime(data: ReportData) -> Claim:
    """Evaluate Beyond: the VDR free-flow state lives the longer the lower the density.

    Steps until the first car at rest from a free-flow start. Criterion: the censored fraction
    does not rise with c, no mean rises by more than K s.e. between neighbours, and some mean
    lies above a later one by more than K s.e. (partly: the last is not resolved).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_hysteresis``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no lifetime rows
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    life = vdr_rows(data.table(SWEEP), "lifetime", law=True)
    if life.empty:
        raise LookupError(f"no lifetime rows in sweep {SWEEP}")
    life = life.set_index(life["density"].round(9)).sort_index()
    cens = life["lifetime_censored"].to_numpy(float)
    horizon = int(life["lifetime_steps"].iloc[0])
    finite = life[(cens < 1.0) & (life["lifetime"] > 0)]
    all_alive = life.index[cens >= 1.0]
    cens_falls = bool(np.all(np.diff(cens) <= 0))
    t, e = finite["lifetime"].to_numpy(float), finite["lifetime_stderr"].to_numpy(float)
    rises = [i for i in range(len(t) - 1) if t[i + 1] - t[i] > K * np.hypot(e[i], e[i + 1])]
    # A resolved fall: some mean above a later one by > K s.e. (the first may be mostly
    # censored, with a wide error).
    drops = [
        (t[i] - t[j]) / np.hypot(e[i], e[j]) for i in range(len(t)) for j in range(i + 1, len(t))
    ]
    resolved = bool(drops) and nanmax(drops) > K
    parts = [f"no stopped car within {horizon} steps in any replica at c = "
             + (", ".join(f"{c:g}" for c in all_alive) or "none")]  # fmt: skip
    parts += [
        f"c={c:g}: {fmt(row.lifetime)} ± {fmt(row.lifetime_stderr)}"
        + (f" ({fmt(row.lifetime_censored * 100)} % censored)" if row.lifetime_censored else "")
        for c, row in finite.iterrows()
    ]
    parts.append(f"largest fall {fmt(nanmax(drops) if drops else np.nan)} s.e.")
    if cens_falls and not rises and resolved:
        verdict = HOLDS
    elif cens_falls and not rises:
        verdict = PARTLY
    else:
        verdict = FAILS
    return Claim(
        SECTION,
        "The VDR free-flow state lives the longer the lower the density: beyond the run below "
        "c ≈ 1/6, a falling number of steps above",
        f"steps until the first car at rest from --init free-flow, {int(life['replicas'].iloc[0])} "
        f"replicas of L={int(life['length'].iloc[0])} per density, runs of {horizon} steps "
        "(censored replicas: exponential MLE, time at risk / stops); criterion: censored "
        f"fraction not rising with c, no rise of the mean by > {K:g} s.e. between neighbours "
        f"and some mean above a later one by > {K:g} s.e. (partly: not resolved)",
        "; ".join(parts),
        verdict,
    )
