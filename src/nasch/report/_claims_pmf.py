"""Sec. 3.4: pMF for vmax=2 "has to take into account more GoE states"."""

from __future__ import annotations

import numpy as np

from ._compare import FAILS, HOLDS, PARTLY, Claim, fmt, nanmax, pair, zscore
from ._data import ReportData

SWEEP = "vmax2_p0.5"


def c_pmf_more_goe(data: ReportData) -> Claim:
    """Evaluate Sec. 3.4: for vmax=2 pMF has to take into account more GoE states.

    MF, pMF without the one-step GoE states, and pMF without every state that cannot recur
    (``goe="n-step"``: here also ``0..2``), each against the simulation at vmax=2, p=0.5.
    Criterion: the n-step pMF's max error is smaller than the one-step's by more than 2 s.e. and
    it is closer at most densities (partly: smaller and closer at most densities, by less).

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
        If the sweep did not run, lacks a flow, or the two pMF variants and MF have
        different densities (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    c, sim, err, mf = pair(data, SWEEP, "mf")
    dev = {}
    for name, where in [("one-step", {"goe": "one-step"}), ("n-step", {"goe": "n-step"})]:
        c2, _, _, th = pair(data, SWEEP, "pmf", **where)
        if not np.array_equal(c2, c):
            raise LookupError(f"pMF {name} and MF have different densities in {SWEEP}")
        dev[name] = np.abs(th - sim)
    d_mf = np.abs(mf - sim)
    one, many = dev["one-step"], dev["n-step"]
    closer = int(np.sum(many < one))
    gain = float(one.max() - many.max())
    resolution = float(np.nanmax(err)) if np.isfinite(err).any() else 0.0
    parts = [
        f"max|f - f_sim|: MF {fmt(d_mf.max())}, pMF one-step {fmt(one.max())} "
        f"({fmt(nanmax(zscore(one, err)))} s.e.), pMF n-step {fmt(many.max())} "
        f"({fmt(nanmax(zscore(many, err)))} s.e.)",
        f"mean |f - f_sim|: one-step {fmt(one.mean())}, n-step {fmt(many.mean())}",
        f"n-step closer at {closer} of {len(c)} densities",
        f"the extra GoE states remove {100 * gain / one.max():.1f} % of pMF's max error",
    ]
    improves = gain > 0 and closer > len(c) / 2
    if improves and gain > 2 * resolution:
        verdict = HOLDS
    elif improves:
        verdict = PARTLY
        parts.append(f"the max-error gain {fmt(gain)} is within 2 s.e. = {fmt(2 * resolution)}")
    else:
        verdict = FAILS
    return Claim(
        "3.4",
        "For vmax=2 pMF has to take into account more GoE states: removing every state that "
        "cannot recur (n-step GoE: also 0..2) brings pMF closer to the simulation",
        "vmax=2, p=0.5: max and mean over densities of |f - f_sim| for MF, pMF without the "
        "one-step GoE states and pMF without every state that cannot recur; criterion: the "
        "n-step max error is smaller by more than 2 s.e. and it is closer at most densities",
        "; ".join(parts),
        verdict,
    )
