"""Claims about fundamental diagrams and cluster approximations (Secs. 3-4.1)."""

from __future__ import annotations

import numpy as np

from ..exact.ring_vmax1 import ring_vmax1
from ..figures import select
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, dev, fmt, nanmax, pair, unresolved, zscore
from ._data import ReportData


def c_exact_methods_vmax1(data: ReportData) -> Claim:
    """Evaluate Sec. 3.2, 3.4, 4.1: for vmax=1 2-cluster, COMF and pMF are exact.

    Higher clusters give the same result. Criterion: max over densities of |f_method - f_exact|
    < 1e-8 at p=0.5 for the 2- and 3-cluster approximation, COMF and pMF (partly: a method not
    available).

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
        If the sweep did not run (:func:`evaluate_claims` makes the row "not available").
    """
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
    """Evaluate Sec. 3.2 (Fig. 3): simulations agree with the exact vmax=1 diagram.

    Criterion: max |f_sim - f_exact| <= K standard errors at p=0.5, against the exact flow of
    the simulated ring (:func:`nasch.exact.ring_vmax1`) where the ring length is known, else
    against the infinite ring (Eq. v1flow).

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
        If the sweep did not run or lacks the exact or simulated flow
        (:func:`evaluate_claims` makes the row "not available").
    """
    c, sim, err, exact = pair(data, "vmax1_p0.5", "exact")
    d_inf = np.abs(sim - exact)
    table = select(data.table("vmax1_p0.5"), kind="simulate")
    numbers = (
        f"vs infinite ring: max|Δf| = {fmt(d_inf.max())} = {fmt(nanmax(zscore(d_inf, err)))} s.e."
    )
    z = nanmax(zscore(d_inf, err))
    computed = f"|f_sim - f_exact| (p=0.5, Eq. v1flow, infinite ring); criterion <= {K:g} s.e."
    try:
        length = int(table["length"].iloc[0])
        finite = np.array([ring_vmax1(0.5, length=length, cars=round(x * length)).flow
                           for x in c])  # fmt: skip
        d_fin = np.abs(sim - finite)
        z = nanmax(zscore(d_fin, err))
        numbers += (f"; vs exact ring of the simulated size (L={length}): max|Δf| = "
                    f"{fmt(d_fin.max())} = {fmt(z)} s.e.")  # fmt: skip
        computed = (f"|f_sim - f_exact| against the exact flow of the simulated ring "
                    f"(nasch.exact.ring_vmax1) and of the infinite ring; criterion (finite "
                    f"ring) <= {K:g} s.e.")  # fmt: skip
    except (AttributeError, KeyError, ValueError):
        pass
    return Claim("3.2 (Fig. 3)", "Simulations agree with the exact vmax=1 fundamental diagram",
                 computed, numbers, HOLDS if z <= K else FAILS)  # fmt: skip


def c_mf_underestimates(data: ReportData) -> Claim:
    """Evaluate Sec. 4.1 (Fig. 3): MF considerably underestimates the flow (vmax=1).

    Criterion: f_exact > f_MF at every density 0 < c < 1, p=0.5, and 'considerably': the largest
    relative deficit is at least 10 % (partly: below at every density, by less).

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
        If the sweep did not run (:func:`evaluate_claims` makes the row "not available").
    """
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
        f"{fmt(gap.max())} ({100 * rel.max():.1f} % at c={rel.idxmax():g})",
        verdict,
    )


def c_particle_hole(data: ReportData) -> Claim:
    """Evaluate Sec. 4.1: particle-hole attraction, P(1,0) > P(1)P(0) = c(1-c).

    The simulated P(1,0) = P(1,0,0) + P(1,0,1) at vmax=1 and 2, p=0.5, 0.1 <= c <= 0.9.
    Criterion: P(1,0) - c(1-c) > K standard errors everywhere (partly: positive everywhere).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweeps ``vmax1_p0.5`` and ``vmax2_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If a sweep it reads did not run (:func:`evaluate_claims` makes the row "not
        available").
    """
    parts, ok_all, positive = [], True, True
    for sweep in ("vmax1_p0.5", "vmax2_p0.5"):
        sim = select(data.table(sweep), kind="simulate")
        sim = sim[(sim["density"] >= 0.1) & (sim["density"] <= 0.9)]
        p10 = sim["cluster3_100"] + sim["cluster3_101"]
        err = np.hypot(sim["cluster3_100_stderr"], sim["cluster3_101_stderr"])
        x = (p10 - sim["density"] * (1 - sim["density"])).to_numpy(float)
        z = np.sign(x) * zscore(np.abs(x), err)
        ok_all &= bool((z > K).all())
        positive &= bool((x > 0).all())
        worst = sim["density"].iloc[int(np.nanargmin(z))]
        parts.append(f"{sweep}: min z = {fmt(np.nanmin(z))} (c={worst:g}) over {len(z)} densities")
    return Claim(
        "4.1",
        "Particle-hole attraction: P(1,0) > P(1)P(0) = c(1-c)",
        "simulated P(1,0) = P(1,0,0) + P(1,0,1) - c(1-c) in s.e. (z), 0.1 ≤ c ≤ 0.9; "
        f"criterion z > {K:g} everywhere (partly: all positive)",
        "; ".join(parts),
        HOLDS if ok_all else (PARTLY if positive else FAILS),
    )


def c_symmetry(data: ReportData) -> Claim:
    """Evaluate Sec. 4.1: the vmax=1 fundamental diagram is symmetric about c=1/2.

    Particle-hole symmetry. Criterion: |f(c) - f(1-c)| from simulation, p=0.5, <= K standard
    errors at every simulated pair of densities.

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
        If the sweep did not run or has no density pair c, 1-c (:func:`evaluate_claims`
        makes the row "not available").
    """
    sim = select(data.table("vmax1_p0.5"), kind="simulate").set_index("density")
    idx = sim.index.to_numpy()
    zs, ds = [], []
    for c in idx[idx < 0.5]:
        match = idx[np.isclose(idx, 1 - c)]
        if len(match):
            a, b = sim.loc[c], sim.loc[match[0]]
            ds.append(abs(a["flow"] - b["flow"]))
            zs.append(float(zscore(ds[-1], np.hypot(a["flow_stderr"], b["flow_stderr"]))))
    if not zs:
        raise LookupError("no density pairs c, 1-c")
    z = max(zs)
    return Claim(
        "4.1",
        "The vmax=1 fundamental diagram is symmetric about c=1/2 (particle-hole symmetry)",
        f"|f(c) - f(1-c)| from simulation, {len(zs)} pairs; criterion ≤ {K:g} s.e.",
        f"max = {fmt(max(ds))} = {fmt(z)} s.e.",
        HOLDS if z <= K else FAILS,
    )


def c_cluster_convergence(data: ReportData) -> Claim:
    """Evaluate Sec. 3.2 (Fig. 4): the n-cluster results converge, n=4 very close.

    vmax=2, p=1/2. Criterion: the max deviation |f_sim - f_n| falls with n and for n=4 is at
    most K standard errors (partly: within 1 % of the peak flow).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, or the 4-cluster flow is missing or not computed at this
        size (:func:`evaluate_claims` makes the row "not available").
    """
    devs = {}
    for n in data.size.clusters:
        try:
            devs[n] = dev(data, "vmax2_p0.5", "cluster", n=n)
        except LookupError:
            continue
    if 4 not in devs:
        raise LookupError(
            f"4-cluster not computed at size {data.size.name}"
            if 4 not in data.size.clusters
            else "4-cluster results missing"
        )
    numbers = "; ".join(f"n={n}: {fmt(d)} ({fmt(z)} s.e.)" for n, (d, z) in sorted(devs.items()))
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
    """Evaluate Sec. 4.1: the MF error is larger for vmax=2 than for vmax=1.

    Criterion: max |f_sim - f_MF| at p=0.5 larger for vmax=2, absolute and relative to the peak
    flow (partly: absolute only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweeps ``vmax1_p0.5`` and ``vmax2_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If a sweep it reads did not run (:func:`evaluate_claims` makes the row "not
        available").
    """
    d1 = dev(data, "vmax1_p0.5", "mf")[0]
    d2 = dev(data, "vmax2_p0.5", "mf")[0]
    p1 = select(data.table("vmax1_p0.5"), kind="simulate")["flow"].max()
    p2 = select(data.table("vmax2_p0.5"), kind="simulate")["flow"].max()
    verdict = HOLDS if d2 > d1 and d2 / p2 > d1 / p1 else (PARTLY if d2 > d1 else FAILS)
    return Claim(
        "4.1",
        "For vmax=2 the difference between MF and Monte Carlo is even larger than for vmax=1",
        "max |f_sim - f_MF| at p=0.5, absolute and relative to the peak flow",
        f"vmax=1: {fmt(d1)} ({100 * d1 / p1:.1f} %); vmax=2: {fmt(d2)} ({100 * d2 / p2:.1f} %)",
        verdict,
    )


def c_pmf_improves(data: ReportData) -> Claim:
    """Evaluate Sec. 3.4 (Fig. 6): for vmax=2 pMF is not exact but improves MF much.

    p=0.5; the paper's pMF (one-step GoE) where the table tells the two apart. Criterion:
    'considerably': pMF's max error below half MF's; 'not exact': pMF off by more than K
    standard errors (partly: one of the two). Where pMF improves but the simulation cannot
    resolve its error, the verdict is "not resolved at this size" (:func:`unresolved`).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.5``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks the MF or pMF flow (:func:`evaluate_claims` makes
        the row "not available").
    """
    dm, _ = dev(data, "vmax2_p0.5", "mf")
    # The paper's pMF: one-step GoE (tables made before the n-step variant have no column).
    one = {"goe": "one-step"} if "goe" in data.table("vmax2_p0.5") else {}
    dp, zp = dev(data, "vmax2_p0.5", "pmf", **one)
    _, sim, err, pmf = pair(data, "vmax2_p0.5", "pmf", **one)
    better, unres = dp < 0.5 * dm, unresolved(pmf - sim, err)
    inexact = unres is None and zp > K
    verdict = HOLDS if better and inexact else (PARTLY if better or inexact else FAILS)
    if better and unres:
        verdict = unres  # "not exact" cannot be shown at this size
    return Claim(
        "3.4 (Fig. 6)",
        "For vmax=2 pMF is not exact but considerably improves MF",
        "max |f_sim - f| for MF and pMF at p=0.5; 'considerably': pMF error < half "
        f"the MF error; 'not exact': pMF off by > {K:g} s.e.",
        f"MF {fmt(dm)}; pMF {fmt(dp)} ({fmt(zp)} s.e.)",
        verdict,
    )


def c_comf_between(data: ReportData) -> Claim:
    """Evaluate Sec. 4.1: COMF's flow lies between the 2- and 3-cluster ones.

    vmax=2 at p = 0.01, 0.1, 0.5, 0.75 (those that ran), clusters in ordering R2341, within
    1e-9. Criterion: at every density of every p (partly: at least half of the densities on average
    over the p).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweeps ``vmax2_p0.01``, ``vmax2_p0.1``, ``vmax2_p0.5`` and
        ``vmax2_p0.75``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If no sweep has all three flows (:func:`evaluate_claims` makes the row "not
        available").
    """
    parts, fractions = [], []
    for sweep in ("vmax2_p0.01", "vmax2_p0.1", "vmax2_p0.5", "vmax2_p0.75"):
        try:
            table = data.table(sweep)
        except LookupError:
            continue
        methods = {
            "c2": dict(kind="cluster", n=2, ordering="R2341"),
            "c3": dict(kind="cluster", n=3, ordering="R2341"),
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
