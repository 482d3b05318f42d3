"""The section "Beyond the paper": its sweep, figure and claims, and where the page puts them."""

from __future__ import annotations

import numpy as np
import pandas as pd

from nasch.report import CLAIMS, FIGURES, sweep_plan
from nasch.report._claims_vdr import (
    TOL,
    branches,
    c_vdr_branches_differ,
    c_vdr_branches_meet,
    c_vdr_lifetime,
)
from nasch.report._compare import Claim
from nasch.report._data import ReportData
from nasch.report._html import render_index
from nasch.report._plan import VDR_LAW, check_size


def test_the_vdr_sweep_figure_and_claims_come_after_the_papers():
    for size in ("tiny", "quick", "full"):
        spec = {s.name: s for s in sweep_plan(size)}["vdr_hysteresis"]
        laws = {pt.option("braking") for pt in spec.points}
        assert laws == {VDR_LAW, None}  # VDR and its NaSch reference
        inits = {pt.option("init") for pt in spec.points if pt.kind == "simulate"}
        assert inits == {"free-flow", "megajam", None}
    stems = [job.stem for job in FIGURES]
    first = stems.index("beyond_vdr_hysteresis")
    assert all(job.title.startswith("Beyond") for job in FIGURES[first:])
    assert not any(job.title.startswith("Beyond") for job in FIGURES[:first])
    sections = [s for s, _, _ in CLAIMS]
    first = sections.index("Beyond: VDR")
    assert sections[first : first + 3] == ["Beyond: VDR"] * 3
    assert all(s.startswith("Beyond") for s in sections[first:])


def _page(claims, figures):
    return render_index(version="0", size={"name": "tiny", "note": ""}, seed=0, executor="serial",
                        seconds=1.0, figures=figures, claims=claims, sweeps=[],
                        files={})  # fmt: skip


def test_beyond_claims_and_figures_go_into_their_own_section():
    claims = [Claim("4.1", "paper claim", verdict="holds"),
              Claim("Beyond: VDR", "beyond claim", verdict="does not hold")]  # fmt: skip
    figures = [{"stem": "a", "title": "Fig. 3", "caption": "paper figure", "missing": "x"},
               {"stem": "b", "title": "Beyond: VDR", "caption": "beyond figure",
                "missing": "y"}]  # fmt: skip
    html = _page(claims, figures)
    head = html.index('<h2 id="beyond">Beyond the paper</h2>')
    assert html.index("paper claim") < head < html.index("beyond claim")
    assert html.index("paper figure") < head < html.index("beyond figure")
    # The paper's summary counts the paper's claims only; a failed beyond claim is no
    # disagreement with the paper.
    assert "1 claims: 1 holds." in html
    assert "Where our numbers disagree" not in html
    assert "Beyond the paper" not in _page(claims[:1], figures[:1])


def _table(up, down, se, life, censored, densities=(0.05, 0.14, 0.18, 0.25)):
    rows = []
    for init, flows in (("free-flow", up), ("megajam", down)):
        rows += [dict(kind="simulate", vmax=5, p=0.01, density=c, braking=list(VDR_LAW),
                      init=init, flow=f, flow_stderr=se, warmup=10, steps=10, length=500)
                 for c, f in zip(densities, flows, strict=True)]  # fmt: skip
    rows += [dict(kind="lifetime", vmax=5, p=0.01, density=c, braking=list(VDR_LAW),
                  lifetime=t, lifetime_stderr=0.1 * t, lifetime_censored=k, lifetime_steps=3000,
                  replicas=16, length=500)
             for c, t, k in zip(densities, life, censored, strict=True)]  # fmt: skip
    data = ReportData(size=check_size("tiny"), seed=0)
    data.tables["vdr_hysteresis"] = pd.DataFrame(rows)
    return data


def test_vdr_claims_on_synthetic_branches():
    good = _table(up=[0.25, 0.70, 0.40, 0.37], down=[0.25, 0.44, 0.40, 0.37], se=1e-3,
                  life=[np.nan, np.nan, 200.0, 40.0], censored=[1, 1, 0, 0])  # fmt: skip
    assert list(branches(good)["apart"]) == [False, True, False, False]
    assert [c(good).verdict for c in (c_vdr_branches_differ, c_vdr_branches_meet,
                                      c_vdr_lifetime)] == ["holds"] * 3  # fmt: skip
    # A free-flow branch that never rises above the jam: no second branch.
    flat = _table(up=[0.25, 0.44 + TOL / 2, 0.40, 0.37], down=[0.25, 0.44, 0.40, 0.37],
                  se=1e-5, life=[np.nan, np.nan, 200.0, 40.0], censored=[1, 1, 0, 0])  # fmt: skip
    assert c_vdr_branches_differ(flat).verdict == "does not hold"
    # Apart also far above the expected interval: partly; and then nowhere do they meet above.
    wide = _table(up=[0.25, 0.70, 0.60, 0.37], down=[0.25, 0.44, 0.40, 0.20], se=1e-3,
                  life=[np.nan, np.nan, 40.0, 200.0], censored=[1, 1, 0, 0])  # fmt: skip
    assert c_vdr_branches_differ(wide).verdict == "partly"
    # A lifetime that rises with density fails the trend.
    assert c_vdr_lifetime(wide).verdict == "does not hold"
    # Megajam above free flow outside the interval: they do not meet.
    apart_above = _table(up=[0.25, 0.70, 0.30, 0.37], down=[0.25, 0.44, 0.40, 0.37],
                         se=1e-3, life=[np.nan] * 2 + [1.0, 1.0],
                         censored=[1, 1, 0, 0])  # fmt: skip
    assert c_vdr_branches_meet(apart_above).verdict == "does not hold"
