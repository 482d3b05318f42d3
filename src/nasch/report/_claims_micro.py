"""Claims about correlations, headways, jams, the deterministic limits and Garden-of-Eden states.

Secs. 3.4, 4.2-4.4, 5.1-5.2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._results import column
from ..exact.ring_vmax1 import ring_vmax1
from ..figures import array_columns, select
from ..theory import correlation_length
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, fmt, nanmax, zscore
from ._data import ReportData
from ._plan import HEADWAY_V1, HEADWAY_V5, JAM

#: Column stems of the sweep tables (and of the exact correlation length, ``xi_theory``).
XI, HEADWAY, JAM_SIZE = (
    column(q) for q in ("correlation_length", "headway_distribution", "jam_sizes")
)


def c_xi_law(data: ReportData) -> Claim:
    """Evaluate Sec. 4.3: ξ(c=1/2) ∝ p^(-1/2) for p→0 (vmax=1).

    Criterion: the log-log slope of the exact ξ(p) at c=1/2 over p <= 1e-3 is within 0.01 of
    -1/2. The slope of the simulated ξ and its distance to the exact ξ at each simulated p are
    given as numbers (with at least two simulated p), not judged.

    Parameters
    ----------
    data : ReportData
        The report's data; reads the extra data ``xi_theory`` and sweep ``xi_vmax1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If they are missing (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    th = data.extra("xi_theory")
    small = th[th["p"] <= 1e-3]
    slope = float(np.polyfit(np.log(small["p"]), np.log(small[XI]), 1)[0])
    sim = select(data.table("xi_vmax1"), kind="simulate").sort_values("p")
    sim = sim[np.isfinite(sim[XI])]
    text = f"theory slope d ln ξ / d ln p = {slope:.4f} (p ≤ 1e-3)"
    agree = ""
    if len(sim) >= 2:
        s_slope = float(np.polyfit(np.log(sim["p"]), np.log(sim[XI]), 1)[0])
        # The exact value at each simulated p (an interpolation of the 40-point theory
        # grid is off by up to 0.16 %, a sizeable part of the simulation's error).
        exact = np.array([correlation_length(float(q), 0.5) for q in sim["p"]])
        z = zscore(np.abs(sim[XI] - exact), sim[f"{XI}_stderr"])
        agree = (
            f"; simulation slope {s_slope:.3f} over p={sim['p'].min():g}..{sim['p'].max():g}"
            f" (not yet asymptotic); simulated ξ vs exact: max {fmt(z.max())} s.e."
        )
    return Claim(
        "4.3",
        "ξ(c=1/2) ∝ p^(-1/2) for p→0 (vmax=1)",
        "log-log slope of the exact ξ(p) at c=1/2; criterion |slope + 1/2| < 0.01",
        text + agree,
        HOLDS if abs(slope + 0.5) < 0.01 else FAILS,
    )


def c_xi_max_half(data: ReportData) -> Claim:
    """Evaluate Sec. 4.3: for fixed p, ξ is maximal at c=1/2.

    Computed, not read: the exact vmax=1 ξ(c) on c = 0.02, 0.04, ..., 0.98 at p = 0.1, 0.5, 0.9;
    criterion: the argmax is c=1/2 at each p.

    Parameters
    ----------
    data : ReportData
        The report's data; not read (the signature of every claim).

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.
    """
    cs = np.linspace(0.02, 0.98, 49)
    parts, ok = [], True
    for p in (0.1, 0.5, 0.9):
        xi = np.array([correlation_length(p, float(c)) for c in cs])
        arg = float(cs[np.argmax(xi)])
        ok &= abs(arg - 0.5) < 1e-9
        parts.append(f"p={p:g}: argmax c={arg:g}")
    return Claim(
        "4.3",
        "For fixed p, ξ is maximal at c=1/2",
        "exact vmax=1 ξ(c) on c = 0.02, 0.04, ..., 0.98",
        "; ".join(parts),
        HOLDS if ok else FAILS,
    )


def _maxima(n: np.ndarray, v: np.ndarray, e: np.ndarray) -> list[int]:
    """Return the modes of a headway distribution that stand out of the noise.

    ``0`` if ``P_0`` exceeds ``P_1`` by 2 s.e.; and, among the ``k >= 1`` whose ``P_k``
    rises by 2 s.e. above the smallest of ``P_0..P_(k-1)`` and carries at least 0.5 %, the
    one with the largest ``P_k``. Robust to the flat, noisy top of a broad low-density peak, where
    neighbour-by-neighbour tests find no maximum.
    """
    e = np.where(np.isfinite(e), e, 0.0)
    out = []
    if len(v) > 1 and n[0] == 0 and v[0] > v[1] + 2 * e[0]:
        out.append(0)
    rises = [k for k in range(1, len(v)) if v[k] >= 0.005 and v[k] > v[:k].min() + 2 * e[k]]
    if rises:
        out.append(int(n[max(rises, key=lambda k: v[k])]))
    return out


def _headway_rows(table: pd.DataFrame, kind: str, densities) -> dict[float, list[int]]:
    out = {}
    for _, row in select(table, kind=kind).iterrows():
        if not np.isclose(densities, row["density"]).any():
            continue
        cols = array_columns(table, HEADWAY)
        n = np.array([i for i, _ in cols])
        v = np.array([row[c] for _, c in cols], float)
        e = np.array([row.get(f"{c}_stderr", np.nan) for _, c in cols], float)
        keep = np.isfinite(v)
        out[float(row["density"])] = _maxima(n[keep], v[keep], e[keep])
    return out


def c_headway_vmax1(data: ReportData) -> Claim:
    """Evaluate Sec. 4.2 (Fig. 7 left): the vmax=1 headway distribution has one maximum.

    At n=1 for small and at n=0 for large densities. The modes of P_n that stand out of the
    noise (``_maxima``) at the densities ``HEADWAY_V1``, p=0.5, for the exact and the simulated
    distribution; criterion: each has one maximum at every density, at n=1 at the smallest and
    n=0 at the largest density.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax1_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no headway distributions
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table("vmax1_p0.5")
    parts, ok = [], True
    for kind in ("exact", "simulate"):
        maxima = _headway_rows(table, kind, HEADWAY_V1)
        if not maxima:
            continue
        one = all(len(m) == 1 for m in maxima.values())
        cs = sorted(maxima)
        ends = maxima[cs[0]] == [1] and maxima[cs[-1]] == [0]
        ok &= one and ends
        parts.append(f"{kind}: " + ", ".join(f"c={c:g}: {maxima[c]}" for c in cs))
    if not parts:
        raise LookupError("no headway distributions for vmax=1")
    return Claim(
        "4.2 (Fig. 7 left)",
        "vmax=1: the headway distribution has one maximum, at n=1 "
        "for small and at n=0 for large densities",
        "positions of the local maxima of P_n (simulation: 2 s.e. above every shorter "
        "headway and at least 0.5 %), p=0.5",
        "; ".join(parts),
        HOLDS if ok else FAILS,
    )


def c_headway_vmax5(data: ReportData) -> Claim:
    """Evaluate Sec. 4.2 (Fig. 7 right): the vmax=5 headway distribution's maxima.

    Maximum at n=0 for high densities, at some n>0 for low densities, two local maxima (n=0 and
    n>0) in between: the modes of the simulated P_n that stand out of the noise (``_maxima``) at
    the densities ``HEADWAY_V5``, p=0.5; criterion: all three (partly: the two ends only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax5_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no headway distributions
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    maxima = _headway_rows(data.table("vmax5_p0.5"), "simulate", HEADWAY_V5)
    if not maxima:
        raise LookupError("no vmax=5 headway distributions")
    cs = sorted(maxima)
    low = bool(maxima[cs[0]]) and maxima[cs[0]][0] > 0
    high = maxima[cs[-1]][:1] == [0]
    two = [c for c in cs if len(maxima[c]) >= 2 and maxima[c][0] == 0]
    verdict = HOLDS if low and high and two else (PARTLY if low and high else FAILS)
    return Claim(
        "4.2 (Fig. 7 right)",
        "vmax=5: maximum at n=0 for high densities, at some "
        "n>0 for low densities, two local maxima (n=0 and n>0) in between",
        "local maxima of the simulated P_n (2 s.e. above every shorter headway, at least "
        "0.5 %), p=0.5",
        ", ".join(f"c={c:g}: {maxima[c]}" for c in cs)
        + (f"; two maxima at c = {', '.join(f'{c:g}' for c in two)}" if two else ""),
        verdict,
    )


def c_jam_sizes(data: ReportData) -> Claim:
    """Evaluate Sec. 4.4: COMF's jam sizes are exponential, the 2-cluster ones decay.

    C_n at vmax=2, p=0.75, c=0.2 (``JAM``). Criteria: COMF's C_(n+1)/C_n constant for n=1..5
    (relative spread < 1e-9: C_n = (1-P_0) P_0^(n-1)), and the 2-cluster C_n not rising for n >=
    2; holds if both, partly if one (or only one is available). The simulated C_1, C_2 and
    argmax are given for comparison.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.75``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has neither COMF nor 2-cluster jam sizes
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = select(data.table("vmax2_p0.75"), density=JAM["density"])
    parts = []

    def dist(kind, **w):
        rows = select(table, kind=kind, **w)
        if rows.empty:
            return None
        cols = array_columns(rows, JAM_SIZE)
        v = rows.iloc[0][[c for _, c in cols]].to_numpy(float)
        return v[np.isfinite(v)]

    comf, c2, sim = dist("comf"), dist("cluster", n=2), dist("simulate")
    geometric = monotone2 = None
    if comf is not None and len(comf) > 3:
        r = comf[1:6] / comf[:5]
        geometric = bool(np.ptp(r) < 1e-9 * max(r.max(), 1e-300))
        parts.append(f"COMF C_(n+1)/C_n for n=1..5: {', '.join(fmt(x) for x in r)}")
    if c2 is not None and len(c2) > 3:
        monotone2 = bool(np.all(np.diff(c2[1:12]) <= 1e-15))
        parts.append(f"2-cluster C_(n+1) ≤ C_n for n ≥ 2: {monotone2}")
    if sim is not None and len(sim):
        parts.append(
            f"simulation: C_1 = {fmt(sim[0])}, C_2 = {fmt(sim[1])}, argmax n = "
            f"{int(np.argmax(sim)) + 1}"
        )
    if geometric is None and monotone2 is None:
        raise LookupError("no COMF or 2-cluster jam sizes")
    checks = [x for x in (geometric, monotone2) if x is not None]
    verdict = HOLDS if all(checks) and len(checks) == 2 else (PARTLY if any(checks) else FAILS)
    return Claim(
        "4.4",
        "COMF's jam-size distribution is purely exponential (C_n = (1-P_0)"
        "P_0^(n-1)); the 2-cluster C_n decays for n ≥ 2",
        f"C_n at vmax={JAM['vmax']}, p={JAM['p']}, c={JAM['density']}",
        "; ".join(parts),
        verdict,
    )


def c_p0(data: ReportData) -> Claim:
    """Evaluate Sec. 5.1: at p=0, f = vmax·c for c ≤ 1/(vmax+1), else 1-c.

    Criterion: the simulated flow from random and from homogeneous starts minus min(vmax c, 1-c)
    at the ring's actual density is at most 1e-9 at every density (the dynamics is
    deterministic).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``p0``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    sim = select(data.table("p0"), kind="simulate")
    vmax = int(sim["vmax"].iloc[0])
    c = sim["density_used"] if "density_used" in sim else sim["density"]
    formula = np.minimum(vmax * c, 1 - c)
    parts, ok = [], True
    for init, rows in sim.groupby("init"):
        d = np.abs(rows["flow"] - formula[rows.index])
        bad = rows["density"][d > 1e-9]
        ok &= bad.empty
        parts.append(
            f"{init} start: max|Δf| = {fmt(d.max())}"
            + (f" (off at c = {', '.join(f'{x:g}' for x in bad)})" if len(bad) else "")
        )
    return Claim(
        "5.1",
        "p=0: f = vmax·c for c ≤ 1/(vmax+1), else 1-c",
        f"simulated flow "
        f"(vmax={vmax}, random and homogeneous starts) minus the formula at the ring's "
        "actual density; criterion 1e-9 (deterministic)",
        "; ".join(parts),
        HOLDS if ok else FAILS,
    )


def c_p1_metastable(data: ReportData) -> Claim:
    """Evaluate Sec. 5.2: at p=1, vmax=2 the state ..1..1..1.. is metastable.

    It is stationary with flow 1/3, and stopping one car destroys the flow. Criterion: the flow
    from the metastable state is 1/3 at every step (within 1e-12) and the flow with one car
    stopped is 0 at the last step (partly: one of the two).

    Parameters
    ----------
    data : ReportData
        The report's data; reads the extra data ``p1_series``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If they are missing (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    series = data.extra("p1_series")
    labels = list(dict.fromkeys(series["label"]))
    meta = series[series["label"] == labels[0]]["flow"].to_numpy()
    pert = series[series["label"] == labels[1]]["flow"].to_numpy()
    keeps = bool(np.allclose(meta, 1 / 3, atol=1e-12))
    dies = bool(pert[-1] == 0)
    t_zero = int(np.argmax(pert == 0)) if dies else -1
    return Claim(
        "5.2",
        "p=1, vmax=2: the state ..1..1..1.. is stationary with flow 1/3; "
        "stopping one car destroys the flow (metastable)",
        f"flow per step from {len(meta)} steps of each start (ring of 30 cells)",
        f"metastable: flow {fmt(meta.min())}..{fmt(meta.max())}; one car stopped: flow "
        f"{fmt(pert[0])} → {fmt(pert[-1])}" + (f" (zero from step {t_zero})" if dies else ""),
        HOLDS if keeps and dies else (PARTLY if keeps or dies else FAILS),
    )


def c_p1_vanishing(data: ReportData) -> Claim:
    """Evaluate Sec. 5.2: at p=1, vmax=2 and c > 1/3 every stationary state has zero flow.

    From random starts the metastable states have vanishing weight. Criterion: zero flow at
    every c > 1/3 from random starts (random velocities) and, where the extra data
    ``p1_exhaustive`` exist, from every configuration of the small rings.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``p1`` and, if present, the extra data
        ``p1_exhaustive``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    sim = select(data.table("p1"), kind="simulate")
    c = sim["density_used"] if "density_used" in sim else sim["density"]
    above, below = sim[c > 1 / 3 + 1e-12], sim[c <= 1 / 3 + 1e-12]
    zero = bool((above["flow"] == 0).all())
    numbers = (f"random starts: c > 1/3: max flow {fmt(above['flow'].max())} over {len(above)} "
               f"densities; c <= 1/3: max flow "
               f"{fmt(below['flow'].max()) if len(below) else 'n/a'}")  # fmt: skip
    computed = (f"simulated flow from random starts (random velocities), {data.size.replicas} "
                f"replicas of {data.size.length} cells after {data.size.warmup} steps")  # fmt: skip
    try:
        rings = data.extra("p1_exhaustive")
        dense = rings[rings["density"] > 1 / 3 + 1e-12]
        zero &= bool((dense["max_flow"] == 0).all())
        numbers += "; every configuration of small rings: " + ", ".join(
            f"L={r.length} N={r.cars}: {r.moving}/{r.configurations} keep moving "
            f"(max flow {fmt(r.max_flow)})" for r in rings.itertuples())  # fmt: skip
        computed += f"; and from every configuration of rings with L <= {rings['length'].max()}"
    except LookupError:
        pass
    return Claim("5.2", "p=1, vmax=2: for c > 1/3 all stationary states have vanishing flow; "
                 "from random starts the metastable states have vanishing weight",
                 computed, numbers, HOLDS if zero else FAILS)  # fmt: skip


def c_goe(data: ReportData) -> Claim:
    """Evaluate Sec. 3.4 (Fig. 5): the Garden-of-Eden states.

    ..0.2.. is a Garden-of-Eden state for vmax >= 2; for vmax=1 every state containing (0,1) or
    (1,1) is one. Criterion: :func:`nasch.goe.has_predecessor` finds no predecessor of ..0.2..
    at vmax=2..5 nor of ..01.. and ..11.. at vmax=1, and finds one of the controls ..10.. and
    ...1...

    Parameters
    ----------
    data : ReportData
        The report's data; reads the extra data ``goe``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If they are missing (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    table = data.extra("goe")
    fig11 = table[table["vmax"] >= 2]
    v1 = table[table["vmax"] == 1].set_index("configuration")["has_predecessor"]
    ok11 = not fig11["has_predecessor"].any()
    ok1 = (not v1["..01.."]) and (not v1["..11.."]) and v1["..10.."] and v1["...1.."]
    return Claim(
        "3.4 (Fig. 5)",
        "..0.2.. is a Garden-of-Eden state for vmax ≥ 2; for vmax=1 "
        "every state containing (0,1) or (1,1) is one",
        "nasch.goe.has_predecessor "
        "on windows of an open road (vmax=2..5; vmax=1 patterns 01, 11 and, as "
        "controls, 10, .1)",
        "; ".join(
            f"{r.configuration} vmax={r.vmax}: {'predecessor' if r.has_predecessor else 'GoE'}"
            for r in table.itertuples()
        ),
        HOLDS if ok11 and ok1 else FAILS,
    )


def c_headway_exact_vmax1(data: ReportData) -> Claim:
    """Evaluate Sec. 4.2 (Fig. 7 left): the vmax=1 headway distribution is exact (Eq. gapdist).

    Fig. 7 left: simulated P_n against the exact vmax=1 result (COMF is exact there). P_n for n
    <= 20 at the densities ``HEADWAY_V1``, p=0.5, against the exact P_n of a ring of the
    simulated size (:func:`nasch.exact.ring_vmax1`); criterion: at most K standard errors
    everywhere.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax1_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no headway distributions
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table("vmax1_p0.5")
    sim = select(table, kind="simulate")
    sim = sim[np.isclose(sim["density"].to_numpy()[:, None], HEADWAY_V1).any(axis=1)]
    if sim.empty:
        raise LookupError("no vmax=1 headway distributions")
    worst, zmax, where = 0.0, 0.0, ""
    for _, row in sim.iterrows():
        length = int(row["length"])
        exact = ring_vmax1(0.5, length=length, cars=round(row["density"] * length))
        cols = [(n, c) for n, c in array_columns(table, HEADWAY) if n <= 20]
        v = np.array([row[c] for _, c in cols], float)
        e = np.array([row[f"{c}_stderr"] for _, c in cols], float)
        ex = np.asarray(exact.headway_distribution, float)[[n for n, _ in cols]]
        d = np.abs(v - ex)
        z = nanmax(zscore(d, e))
        zmax = max(zmax, z)
        if d.max() > worst:
            worst, where = float(d.max()), f"c={row['density']:g}, n={cols[int(d.argmax())][0]}"
    return Claim(
        "4.2 (Fig. 7 left)",
        "vmax=1: the headway distribution is given exactly by Eq. (gapdist) (COMF is exact)",
        "simulated P_n (n <= 20, 5 densities, p=0.5) against the exact P_n of a ring of the "
        f"simulated size (nasch.exact.ring_vmax1); criterion <= {K:g} s.e.",
        f"max |ΔP_n| = {fmt(worst)} ({where}); max {fmt(zmax)} s.e.",
        HOLDS if zmax <= K else FAILS,
    )
