"""Sec. 4.1 read as a statement about accuracy: COMF's error between the 2- and 3-cluster ones.

"The quality of COMF depends strongly on p; in general its prediction is between the 2- and
3-cluster approximation." The sentence is about how close each method comes to the
simulation, so the row compares the errors |f_method - f_sim| density by density, for every
p of the vmax=2 sweeps; whether COMF's *value* lies between the two cluster values (the
other reading, its own row) is given as the second number.
"""

from __future__ import annotations

import numpy as np

from ._compare import FAILS, HOLDS, PARTLY, Claim, K, fmt, pair
from ._data import ReportData

__all__ = ["c_comf_accuracy_between"]

SWEEPS = ("vmax2_p0.01", "vmax2_p0.1", "vmax2_p0.5", "vmax2_p0.75")
METHODS = {
    "c2": dict(kind="cluster", n=2, ordering="R2341"),
    "c3": dict(kind="cluster", n=3, ordering="R2341"),
    "comf": dict(kind="comf"),
}
#: "In general": at least this fraction of the densities of a p.
MOST = 2 / 3


def _errors(data: ReportData, sweep: str):
    """Densities, the simulation's standard error and each method's flow and error there."""
    got = {name: pair(data, sweep, **where) for name, where in METHODS.items()}
    common = set.intersection(*(set(np.round(g[0], 9)) for g in got.values()))
    if not common:
        raise LookupError(f"no common densities of COMF, 2- and 3-cluster in {sweep}")
    keep = {n: np.isin(np.round(g[0], 9), sorted(common)) for n, g in got.items()}
    c, sim, err, _ = (a[keep["comf"]] for a in got["comf"])
    flows = {n: g[3][keep[n]] for n, g in got.items()}
    return c, sim, err, flows


def between_in_accuracy(sim, err, flows) -> tuple[np.ndarray, np.ndarray]:
    """Test, per density, whether COMF lies between the 2- and 3-cluster approximations.

    Parameters
    ----------
    sim : ndarray
        Simulated flow per density.
    err : ndarray
        Its standard error (NaN counts as 0).
    flows : dict of str to ndarray
        Flow per density of ``"c2"``, ``"c3"`` and ``"comf"``.

    Returns
    -------
    accuracy : ndarray of bool
        COMF's error between the 2- and 3-cluster errors (each side allowed the resolution
        ``K`` standard errors).
    value : ndarray of bool
        COMF's value between the two cluster values (within 1e-9).
    """
    d = {n: np.abs(f - sim) for n, f in flows.items()}
    low, high = np.minimum(d["c2"], d["c3"]), np.maximum(d["c2"], d["c3"])
    tol = K * np.nan_to_num(err, nan=0.0)
    accuracy = (d["comf"] >= low - tol) & (d["comf"] <= high + tol)
    lo = np.minimum(flows["c2"], flows["c3"]) - 1e-9
    hi = np.maximum(flows["c2"], flows["c3"]) + 1e-9
    value = (flows["comf"] >= lo) & (flows["comf"] <= hi)
    return accuracy, value


def c_comf_accuracy_between(data: ReportData) -> Claim:
    """Evaluate Sec. 4.1: COMF's accuracy lies between the 2- and 3-cluster ones.

    The quality of COMF depends strongly on p. Per density (vmax=2, every p of ``SWEEPS`` that
    ran): |f_COMF - f_sim| between |f_2 - f_sim| and |f_3 - f_sim|
    (:func:`between_in_accuracy`); criterion: at >= 2/3 of the densities of every p (partly: of
    some p). The second number: f_COMF between f_2 and f_3.

    Parameters
    ----------
    data : ReportData
        The report's data; reads the sweeps of ``SWEEPS``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If no sweep has the COMF, 2- and 3-cluster flows and the simulation
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    parts, fractions = [], []
    for sweep in SWEEPS:
        try:
            _, sim, err, flows = _errors(data, sweep)
        except LookupError:
            continue
        accuracy, value = between_in_accuracy(sim, err, flows)
        fractions.append(accuracy.mean())
        median = {n: fmt(float(np.median(np.abs(f - sim)))) for n, f in flows.items()}
        parts.append(
            f"p={sweep.split('_p')[1]}: error between at {accuracy.sum()}/{accuracy.size} "
            f"(median |Δf| COMF {median['comf']}, 2-cl {median['c2']}, 3-cl {median['c3']}); "
            f"value between at {value.sum()}/{value.size}"
        )
    if not fractions:
        raise LookupError("2-, 3-cluster and COMF flows and simulations not all available")
    if min(fractions) >= MOST:
        verdict = HOLDS
    elif max(fractions) >= MOST:
        verdict = PARTLY
    else:
        verdict = FAILS
    return Claim(
        "4.1",
        "The quality of COMF depends strongly on p; in general its accuracy lies between "
        "that of the 2- and 3-cluster approximation",
        "per density (vmax=2): |f_COMF - f_sim| between |f_2 - f_sim| and |f_3 - f_sim| "
        f"(each within {K:g} s.e.); criterion: at >= 2/3 of the densities of every p (partly: "
        "of some p); second number: f_COMF between f_2 and f_3",
        "; ".join(parts),
        verdict,
    )
