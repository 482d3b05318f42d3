"""Claims about small and large braking probabilities (Secs. 5.3, 5.4).

They concern COMF, g_alpha and the 3-cluster probabilities.
"""

from __future__ import annotations

import numpy as np

from ..figures import OCCUPATIONS, select
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, dev, fmt, nanmax, pair, unresolved, zscore
from ._data import ReportData


def c_small_p_exact(data: ReportData) -> Claim:
    """Evaluate Sec. 5.3 (Fig. 8): for p→0 COMF and 3-cluster become exact, 2-cluster not.

    Excellent agreement already at p≈0.1. vmax=2, clusters in ordering R2341; criteria: (a) COMF
    and 3-cluster within 1 % of the peak flow at p=0.1, (b) the 2-cluster error more than twice
    theirs, (c) both errors shrink from p=0.1 to p=0.01; holds if all three, partly if one. The
    verdict is "not resolved at this size" where the simulation cannot resolve the 2-cluster
    deviation at p=0.1 (:func:`unresolved`).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweeps ``vmax2_p0.1`` and ``vmax2_p0.01``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If a sweep did not run or lacks one of the flows
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    res = {}
    for sweep in ("vmax2_p0.1", "vmax2_p0.01"):
        for name, kind, w in [
            ("COMF", "comf", {}),
            ("3-cl", "cluster", {"n": 3, "ordering": "R2341"}),
            ("2-cl", "cluster", {"n": 2, "ordering": "R2341"}),
        ]:
            res[sweep, name] = dev(data, sweep, kind, **w)
    peak = select(data.table("vmax2_p0.1"), kind="simulate")["flow"].max()
    a = all(res["vmax2_p0.1", m][0] <= 0.01 * peak for m in ("COMF", "3-cl"))
    b = res["vmax2_p0.1", "2-cl"][0] > 2 * max(res["vmax2_p0.1", m][0] for m in ("COMF", "3-cl"))
    c = all(res["vmax2_p0.01", m][0] < res["vmax2_p0.1", m][0] for m in ("COMF", "3-cl"))
    numbers = "; ".join(
        f"p={s.split('_p')[1]} {m}: {fmt(d)} ({fmt(z)} s.e.)" for (s, m), (d, z) in res.items()
    )
    verdict = HOLDS if a and b and c else (PARTLY if a or b or c else FAILS)
    # "unlike the 2-cluster one": the 2-cluster flow must be resolved as off at p = 0.1.
    _, sim, err, two = pair(data, "vmax2_p0.1", "cluster", n=2, ordering="R2341")
    verdict = unresolved(two - sim, err) or verdict
    return Claim(
        "5.3 (Fig. 8)",
        "For p→0 the COMF and 3-cluster fundamental diagrams become "
        "exact, unlike the 2-cluster one; excellent agreement already at p≈0.1",
        "max |f_sim - f| (vmax=2); criteria: (a) COMF, 3-cluster within 1 % of the peak "
        "flow at p=0.1, (b) 2-cluster error > 2x theirs, (c) both errors shrink from "
        f"p=0.1 to p=0.01 — (a) {a}, (b) {b}, (c) {c}",
        numbers,
        verdict,
    )


def c_comf_g(data: ReportData) -> Claim:
    """Evaluate Sec. 5.3 (Fig. 9): COMF's g_1, g_2 deviate although its flow agrees.

    vmax=2, p=0.1, max |sim - COMF| for f, g_1 and g_2; 'considerable': both g errors > 0.02 and
    > 5 times the flow error (partly: > 2 times). The verdict is "not resolved at this size"
    where the simulation cannot resolve a g_alpha deviation (:func:`unresolved`).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks COMF's f, g_1 or g_2
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    df, _ = dev(data, "vmax2_p0.1", "comf")
    dg = {a: dev(data, "vmax2_p0.1", "comf", f"g_{a}") for a in (1, 2)}
    big = min(dg[1][0], dg[2][0])
    verdict = HOLDS if big > 5 * df and big > 0.02 else (PARTLY if big > 2 * df else FAILS)
    for a in (1, 2):  # "deviate": each g_alpha resolved as off by the simulation
        _, sim, err, comf = pair(data, "vmax2_p0.1", "comf", f"g_{a}")
        verdict = unresolved(comf - sim, err) or verdict
    return Claim(
        "5.3 (Fig. 9)",
        "Although COMF's flow agrees at p=0.1, its g_1 and g_2 deviate "
        "considerably at intermediate densities",
        "max |sim - COMF| for f, g_1, g_2 "
        "(vmax=2, p=0.1); 'considerable': g errors > 0.02 and > 5x the flow error",
        f"f: {fmt(df)}; g_1: {fmt(dg[1][0])} ({fmt(dg[1][1])} s.e.); g_2: {fmt(dg[2][0])} "
        f"({fmt(dg[2][1])} s.e.)",
        verdict,
    )


def c_p3_small_p(data: ReportData) -> Claim:
    """Evaluate Sec. 5.3 (Fig. 10): 3-cluster probabilities agree at p=0.01.

    Suggesting the 3-cluster approximation is exact for p→0. The cluster factorisation depends
    on the observation ordering, so it is tested in each ordering the sweep computed (R2341,
    R1234): max over the six P(n_j,n_j+1,n_j+2) and densities of |sim - 3-cluster| <= K standard
    errors (partly: <= 0.01, or holds in one ordering only).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.01``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no 3-cluster probabilities
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    # The cluster factorisation depends on the observation ordering, so the 3-cluster
    # approximation is a different approximation in R2341 (the paper's choice in Sec. 3.2)
    # and in R1234; the claim is tested for each that the sweep computed.
    results = {}
    for ordering in ("R2341", "R1234"):
        worst, zmax, where = 0.0, 0.0, ""
        try:
            for occ in OCCUPATIONS:
                col = f"cluster3_{occ}"
                c, s, e, t = pair(data, "vmax2_p0.01", "cluster", col, n=3, ordering=ordering)
                d = np.abs(s - t)
                if d.max() > worst:
                    worst, where = float(d.max()), f"P({','.join(occ)}) at c={c[d.argmax()]:g}"
                zmax = max(zmax, nanmax(zscore(d, e)))
        except LookupError:
            continue
        results[ordering] = (worst, zmax, where)
    if not results:
        raise LookupError("no 3-cluster probabilities at p=0.01")
    verdicts = {
        o: HOLDS if z <= K else (PARTLY if w <= 0.01 else FAILS) for o, (w, z, _) in results.items()
    }
    if len(set(verdicts.values())) == 1:
        verdict = next(iter(verdicts.values()))
    else:
        verdict = PARTLY if HOLDS in verdicts.values() or PARTLY in verdicts.values() else FAILS
    return Claim(
        "5.3 (Fig. 10)",
        "At p=0.01 the simulated 3-cluster probabilities agree very "
        "well with the 3-cluster approximation (suggesting it is exact for p→0)",
        f"max over the six P(n_j,n_j+1,n_j+2) and densities of |sim - 3-cluster|, for the "
        f"cluster factorisation in each observation ordering; criterion ≤ {K:g} s.e. "
        "(partly: ≤ 0.01, or holds in one ordering only)",
        "; ".join(
            f"{o}: max |Δ| = {fmt(w)} ({where}), max {fmt(z)} s.e. → {verdicts[o]}"
            for o, (w, z, where) in results.items()
        ),
        verdict,
    )


def c_p75_clustering(data: ReportData) -> Claim:
    """Evaluate Sec. 5.3 (Fig. 11): P(0,1,1), P(1,1,1) are enhanced at p=0.75.

    At small densities, compared with p→0 (clustering): simulated P at p=0.75 minus p=0.01 at
    the common densities c <= 0.3; criterion: more than K standard errors at each (partly:
    positive at each).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweeps ``vmax2_p0.75`` and ``vmax2_p0.01``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If a sweep did not run (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    hi = select(data.table("vmax2_p0.75"), kind="simulate").set_index("density")
    lo = select(data.table("vmax2_p0.01"), kind="simulate").set_index("density")
    c = hi.index.intersection(lo.index)
    c = c[c <= 0.3]
    parts, ok, positive = [], True, True
    for occ in ("011", "111"):
        col = f"cluster3_{occ}"
        x = (hi.loc[c, col] - lo.loc[c, col]).to_numpy(float)
        z = np.sign(x) * zscore(
            np.abs(x), np.hypot(hi.loc[c, f"{col}_stderr"], lo.loc[c, f"{col}_stderr"])
        )
        ok &= bool((z > K).all())
        positive &= bool((x > 0).all())
        parts.append(
            f"P({','.join(occ)}): p=0.75 vs p=0.01 at c={c[0]:g}: "
            f"{fmt(hi.loc[c[0], col])} vs {fmt(lo.loc[c[0], col])}, min z {fmt(z.min())}"
        )
    return Claim(
        "5.3 (Fig. 11)",
        "At p=0.75 and small densities P(0,1,1) and P(1,1,1) are "
        "enhanced compared with p→0 (clustering)",
        f"simulated P at p=0.75 minus p=0.01, c ≤ 0.3 ({len(c)} densities); criterion "
        f"> {K:g} s.e. (partly: larger, not always significantly)",
        "; ".join(parts),
        HOLDS if ok else (PARTLY if positive else FAILS),
    )


def c_comf_g1_overestimated(data: ReportData) -> Claim:
    """Evaluate Sec. 5.4: COMF overestimates the weight of .1.1.1., hence g_1 (vmax=2, small p).

    COMF treats headways as independent, so it overweights the unstable structure .1.1.1. (g_1).
    Criterion: g_1(COMF) - g_1(simulation) at p=0.1 exceeds K standard errors at every density
    0.2 <= c <= 0.6 (partly: at some).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks g_1 (:func:`~nasch.report.evaluate_claims` makes
        the row "not available").
    """
    c, sim, err, comf = pair(data, "vmax2_p0.1", "comf", "g_1")
    mid = (c >= 0.2) & (c <= 0.6)
    z = (comf[mid] - sim[mid]) / np.where(err[mid] > 0, err[mid], np.nan)
    over = int(np.sum(z > K))
    verdict = HOLDS if over == mid.sum() else (PARTLY if over > 0 else FAILS)
    return Claim(
        "5.4",
        "COMF overestimates the weight of the unstable .1.1.1. structure, hence g_1 "
        "(vmax=2, small p)",
        f"g_1(COMF) - g_1(simulation) at p=0.1, 0.2 <= c <= 0.6; criterion > {K:g} s.e. at "
        "every density",
        f"{over}/{int(mid.sum())} densities; largest excess {fmt(np.max(comf[mid] - sim[mid]))}",
        verdict,
    )
