"""The paper's checkable statements, each computed from the report's data with a verdict.

Every claim function reads :class:`ReportData` and returns a :class:`Claim`; nothing here is
hard-coded but the paper's statement and the criterion. Monte Carlo agreement uses
``K = 4`` standard errors for the maximum over all densities of a figure (about 20 points:
4 s.e. keeps the chance of a false "does not hold" below 0.2 % per claim for Gaussian
errors). Systematic finite-size effects of the rings are O(1/length).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..figures import OCCUPATIONS, array_columns, select
from ._data import ReportData
from ._plan import HEADWAY_V1, HEADWAY_V5, JAM

__all__ = ["CLAIMS", "Claim", "evaluate_claims"]

K = 4.0
HOLDS, FAILS, PARTLY = "holds", "does not hold", "partly"


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    section: str
    claim: str
    computed: str = ""
    numbers: str = ""
    verdict: str = ""


def _f(x: float) -> str:
    return f"{x:.3g}" if np.isfinite(x) else str(x)


def _pair(data: ReportData, sweep: str, kind: str, col: str = "flow", **where):
    """Simulation and theory ``col`` on their common densities:
    ``(density, sim, sim_stderr, theory)``."""
    table = data.table(sweep)
    sim = select(table, kind="simulate")
    th = select(table, kind=kind, **where)
    if sim.empty or th.empty or col not in th or col not in sim:
        raise LookupError(f"no {kind} {where or ''} or simulation {col} in sweep {sweep}")
    a = sim.set_index(sim["density"].round(9).rename("c"))
    b = th.set_index(th["density"].round(9).rename("c"))
    common = a.index.intersection(b.index)
    err = a.loc[common, f"{col}_stderr"] if f"{col}_stderr" in a else np.nan
    return (
        np.asarray(common, float),
        a.loc[common, col].to_numpy(float),
        np.asarray(err, float) * np.ones(len(common)),
        b.loc[common, col].to_numpy(float),
    )


def _z(d, e) -> np.ndarray:
    """``d / e`` in standard errors. A zero error means the value did not fluctuate in any
    sample (e.g. a probability that stayed 0): its true error is unknown, so the ratio is
    NaN (0 when ``d == 0``) and such points count only through ``|d|``."""
    d, e = np.broadcast_arrays(np.asarray(d, float), np.asarray(e, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(e > 0, d / np.where(e > 0, e, 1.0), np.where(d == 0, 0.0, np.nan))
    return np.where(np.isnan(e), np.nan, z)


def _nanmax(x) -> float:
    x = np.asarray(x, float)
    return float(np.nanmax(x)) if (~np.isnan(x)).any() else np.nan


def _dev(data, sweep, kind, col="flow", **where) -> tuple[float, float]:
    """Max |sim - theory| and max |sim - theory| / stderr over densities."""
    _, s, e, t = _pair(data, sweep, kind, col, **where)
    d = np.abs(s - t)
    return float(d.max()), _nanmax(_z(d, e))


def c_exact_methods_vmax1(data: ReportData) -> Claim:
    table = data.table("vmax1_p0.5")
    exact = select(table, kind="exact").set_index("density")["flow"]
    parts, worst = [], 0.0
    for kind, where, name in [
        ("cluster", {"n": 2}, "2-cluster"),
        ("cluster", {"n": 3}, "3-cluster"),
        ("comf", {}, "COMF"),
        ("pmf", {}, "pMF"),
    ]:
        th = select(table, kind=kind, **where).set_index("density")["flow"]
        common = exact.index.intersection(th.index)
        if len(common) == 0:
            parts.append(f"{name}: not available")
            continue
        d = float(np.max(np.abs(th[common] - exact[common])))
        worst = max(worst, d)
        parts.append(f"{name}: max|Δf| = {d:.2g}")
    ok = all("not available" not in x for x in parts)
    verdict = (HOLDS if worst < 1e-8 else FAILS) if ok else (PARTLY if worst < 1e-8 else FAILS)
    return Claim(
        "3.2, 3.4, 4.1",
        "For vmax=1 the 2-cluster approximation, COMF and pMF are "
        "exact (Eq. v1flow); higher clusters give the same result",
        "max over densities of |f_method - f_exact|, p=0.5; criterion < 1e-8",
        "; ".join(parts),
        verdict,
    )


def c_sim_vs_exact_vmax1(data: ReportData) -> Claim:
    c, sim, err, exact = _pair(data, "vmax1_p0.5", "exact")
    d_inf = np.abs(sim - exact)
    table = select(data.table("vmax1_p0.5"), kind="simulate")
    numbers = f"vs infinite ring: max|Δf| = {_f(d_inf.max())} = {_f(_nanmax(_z(d_inf, err)))} s.e."
    z = _nanmax(_z(d_inf, err))
    computed = f"|f_sim - f_exact| (p=0.5, Eq. v1flow, infinite ring); criterion <= {K:g} s.e."
    try:
        from ..exact.ring_vmax1 import ring_vmax1

        length = int(table["length"].iloc[0])
        finite = np.array([ring_vmax1(0.5, length=length, cars=round(x * length)).flow
                           for x in c])  # fmt: skip
        d_fin = np.abs(sim - finite)
        z = _nanmax(_z(d_fin, err))
        numbers += (f"; vs exact ring of the simulated size (L={length}): max|Δf| = "
                    f"{_f(d_fin.max())} = {_f(z)} s.e.")  # fmt: skip
        computed = (f"|f_sim - f_exact| against the exact flow of the simulated ring "
                    f"(nasch.exact.ring_vmax1) and of the infinite ring; criterion (finite "
                    f"ring) <= {K:g} s.e.")  # fmt: skip
    except (ImportError, AttributeError, KeyError, ValueError):
        pass
    return Claim("3.2 (Fig. 3)", "Simulations agree with the exact vmax=1 fundamental diagram",
                 computed, numbers, HOLDS if z <= K else FAILS)  # fmt: skip


def c_mf_underestimates(data: ReportData) -> Claim:
    table = data.table("vmax1_p0.5")
    ex = select(table, kind="exact").set_index("density")["flow"]
    mf = select(table, kind="mf").set_index("density")["flow"]
    c = ex.index.intersection(mf.index)
    c = c[(c > 0) & (c < 1)]
    gap = ex[c] - mf[c]
    rel = gap / ex[c]
    verdict = (
        HOLDS if (gap > 0).all() and rel.max() >= 0.1 else (PARTLY if (gap > 0).all() else FAILS)
    )
    return Claim(
        "4.1 (Fig. 3)",
        "MF considerably underestimates the flow at intermediate densities (vmax=1)",
        "f_exact - f_MF at every density, p=0.5; 'considerably': largest relative deficit ≥ 10 %",
        f"f_exact > f_MF at {(gap > 0).sum()}/{len(gap)} densities; largest deficit "
        f"{_f(gap.max())} ({100 * rel.max():.1f} % at c={rel.idxmax():g})",
        verdict,
    )


def c_particle_hole(data: ReportData) -> Claim:
    parts, ok_all, positive = [], True, True
    for sweep in ("vmax1_p0.5", "vmax2_p0.5"):
        sim = select(data.table(sweep), kind="simulate")
        sim = sim[(sim["density"] >= 0.1) & (sim["density"] <= 0.9)]
        p10 = sim["cluster3_100"] + sim["cluster3_101"]
        err = np.hypot(sim["cluster3_100_stderr"], sim["cluster3_101_stderr"])
        x = (p10 - sim["density"] * (1 - sim["density"])).to_numpy(float)
        z = np.sign(x) * _z(np.abs(x), err)
        ok_all &= bool((z > K).all())
        positive &= bool((x > 0).all())
        worst = sim["density"].iloc[int(np.nanargmin(z))]
        parts.append(f"{sweep}: min z = {_f(np.nanmin(z))} (c={worst:g}) over {len(z)} densities")
    return Claim(
        "4.1",
        "Particle-hole attraction: P(1,0) > P(1)P(0) = c(1-c)",
        "simulated P(1,0) = P(1,0,0) + P(1,0,1) - c(1-c) in s.e. (z), 0.1 ≤ c ≤ 0.9; "
        f"criterion z > {K:g} everywhere (partly: all positive)",
        "; ".join(parts),
        HOLDS if ok_all else (PARTLY if positive else FAILS),
    )


def c_symmetry(data: ReportData) -> Claim:
    sim = select(data.table("vmax1_p0.5"), kind="simulate").set_index("density")
    idx = sim.index.to_numpy()
    zs, ds = [], []
    for c in idx[idx < 0.5]:
        match = idx[np.isclose(idx, 1 - c)]
        if len(match):
            a, b = sim.loc[c], sim.loc[match[0]]
            ds.append(abs(a["flow"] - b["flow"]))
            zs.append(float(_z(ds[-1], np.hypot(a["flow_stderr"], b["flow_stderr"]))))
    if not zs:
        raise LookupError("no density pairs c, 1-c")
    z = max(zs)
    return Claim(
        "4.1",
        "The vmax=1 fundamental diagram is symmetric about c=1/2 (particle-hole symmetry)",
        f"|f(c) - f(1-c)| from simulation, {len(zs)} pairs; criterion ≤ {K:g} s.e.",
        f"max = {_f(max(ds))} = {_f(z)} s.e.",
        HOLDS if z <= K else FAILS,
    )


def c_cluster_convergence(data: ReportData) -> Claim:
    devs = {}
    for n in data.size.clusters:
        try:
            devs[n] = _dev(data, "vmax2_p0.5", "cluster", n=n)
        except LookupError:
            continue
    if 4 not in devs:
        raise LookupError(
            f"4-cluster not computed at size {data.size.name}"
            if 4 not in data.size.clusters
            else "4-cluster results missing"
        )
    numbers = "; ".join(f"n={n}: {_f(d)} ({_f(z)} s.e.)" for n, (d, z) in sorted(devs.items()))
    d4, z4 = devs[4]
    peak = select(data.table("vmax2_p0.5"), kind="simulate")["flow"].max()
    decreasing = all(
        devs[a][0] >= devs[b][0] for a, b in zip(sorted(devs), sorted(devs)[1:], strict=False)
    )
    verdict = HOLDS if z4 <= K and decreasing else (PARTLY if d4 <= 0.01 * peak else FAILS)
    return Claim(
        "3.2 (Fig. 4)",
        "vmax=2, p=1/2: the n-cluster results converge rapidly; for "
        "n=4 the difference to the simulation is extremely small",
        f"max over densities of |f_sim - f_n| for each n; 'extremely small': ≤ {K:g} "
        "s.e. (partly: ≤ 1 % of the peak flow)",
        numbers,
        verdict,
    )


def c_mf_worse_vmax2(data: ReportData) -> Claim:
    d1 = _dev(data, "vmax1_p0.5", "mf")[0]
    d2 = _dev(data, "vmax2_p0.5", "mf")[0]
    p1 = select(data.table("vmax1_p0.5"), kind="simulate")["flow"].max()
    p2 = select(data.table("vmax2_p0.5"), kind="simulate")["flow"].max()
    verdict = HOLDS if d2 > d1 and d2 / p2 > d1 / p1 else (PARTLY if d2 > d1 else FAILS)
    return Claim(
        "4.1",
        "For vmax=2 the difference between MF and Monte Carlo is even larger than for vmax=1",
        "max |f_sim - f_MF| at p=0.5, absolute and relative to the peak flow",
        f"vmax=1: {_f(d1)} ({100 * d1 / p1:.1f} %); vmax=2: {_f(d2)} ({100 * d2 / p2:.1f} %)",
        verdict,
    )


def c_pmf_improves(data: ReportData) -> Claim:
    dm, _ = _dev(data, "vmax2_p0.5", "mf")
    dp, zp = _dev(data, "vmax2_p0.5", "pmf")
    better, inexact = dp < 0.5 * dm, zp > K
    verdict = HOLDS if better and inexact else (PARTLY if better or inexact else FAILS)
    return Claim(
        "3.4 (Fig. 5)",
        "For vmax=2 pMF is not exact but considerably improves MF",
        "max |f_sim - f| for MF and pMF at p=0.5; 'considerably': pMF error < half "
        f"the MF error; 'not exact': pMF off by > {K:g} s.e.",
        f"MF {_f(dm)}; pMF {_f(dp)} ({_f(zp)} s.e.)",
        verdict,
    )


def c_comf_between(data: ReportData) -> Claim:
    parts, fractions = [], []
    for sweep in ("vmax2_p0.01", "vmax2_p0.1", "vmax2_p0.5", "vmax2_p0.75"):
        try:
            table = data.table(sweep)
        except LookupError:
            continue
        methods = {
            "c2": dict(kind="cluster", n=2),
            "c3": dict(kind="cluster", n=3),
            "comf": dict(kind="comf"),
        }
        rows = {k: select(table, **w).set_index("density")["flow"] for k, w in methods.items()}
        rows = {k: v for k, v in rows.items() if len(v)}
        if len(rows) < 3:
            continue
        c = rows["c2"].index.intersection(rows["c3"].index).intersection(rows["comf"].index)
        lo = np.minimum(rows["c2"][c], rows["c3"][c]) - 1e-9
        hi = np.maximum(rows["c2"][c], rows["c3"][c]) + 1e-9
        inside = ((rows["comf"][c] >= lo) & (rows["comf"][c] <= hi)).to_numpy()
        fractions.append(inside.mean())
        parts.append(f"p={sweep.split('_p')[1]}: {inside.sum()}/{len(c)}")
    if not fractions:
        raise LookupError("2-, 3-cluster and COMF flows not all available")
    verdict = HOLDS if min(fractions) == 1 else (PARTLY if np.mean(fractions) >= 0.5 else FAILS)
    return Claim(
        "4.1",
        "In general COMF's prediction lies between the 2- and 3-cluster approximation",
        "densities where f_COMF is between f_2 and f_3 (vmax=2)",
        "; ".join(parts),
        verdict,
    )


def c_small_p_exact(data: ReportData) -> Claim:
    res = {}
    for sweep in ("vmax2_p0.1", "vmax2_p0.01"):
        for name, kind, w in [
            ("COMF", "comf", {}),
            ("3-cl", "cluster", {"n": 3}),
            ("2-cl", "cluster", {"n": 2}),
        ]:
            res[sweep, name] = _dev(data, sweep, kind, **w)
    peak = select(data.table("vmax2_p0.1"), kind="simulate")["flow"].max()
    a = all(res["vmax2_p0.1", m][0] <= 0.01 * peak for m in ("COMF", "3-cl"))
    b = res["vmax2_p0.1", "2-cl"][0] > 2 * max(res["vmax2_p0.1", m][0] for m in ("COMF", "3-cl"))
    c = all(res["vmax2_p0.01", m][0] < res["vmax2_p0.1", m][0] for m in ("COMF", "3-cl"))
    numbers = "; ".join(
        f"p={s.split('_p')[1]} {m}: {_f(d)} ({_f(z)} s.e.)" for (s, m), (d, z) in res.items()
    )
    verdict = HOLDS if a and b and c else (PARTLY if a or b or c else FAILS)
    return Claim(
        "5.3 (Fig. 7)",
        "For p→0 the COMF and 3-cluster fundamental diagrams become "
        "exact, unlike the 2-cluster one; excellent agreement already at p≈0.1",
        "max |f_sim - f| (vmax=2); criteria: (a) COMF, 3-cluster within 1 % of the peak "
        "flow at p=0.1, (b) 2-cluster error > 2x theirs, (c) both errors shrink from "
        f"p=0.1 to p=0.01 — (a) {a}, (b) {b}, (c) {c}",
        numbers,
        verdict,
    )


def c_comf_g(data: ReportData) -> Claim:
    df, _ = _dev(data, "vmax2_p0.1", "comf")
    dg = {a: _dev(data, "vmax2_p0.1", "comf", f"g_{a}") for a in (1, 2)}
    big = min(dg[1][0], dg[2][0])
    verdict = HOLDS if big > 5 * df and big > 0.02 else (PARTLY if big > 2 * df else FAILS)
    return Claim(
        "5.3 (Fig. 8)",
        "Although COMF's flow agrees at p=0.1, its g_1 and g_2 deviate "
        "considerably at intermediate densities",
        "max |sim - COMF| for f, g_1, g_2 "
        "(vmax=2, p=0.1); 'considerable': g errors > 0.02 and > 5x the flow error",
        f"f: {_f(df)}; g_1: {_f(dg[1][0])} ({_f(dg[1][1])} s.e.); g_2: {_f(dg[2][0])} "
        f"({_f(dg[2][1])} s.e.)",
        verdict,
    )


def c_p3_small_p(data: ReportData) -> Claim:
    worst, zmax, where = 0.0, 0.0, ""
    for occ in OCCUPATIONS:
        c, s, e, t = _pair(data, "vmax2_p0.01", "cluster", f"cluster3_{occ}", n=3)
        d = np.abs(s - t)
        if d.max() > worst:
            worst, where = float(d.max()), f"P({','.join(occ)}) at c={c[d.argmax()]:g}"
        zmax = max(zmax, _nanmax(_z(d, e)))
    verdict = HOLDS if zmax <= K else (PARTLY if worst <= 0.01 else FAILS)
    return Claim(
        "5.3 (Fig. 9)",
        "At p=0.01 the simulated 3-cluster probabilities agree very "
        "well with the 3-cluster approximation (suggesting it is exact for p→0)",
        f"max over the six P(n_j,n_j+1,n_j+2) and densities of |sim - 3-cluster|; "
        f"criterion ≤ {K:g} s.e. (partly: ≤ 0.01)",
        f"max |Δ| = {_f(worst)} ({where}); max {_f(zmax)} s.e.",
        verdict,
    )


def c_p75_clustering(data: ReportData) -> Claim:
    hi = select(data.table("vmax2_p0.75"), kind="simulate").set_index("density")
    lo = select(data.table("vmax2_p0.01"), kind="simulate").set_index("density")
    c = hi.index.intersection(lo.index)
    c = c[c <= 0.3]
    parts, ok, positive = [], True, True
    for occ in ("011", "111"):
        col = f"cluster3_{occ}"
        x = (hi.loc[c, col] - lo.loc[c, col]).to_numpy(float)
        z = np.sign(x) * _z(
            np.abs(x), np.hypot(hi.loc[c, f"{col}_stderr"], lo.loc[c, f"{col}_stderr"])
        )
        ok &= bool((z > K).all())
        positive &= bool((x > 0).all())
        parts.append(
            f"P({','.join(occ)}): p=0.75 vs p=0.01 at c={c[0]:g}: "
            f"{_f(hi.loc[c[0], col])} vs {_f(lo.loc[c[0], col])}, min z {_f(z.min())}"
        )
    return Claim(
        "5.3 (Fig. 10)",
        "At p=0.75 and small densities P(0,1,1) and P(1,1,1) are "
        "enhanced compared with p→0 (clustering)",
        f"simulated P at p=0.75 minus p=0.01, c ≤ 0.3 ({len(c)} densities); criterion "
        f"> {K:g} s.e. (partly: larger, not always significantly)",
        "; ".join(parts),
        HOLDS if ok else (PARTLY if positive else FAILS),
    )


def c_xi_law(data: ReportData) -> Claim:
    th = data.extra("xi_theory")
    small = th[th["p"] <= 1e-3]
    slope = float(np.polyfit(np.log(small["p"]), np.log(small["xi"]), 1)[0])
    sim = select(data.table("xi_vmax1"), kind="simulate").sort_values("p")
    sim = sim[np.isfinite(sim["correlation_length"])]
    text = f"theory slope d ln ξ / d ln p = {slope:.4f} (p ≤ 1e-3)"
    agree = ""
    if len(sim) >= 2:
        s_slope = float(np.polyfit(np.log(sim["p"]), np.log(sim["correlation_length"]), 1)[0])
        exact = np.interp(np.log(sim["p"]), np.log(th["p"]), th["xi"])
        z = _z(np.abs(sim["correlation_length"] - exact), sim["correlation_length_stderr"])
        agree = (
            f"; simulation slope {s_slope:.3f} over p={sim['p'].min():g}..{sim['p'].max():g}"
            f" (not yet asymptotic); simulated ξ vs exact: max {_f(z.max())} s.e."
        )
    return Claim(
        "4.3",
        "ξ(c=1/2) ∝ p^(-1/2) for p→0 (vmax=1)",
        "log-log slope of the exact ξ(p) at c=1/2; criterion |slope + 1/2| < 0.01",
        text + agree,
        HOLDS if abs(slope + 0.5) < 0.01 else FAILS,
    )


def c_xi_max_half(data: ReportData) -> Claim:
    from ..theory import correlation_length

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
    """Modes of a headway distribution that stand out of the noise: ``0`` if ``P_0`` exceeds
    ``P_1`` by 2 s.e.; and, among the ``k >= 1`` whose ``P_k`` rises by 2 s.e. above the
    smallest of ``P_0..P_(k-1)`` and carries at least 0.5 %, the one with the largest
    ``P_k``. Robust to the flat, noisy top of a broad low-density peak, where
    neighbour-by-neighbour tests find no maximum."""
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
        cols = array_columns(table, "headway")
        n = np.array([i for i, _ in cols])
        v = np.array([row[c] for _, c in cols], float)
        e = np.array([row.get(f"{c}_stderr", np.nan) for _, c in cols], float)
        keep = np.isfinite(v)
        out[float(row["density"])] = _maxima(n[keep], v[keep], e[keep])
    return out


def c_headway_vmax1(data: ReportData) -> Claim:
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
        "4.2 (Fig. 6 left)",
        "vmax=1: the headway distribution has one maximum, at n=1 "
        "for small and at n=0 for large densities",
        "positions of the local maxima of P_n (simulation: exceeding neighbours by 2 s.e.), p=0.5",
        "; ".join(parts),
        HOLDS if ok else FAILS,
    )


def c_headway_vmax5(data: ReportData) -> Claim:
    maxima = _headway_rows(data.table("vmax5_p0.5"), "simulate", HEADWAY_V5)
    if not maxima:
        raise LookupError("no vmax=5 headway distributions")
    cs = sorted(maxima)
    low = bool(maxima[cs[0]]) and maxima[cs[0]][0] > 0
    high = maxima[cs[-1]][:1] == [0]
    two = [c for c in cs if len(maxima[c]) >= 2 and maxima[c][0] == 0]
    verdict = HOLDS if low and high and two else (PARTLY if low and high else FAILS)
    return Claim(
        "4.2 (Fig. 6 right)",
        "vmax=5: maximum at n=0 for high densities, at some "
        "n>0 for low densities, two local maxima (n=0 and n>0) in between",
        "local maxima of the simulated P_n (exceeding neighbours by 2 s.e.), p=0.5",
        ", ".join(f"c={c:g}: {maxima[c]}" for c in cs)
        + (f"; two maxima at c = {', '.join(f'{c:g}' for c in two)}" if two else ""),
        verdict,
    )


def c_jam_sizes(data: ReportData) -> Claim:
    table = select(data.table("vmax2_p0.75"), density=JAM["density"])
    parts = []

    def dist(kind, **w):
        rows = select(table, kind=kind, **w)
        if rows.empty:
            return None
        cols = array_columns(rows, "jam_size")
        v = rows.iloc[0][[c for _, c in cols]].to_numpy(float)
        return v[np.isfinite(v)]

    comf, c2, sim = dist("comf"), dist("cluster", n=2), dist("simulate")
    geometric = monotone2 = None
    if comf is not None and len(comf) > 3:
        r = comf[1:6] / comf[:5]
        geometric = bool(np.ptp(r) < 1e-9 * max(r.max(), 1e-300))
        parts.append(f"COMF C_(n+1)/C_n for n=1..5: {', '.join(_f(x) for x in r)}")
    if c2 is not None and len(c2) > 3:
        monotone2 = bool(np.all(np.diff(c2[1:12]) <= 1e-15))
        parts.append(f"2-cluster C_(n+1) ≤ C_n for n ≥ 2: {monotone2}")
    if sim is not None and len(sim):
        parts.append(
            f"simulation: C_1 = {_f(sim[0])}, C_2 = {_f(sim[1])}, argmax n = "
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
            f"{init} start: max|Δf| = {_f(d.max())}"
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
        f"metastable: flow {_f(meta.min())}..{_f(meta.max())}; one car stopped: flow "
        f"{_f(pert[0])} → {_f(pert[-1])}" + (f" (zero from step {t_zero})" if dies else ""),
        HOLDS if keeps and dies else (PARTLY if keeps or dies else FAILS),
    )


def c_p1_vanishing(data: ReportData) -> Claim:
    sim = select(data.table("p1"), kind="simulate")
    c = sim["density_used"] if "density_used" in sim else sim["density"]
    above, below = sim[c > 1 / 3 + 1e-12], sim[c <= 1 / 3 + 1e-12]
    zero = bool((above["flow"] == 0).all())
    numbers = (f"random starts: c > 1/3: max flow {_f(above['flow'].max())} over {len(above)} "
               f"densities; c <= 1/3: max flow "
               f"{_f(below['flow'].max()) if len(below) else 'n/a'}")  # fmt: skip
    computed = (f"simulated flow from random starts (random velocities), {data.size.replicas} "
                f"replicas of {data.size.length} cells after {data.size.warmup} steps")  # fmt: skip
    try:
        rings = data.extra("p1_exhaustive")
        dense = rings[rings["density"] > 1 / 3 + 1e-12]
        zero &= bool((dense["max_flow"] == 0).all())
        numbers += "; every configuration of small rings: " + ", ".join(
            f"L={r.length} N={r.cars}: {r.moving}/{r.configurations} keep moving "
            f"(max flow {_f(r.max_flow)})" for r in rings.itertuples())  # fmt: skip
        computed += f"; and from every configuration of rings with L <= {rings['length'].max()}"
    except LookupError:
        pass
    return Claim("5.2", "p=1, vmax=2: for c > 1/3 all stationary states have vanishing flow; "
                 "from random starts the metastable states have vanishing weight",
                 computed, numbers, HOLDS if zero else FAILS)  # fmt: skip


def c_goe(data: ReportData) -> Claim:
    table = data.extra("goe")
    fig11 = table[table["vmax"] >= 2]
    v1 = table[table["vmax"] == 1].set_index("configuration")["has_predecessor"]
    ok11 = not fig11["has_predecessor"].any()
    ok1 = (not v1["..01.."]) and (not v1["..11.."]) and v1["..10.."] and v1["...1.."]
    return Claim(
        "3.4 (Fig. 11)",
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


CLAIMS: list[tuple[str, str, Callable[[ReportData], Claim]]] = [
    ("3.2, 3.4, 4.1", "vmax=1: 2-cluster, COMF and pMF are exact", c_exact_methods_vmax1),
    ("3.2 (Fig. 3)", "vmax=1: simulation agrees with the exact solution", c_sim_vs_exact_vmax1),
    ("4.1 (Fig. 3)", "MF considerably underestimates the flow (vmax=1)", c_mf_underestimates),
    ("4.1", "particle-hole attraction P(1,0) > c(1-c)", c_particle_hole),
    ("4.1", "vmax=1 fundamental diagram symmetric about c=1/2", c_symmetry),
    (
        "3.2 (Fig. 4)",
        "n-cluster converges; n=4 extremely close to simulation",
        c_cluster_convergence,
    ),
    ("4.1", "MF error larger for vmax=2 than vmax=1", c_mf_worse_vmax2),
    ("3.4 (Fig. 5)", "pMF improves MF considerably (vmax=2), not exact", c_pmf_improves),
    ("4.1", "COMF lies between the 2- and 3-cluster approximation", c_comf_between),
    ("5.3 (Fig. 7)", "COMF and 3-cluster exact for p→0, 2-cluster not", c_small_p_exact),
    ("5.3 (Fig. 8)", "COMF g_1, g_2 deviate although the flow agrees", c_comf_g),
    ("5.3 (Fig. 9)", "3-cluster probabilities agree at p=0.01", c_p3_small_p),
    ("5.3 (Fig. 10)", "P(0,1,1), P(1,1,1) enhanced at p=0.75", c_p75_clustering),
    ("4.3", "ξ(c=1/2) ∝ p^(-1/2)", c_xi_law),
    ("4.3", "ξ maximal at c=1/2", c_xi_max_half),
    ("4.2 (Fig. 6 left)", "vmax=1 headway distribution: one maximum", c_headway_vmax1),
    ("4.2 (Fig. 6 right)", "vmax=5 headway distribution: two maxima in between", c_headway_vmax5),
    ("4.4", "COMF jam sizes exponential, 2-cluster decaying", c_jam_sizes),
    ("5.1", "p=0 fundamental diagram min(vmax c, 1-c)", c_p0),
    ("5.2", "p=1 metastable state ..1..1..1..", c_p1_metastable),
    ("5.2", "p=1, c>1/3: vanishing flow", c_p1_vanishing),
    ("3.4 (Fig. 11)", "Garden-of-Eden states", c_goe),
]


def evaluate_claims(data: ReportData) -> list[Claim]:
    """Every claim of :data:`CLAIMS`; one whose data are missing or whose computation fails
    becomes a row with verdict ``"not available: <reason>"``."""
    out = []
    for section, short, func in CLAIMS:
        try:
            out.append(func(data))
        except Exception as exc:
            reason = str(exc) if isinstance(exc, LookupError) else f"{type(exc).__name__}: {exc}"
            out.append(Claim(section, short, verdict=f"not available: {reason.strip(chr(39))}"))
    return out
