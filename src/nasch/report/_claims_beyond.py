"""Beyond the paper, second part: VDR's theories, phase separation, and cruise control.

Which theory fits VDR, the phase-separated VDR state against NaSch, and cruise control
against NaSch (sections "Beyond: ...").

The sweeps are those of :mod:`nasch.report._plan_beyond`: ``vdr_vmax2``,
``vdr_phase_separated`` and ``cruise_control``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._results import column
from ..figures.vdr import law_of, vdr_rows
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, fmt
from ._data import ReportData

__all__ = ["CLAIMS_BEYOND", "c_cruise_control", "c_vdr_best_theory", "c_vdr_distributions"]

TIME_HEADWAY, JAM_DISTANCE = (column(q) for q in ("time_headway", "jam_distances"))


def _by_density(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.set_index(rows["density"].astype(float).round(9)).sort_index()


def _law_text(law: tuple[float, ...] | None) -> str:
    return "(" + ", ".join(f"{x:g}" for x in law) + ")" if law else "NaSch"


# -- VDR at vmax = 2: which theory ------------------------------------------------------


def _methods(rows: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """(name, rows) of every theory with the law in ``rows``: MF, pMF, COMF, n-cluster."""
    out = []
    for kind in ("mf", "pmf", "comf"):
        theory = vdr_rows(rows, kind, law=True)
        if "error" in theory.columns:
            theory = theory[theory["error"].isna()]
        if not theory.empty:
            out.append((kind, theory))
    clusters = vdr_rows(rows, "cluster", law=True)
    for n in sorted(set(clusters["n"].dropna().astype(int))):
        out.append((f"{n}-cluster", clusters[clusters["n"] == n]))
    return out


def vdr_deviations(table: pd.DataFrame) -> pd.DataFrame:
    """Return, per p and method, the largest |f_theory - f_sim| over the simulated densities.

    Parameters
    ----------
    table : DataFrame
        The sweep ``vdr_vmax2``.

    Returns
    -------
    DataFrame
        Columns ``p``, ``method`` (``"mf"``, ``"pmf"``, ``"comf"``, ``"<n>-cluster"``),
        ``dev`` (the largest deviation), ``at`` (its density), ``z`` (it in standard
        errors) and ``missing`` (simulated densities the theory lacks); empty without a VDR
        simulation.
    """
    rows = []
    sims = vdr_rows(table, "simulate", law=True)
    for p in sorted(set(sims["p"].astype(float))):
        at_p = table[np.isclose(table["p"].astype(float), p)]
        sim = _by_density(vdr_rows(at_p, "simulate", law=True))
        for name, theory in _methods(at_p):
            f = _by_density(theory)["flow"].reindex(sim.index)
            d = (f - sim["flow"]).abs()
            i = d.idxmax() if d.notna().any() else np.nan
            rows.append(dict(p=p, method=name, dev=d.max(), at=i,
                             z=d[i] / sim.loc[i, "flow_stderr"] if d.notna().any() else np.nan,
                             missing=int(d.isna().sum())))  # fmt: skip
    return pd.DataFrame(rows)


def c_vdr_best_theory(data: ReportData) -> Claim:
    """Evaluate Beyond: for VDR (vmax=2) the n-cluster result approaches the simulation.

    p0=0.5: the n-cluster approximation approaches the simulation as n grows and its largest n
    is the best theory, measured by :func:`vdr_deviations` over the theories with the law.
    Criterion at each p: the deviation falls with every n and the largest n has the smallest of
    all (partly: one of the two, or at some p only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_vmax2``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no VDR simulation
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table("vdr_vmax2")
    devs = vdr_deviations(table)
    if devs.empty:
        raise LookupError("no VDR simulation in sweep vdr_vmax2")
    parts, ok = [], []
    for p, rows in devs.groupby("p"):
        rows = rows[rows["missing"] == 0]
        cl = rows[rows["method"].str.endswith("-cluster")]
        monotone = len(cl) >= 2 and bool(np.all(np.diff(cl["dev"].to_numpy()) < 0))
        best = rows.loc[rows["dev"].idxmin(), "method"]
        top = cl["method"].iloc[-1] if len(cl) else None
        ok.append((monotone, best == top))
        text = ", ".join(f"{r.method} {fmt(r.dev)} ({fmt(r.z)} s.e., c={r.at:g})"
                         for r in rows.itertuples())  # fmt: skip
        comf = "" if (rows["method"] == "comf").any() else "; COMF: not available"
        parts.append(f"p={p:g}: {text}{comf}; best {best}")
    n_ok = sum(m and b for m, b in ok)
    verdict = HOLDS if n_ok == len(ok) else (PARTLY if any(m or b for m, b in ok) else FAILS)
    sim = vdr_rows(table, "simulate", law=True)
    return Claim(
        "Beyond: VDR theories",
        "VDR (vmax=2, p0=0.5): the n-cluster approximation approaches the simulation as n "
        "grows and its largest n is the best theory",
        "max over the simulated densities of |f - f_sim|, each theory with the law p_v = "
        "(p0, p, p): MF and pMF (ordering R1234), COMF where the sweep has it, the n-cluster "
        f"approximation in R2341; simulation from a random start, L={int(sim['length'].iloc[0])}, "
        f"{int(sim['replicas'].iloc[0])} x {int(sim['steps'].iloc[0])} steps; criterion at "
        "each p: the deviation falls with every n and the largest n has the smallest of all "
        "(partly: one of the two, or at some p only)",
        "; ".join(parts),
        verdict,
    )


# -- the phase-separated VDR state against NaSch ------------------------------------------


def _entry(row: pd.Series, stem: str, i: int) -> tuple[float, float]:
    return float(row.get(f"{stem}_{i}", 0.0)), float(row.get(f"{stem}_{i}_stderr", 0.0))


def c_vdr_distributions(data: ReportData) -> Claim:
    """Evaluate Beyond: the phase-separated VDR state against NaSch.

    Its time headway has a long tail and its stopped cars stand in one compact jam, unlike NaSch
    at the same density and p. Criterion: VDR above NaSch by more than K s.e. in P(t>=3) and in
    P(d=1) (partly: one of the two); the s.e. of P(t>=3) = 1 - P(1) - P(2) is bounded by
    s.e.(P(1)) + s.e.(P(2)).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vdr_phase_separated``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks the VDR or the NaSch simulation
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table("vdr_phase_separated")
    vdr, nasch = (vdr_rows(table, "simulate", law=law) for law in (True, False))
    if vdr.empty or nasch.empty:
        raise LookupError("no VDR and NaSch simulation in sweep vdr_phase_separated")
    v, n = vdr.iloc[0], nasch.iloc[0]
    stats = {}
    for name, row in (("VDR", v), ("NaSch", n)):
        (p1, e1), (p2, e2) = _entry(row, TIME_HEADWAY, 1), _entry(row, TIME_HEADWAY, 2)
        # The tail's error: the two entries come from the same counts (a bound, |cov| <= e1 e2).
        tail = (1.0 - p1 - p2, e1 + e2)
        stats[name] = dict(p1=(p1, e1), tail=tail, d1=_entry(row, JAM_DISTANCE, 1),
                           d3=_entry(row, JAM_DISTANCE, 3))  # fmt: skip

    def gap(key: str) -> tuple[float, float]:
        (a, ea), (b, eb) = stats["VDR"][key], stats["NaSch"][key]
        return a - b, float(np.hypot(ea, eb))

    tail_d, tail_e = gap("tail")
    d1_d, d1_e = gap("d1")
    longer, compact = tail_d > K * tail_e, d1_d > K * d1_e
    # The tail's decay per step (t = 3 .. 8): a car leaves the jam with probability 1 - p0.
    p3, p8 = _entry(v, TIME_HEADWAY, 3)[0], _entry(v, TIME_HEADWAY, 8)[0]
    decay = (p8 / p3) ** (1 / 5) if p3 > 0 and p8 > 0 else np.nan

    def pm(x: tuple[float, float]) -> str:
        return f"{fmt(x[0])} ± {fmt(x[1])}"

    numbers = "; ".join(
        f"{name}: P(t=1) {pm(s['p1'])}, P(t≥3) {pm(s['tail'])}, P(d=1) {pm(s['d1'])}, "
        f"P(d=3) {pm(s['d3'])}"
        for name, s in stats.items()
    )
    numbers += (f"; VDR - NaSch: P(t≥3) {fmt(tail_d)} ({fmt(tail_d / tail_e)} s.e.), P(d=1) "
                f"{fmt(d1_d)} ({fmt(d1_d / d1_e)} s.e.); VDR P(t+1)/P(t) over t=3..8: "
                f"{fmt(decay)} (p0 = {law_of(v['braking'])[0]:g})")  # fmt: skip
    verdict = HOLDS if longer and compact else (PARTLY if longer or compact else FAILS)
    law = law_of(v["braking"])
    return Claim(
        "Beyond: VDR phase separation",
        "In the phase-separated VDR state the time headway has a long tail and the stopped "
        "cars stand in one compact jam, unlike NaSch at the same density and p",
        f"vmax={int(v['vmax'])}, c={float(v['density']):g}: VDR p_v = {_law_text(law)} from "
        f"a megajam against NaSch p={float(n['p']):g} from a random start, "
        f"L={int(v['length'])}, {int(v['replicas'])} x {int(v['steps'])} steps; time headway "
        "P(t) at one bond, distance P(d) from a stopped car to the next one ahead; s.e. of "
        "P(t≥3) = 1 - P(1) - P(2) bounded by s.e.(P(1)) + s.e.(P(2)); criterion: VDR above "
        f"NaSch by > {K:g} s.e. in P(t≥3) and in P(d=1) (partly: one of the two)",
        numbers,
        verdict,
    )


# -- cruise control against NaSch ---------------------------------------------------------


def c_cruise_control(data: ReportData) -> Claim:
    """Evaluate Beyond: cruise control raises the flow at low density only.

    Free cars at vmax never brake; the gain vanishes at higher density. Criterion: the gain f_cc
    - f_NaSch exceeds K s.e. at the lowest density and lies within K s.e. at every density from
    some higher one on (partly: the gain does not vanish). MF's gain is given for comparison.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``cruise_control``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no common density of both simulations
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table("cruise_control")
    nasch, cc = (_by_density(vdr_rows(table, "simulate", law=law)) for law in (False, True))
    common = nasch.index.intersection(cc.index)
    if not len(common):
        raise LookupError("no cruise-control and NaSch simulation at the same density")
    law = law_of(cc["braking"].iloc[0])
    vmax = len(law) - 1
    gain = cc.loc[common, "flow"] - nasch.loc[common, "flow"]
    se = np.hypot(cc.loc[common, "flow_stderr"], nasch.loc[common, "flow_stderr"])
    z = gain / se.where(se > 0)
    pos = (gain > K * se).to_numpy()
    free = np.isclose(cc.loc[common, "flow"], vmax * common.to_numpy(), rtol=0, atol=1e-12)
    # Where the gain vanishes: the lowest density from which on no gain exceeds K s.e.
    small = (np.abs(gain) <= K * se).to_numpy()
    tail_ok = np.flip(np.cumprod(np.flip(small))).astype(bool)
    vanish = common[tail_ok].min() if tail_ok.any() else np.nan
    mf_a, mf_b = (_by_density(vdr_rows(table, "mf", law=law_)) for law_ in (False, True))
    mf_gain = (mf_b["flow"] - mf_a["flow"]).reindex(common)
    c0 = common.min()
    parts = [
        f"at c={c0:g}: gain {fmt(gain[c0])} ± {fmt(se[c0])} ({fmt(z[c0])} s.e.), MF's "
        f"{fmt(mf_gain[c0])}",
        "f_cc = vmax c exactly (every car at vmax) at c = "
        + (", ".join(f"{c:g}" for c in common[free]) or "none"),
        f"largest gain {fmt(gain.max())} at c={gain.idxmax():g} (MF's largest "
        f"{fmt(mf_gain.max())} at c={mf_gain.idxmax():g})",
        f"gain within {K:g} s.e. from c={vanish:g} on (max |z| there "
        f"{fmt(np.abs(z[common >= vanish]).max())})" if np.isfinite(vanish)
        else "the gain never vanishes",
    ]  # fmt: skip
    gains_low = bool(pos[0])
    verdict = HOLDS if gains_low and np.isfinite(vanish) and vanish > c0 else (
        PARTLY if gains_low else FAILS)  # fmt: skip
    return Claim(
        "Beyond: cruise control",
        "Cruise control raises the flow at low density (free cars at vmax never brake) and "
        "the gain vanishes at higher density",
        f"flow of p_v = {_law_text(law)} against NaSch p={float(nasch['p'].iloc[0]):g}, "
        f"vmax={vmax}, random starts, L={int(cc['length'].iloc[0])}, "
        f"{int(cc['replicas'].iloc[0])} x {int(cc['steps'].iloc[0])} steps, gain f_cc - "
        "f_NaSch with its s.e.; MF in ordering R1234 (the n-cluster windows of vmax=5 are too "
        f"many, pMF cannot represent p_vmax=0); criterion: gain > {K:g} s.e. at the lowest "
        f"density and within {K:g} s.e. at every density from some higher one on (partly: "
        "the gain does not vanish)",
        "; ".join(parts),
        verdict,
    )


#: Rows for :data:`nasch.report._claims.CLAIMS` (appended at its end).
CLAIMS_BEYOND = [
    ("Beyond: VDR theories", "VDR vmax=2: which theory is best, measured", c_vdr_best_theory),
    ("Beyond: VDR phase separation", "VDR phase separation: time headways and stopped cars "
     "against NaSch", c_vdr_distributions),
    ("Beyond: cruise control", "cruise control against NaSch: the flow gain",
     c_cruise_control),
]  # fmt: skip
