"""Sec. 5.2: at p = 1 the metastable states of vmax > 1 do not exist for vmax = 1.

Checked by exhaustion, as the report does for vmax = 2 (:func:`._data.p1_exhaustive`): every
configuration (cells and velocities) of every small ring, with every number of cars, is run
at p = 1, and the stationary flows reached are collected per ring (the sweep
``p1_vmax1_exhaustive`` of the kind ``p1-exhaustive``; its rings:
:func:`._plan.p1_vmax1_points`). A metastable branch would show as two flows on one ring (one
start keeps moving, another has stopped). The same rings at vmax = 2 with c <= 1/3 are the
contrast, where the state ``..1..1..`` keeps its flow.
"""

from __future__ import annotations

from ._compare import FAILS, HOLDS, Claim, fmt
from ._data import ReportData

__all__ = ["c_p1_vmax1_no_metastable"]


def c_p1_vmax1_no_metastable(data: ReportData) -> Claim:
    """Evaluate Sec. 5.2: at p=1 the metastable states do not exist for vmax=1.

    The stationary flow does not depend on the start. Criterion: one stationary flow per ring
    and per density at vmax=1 (a metastable branch is a second one), and more than one on every
    vmax=2 contrast ring, where it must show.

    Parameters
    ----------
    data : ReportData
        The report's data; reads the sweep ``p1_vmax1_exhaustive``.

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
    table = data.table("p1_vmax1_exhaustive")
    v1, v2 = table[table["vmax"] == 1], table[table["vmax"] == 2]
    several = v1[v1["flows"].str.contains(";")]
    # Rings of equal density (L=4 N=2, L=6 N=3, ...) must agree too: f is a function of c.
    per_density = v1.groupby(v1["density"].round(12))["flows"].nunique()
    one_flow = several.empty and bool((per_density == 1).all())
    contrast = v2[v2["flows"].str.contains(";")]
    numbers = (
        f"vmax=1: {len(v1)} rings, {int(v1['configurations'].sum())} configurations; "
        f"rings with more than one stationary flow: {len(several)}; densities with more "
        f"than one: {int((per_density > 1).sum())} of {len(per_density)}"
        + (" (" + ", ".join(f"L={r.length} N={r.cars}: {r.flows}"
                            for r in several.itertuples()) + ")" if len(several) else "")
        + f"; stationary flow at every density: {'; '.join(sorted(set(v1['flows'])))} "
        f"(max {fmt(v1['max_flow'].max())}); vmax=2 for contrast: "
        + ", ".join(f"L={r.length} N={r.cars}: flows {r.flows.replace(';', ', ')} "
                    f"from {r.configurations} configurations" for r in v2.itertuples())
    )  # fmt: skip
    return Claim(
        "5.2",
        "p=1: the metastable states do not exist for vmax=1 (the stationary flow does not "
        "depend on the start)",
        "flow after L steps, averaged over L steps, from every configuration (cells and "
        f"velocities 0..vmax) of every ring L = 2..{int(v1['length'].max())}, N = 1..L at "
        "vmax=1, p=1; criterion: one stationary flow per ring and per density (a metastable "
        "branch is a second one); vmax=2 rings with c <= 1/3 as contrast, where it must show",
        numbers,
        HOLDS if one_flow and len(contrast) == len(v2) else FAILS,
    )
