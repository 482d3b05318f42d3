"""Sec. 5.3, p -> 1: COMF is not exact, the n-cluster approximation does much better.

Does it become exact?

"For p -> 1 COMF is not exact while the cluster approximation does much better, but it is
not clear yet whether it becomes exact or not." Read on the sweep ``vmax2_p_to_1`` (vmax = 2,
p = 0.75, 0.9, 0.95, 0.99, a few densities, long simulations): per p and method the relative
deviation ``|f - f_sim| / f_sim``, its maximum over the densities, whether the simulation
resolves it (``> K`` standard errors; below that it is "not resolved", not "agrees"), its
trend in n (a geometric rate fitted over the largest n) and in 1 - p (a power of 1 - p at the
largest n). The verdict is on the checkable part (at the largest p COMF is resolved off and
the largest-n cluster deviation is at least ``MUCH`` times smaller); the open question is
answered in the numbers from the trend in 1 - p.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..figures import select
from ..observables.result import DRIFT_LIMIT
from ._compare import FAILS, HOLDS, PARTLY, Claim, K, fmt
from ._data import ReportData

__all__ = ["SWEEP", "c_p_to_1", "deviations", "geometric_rate", "power_in_1_minus_p"]

SWEEP = "vmax2_p_to_1"
#: "Much better": the cluster deviation at least this many times smaller than COMF's.
MUCH = 3.0
#: Cluster sizes the geometric rate in n is fitted over: the largest ones (at most this many).
FIT_N = 3


def deviations(table: pd.DataFrame) -> pd.DataFrame:
    """Per p, method and cluster size: the largest relative deviation over the densities.

    Columns ``p, method`` (``"cluster"`` or ``"comf"``), ``n`` (NaN for COMF), ``density``
    (where the maximum is), ``rel_dev`` (``|f - f_sim| / f_sim`` there), ``z`` (``|f - f_sim|``
    in standard errors there), ``resolution`` (``K`` standard errors over ``f_sim``, the
    largest over the densities: smaller deviations are not resolved), ``max_drift`` (largest
    |drift| of the p's simulations, in standard errors) and ``relaxed`` (all within the drift
    limit). Densities where the simulation did not relax are left out of the maxima unless
    all did not.

    Parameters
    ----------
    table : DataFrame
        The sweep ``vmax2_p_to_1``.

    Returns
    -------
    DataFrame
        One row per p, method and cluster size, with the columns above.

    Raises
    ------
    LookupError
        If no p has a simulation with COMF or cluster flows.
    """
    rows = []
    for p in sorted(set(table["p"].astype(float))):
        sim = select(table, kind="simulate", p=p)
        if sim.empty:
            continue
        sim = sim.set_index(sim["density"].round(9))
        drift = sim["drift_flow"].abs() if "drift_flow" in sim else pd.Series(0.0, sim.index)
        ok = ~(drift > DRIFT_LIMIT)
        keep = sim[ok] if ok.any() else sim
        f, e = keep["flow"].to_numpy(float), keep["flow_stderr"].to_numpy(float)
        base = dict(p=p, resolution=float(np.nanmax(K * e / f)),
                    max_drift=float(drift.max()), relaxed=bool(ok.all()))  # fmt: skip
        theories = [("comf", np.nan, select(table, kind="comf", p=p))]
        cl = select(table, kind="cluster", p=p)
        theories += [("cluster", n, select(cl, n=n)) for n in sorted(set(cl.get("n", [])))]
        for method, n, th in theories:
            th = th.set_index(th["density"].round(9))["flow"]
            at = keep.index.intersection(th.index)
            if at.empty:
                continue
            d = np.abs(th.loc[at].to_numpy(float) - keep.loc[at, "flow"].to_numpy(float))
            sf = keep.loc[at, "flow"].to_numpy(float)
            se = keep.loc[at, "flow_stderr"].to_numpy(float)
            rel = d / sf
            k = int(np.argmax(rel))
            z = float(d[k] / se[k]) if se[k] > 0 else np.inf
            rows.append({**base, "method": method, "n": float(n), "density": float(at[k]),
                         "rel_dev": float(rel[k]), "z": z})  # fmt: skip
    if not rows:
        raise LookupError(f"no simulation with COMF or cluster flows in sweep {SWEEP}")
    cols = ["p", "method", "n", "density", "rel_dev", "z", "resolution", "max_drift", "relaxed"]
    return pd.DataFrame(rows)[cols]


def geometric_rate(n, dev) -> float:
    """Return the factor per cluster size by which a deviation falls.

    ``exp`` of the least-squares slope of ``log dev`` against ``n``, over the positive
    values.

    Parameters
    ----------
    n : array_like
        Cluster sizes.
    dev : array_like
        Deviations, one per size.

    Returns
    -------
    float
        The factor; NaN with fewer than two positive values.
    """
    n, dev = np.asarray(n, float), np.asarray(dev, float)
    good = dev > 0
    if good.sum() < 2:
        return np.nan
    return float(np.exp(np.polyfit(n[good], np.log(dev[good]), 1)[0]))


def power_in_1_minus_p(p, dev) -> float:
    """Return the exponent ``a`` of ``dev ~ (1 - p)^a`` (least squares in log-log).

    ``a > 0``: the deviation vanishes as p -> 1.

    Parameters
    ----------
    p : array_like
        Braking probabilities.
    dev : array_like
        Deviations, one per p.

    Returns
    -------
    float
        The exponent, over the points with ``dev > 0`` and ``p < 1``; NaN with fewer than
        two such values.
    """
    x, dev = 1 - np.asarray(p, float), np.asarray(dev, float)
    good = (dev > 0) & (x > 0)
    if good.sum() < 2:
        return np.nan
    return float(np.polyfit(np.log(x[good]), np.log(dev[good]), 1)[0])


def _answer(cl: pd.DataFrame, n_top: int, top_p: float) -> str:
    """Answer the open question from the trend at the largest n common to every p."""
    at = cl[cl["n"] == n_top].sort_values("p")
    a = power_in_1_minus_p(at["p"], at["rel_dev"])
    last = at[at["p"] == top_p].iloc[0]
    if not last["z"] > K:
        return (f"at p={top_p:g} the {n_top}-cluster deviation is not resolved "
                f"({fmt(last['rel_dev'])} < resolution {fmt(last['resolution'])}): open at this "
                "size")  # fmt: skip
    trend = "falls" if a > 0 else "does not fall"
    verdict = ("approaches exactness" if a > 0 else
               "does not become exact at fixed n")  # fmt: skip
    return (
        f"answer: the {n_top}-cluster deviation {trend} as p → 1 (∝ (1-p)^{fmt(a)}: "
        f"{', '.join(fmt(v) for v in at['rel_dev'])} at p = "
        f"{', '.join(f'{v:g}' for v in at['p'])}; resolved, {fmt(last['z'])} s.e. at "
        f"p={top_p:g}): the n-cluster approximation {verdict}"
    )


def c_p_to_1(data: ReportData) -> Claim:
    """Evaluate Sec. 5.3: for p → 1 COMF is not exact, the n-cluster result much better.

    Does it become exact? (left open in the paper.) From :func:`deviations`; criterion at the
    largest p: COMF off by more than K s.e. (its simulation relaxed) and the cluster deviation
    at the largest n common to every p at least ``MUCH`` times smaller than COMF's (partly: one
    of them). The open question is answered in the numbers from the trend in 1 - p.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p_to_1``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run, or no p has both cluster and COMF flows
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    dev = deviations(data.table(SWEEP))
    cl, comf = dev[dev["method"] == "cluster"], dev[dev["method"] == "comf"]
    if cl.empty or comf.empty:
        raise LookupError(f"no cluster or COMF flows in sweep {SWEEP}")
    ps = sorted(set(cl["p"]) & set(comf["p"]))
    if not ps:
        raise LookupError(f"no p with both cluster and COMF flows in sweep {SWEEP}")
    n_top = int(min(cl[cl["p"] == p]["n"].max() for p in ps))
    parts = []
    for p in ps:
        rows = cl[cl["p"] == p].sort_values("n")
        c = comf[comf["p"] == p].iloc[0]
        tail = rows[rows["n"] >= 2].tail(FIT_N)
        rate = geometric_rate(tail["n"], tail["rel_dev"])
        resolved = rows[rows["z"] > K]["n"].astype(int).tolist()
        relax = "" if c["relaxed"] else f", not relaxed (drift {fmt(c['max_drift'])} s.e.)"
        parts.append(
            f"p={p:g}: |Δf|/f n=" + ", ".join(
                f"{int(r.n)}: {fmt(r.rel_dev)}" for r in rows.itertuples())
            + f"; COMF {fmt(c['rel_dev'])}; rate per n {fmt(rate)} (n={int(tail['n'].min())}.."
            f"{int(tail['n'].max())}); resolved (> {K:g} s.e.) n = "
            f"{'/'.join(map(str, resolved)) or 'none'}, resolution {fmt(c['resolution'])}"
            + relax
        )  # fmt: skip
    top = ps[-1]
    c_top = comf[comf["p"] == top].iloc[0]
    n_row = cl[(cl["p"] == top) & (cl["n"] == n_top)].iloc[0]
    comf_off = bool(c_top["z"] > K) and bool(c_top["relaxed"])
    better = bool(n_row["rel_dev"] * MUCH <= c_top["rel_dev"])
    verdict = HOLDS if comf_off and better else (PARTLY if comf_off or better else FAILS)
    numbers = (
        "; ".join(parts) + f"; at p={top:g}: COMF {fmt(c_top['z'])} s.e. off, the {n_top}-cluster "
        f"{fmt(c_top['rel_dev'] / n_row['rel_dev'])} times closer; " + _answer(cl, n_top, top)
    )
    return Claim(
        "5.3",
        "For p → 1 COMF is not exact while the n-cluster approximation does much better; "
        "does it become exact? (left open in the paper)",
        f"vmax=2, p={', '.join(f'{p:g}' for p in ps)}: max over the sweep's densities of "
        "|f - f_sim|/f_sim for COMF and the n-cluster approximations, resolved where > "
        f"{K:g} s.e.; geometric rate in n (fit over the last {FIT_N} n), power of 1-p at "
        f"n={n_top}; criterion at p={top:g}: COMF off by > {K:g} s.e. and the {n_top}-cluster "
        f"at least {MUCH:g} times closer (partly: one of them)",
        numbers,
        verdict,
    )
