"""Claims respond to the data (synthetic tables): agreement holds, a shifted simulation does
not, missing data is 'not available' with its reason; the plan's sizes are consistent."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.params import ParameterError
from nasch.report import CLAIMS, SIZES, ReportData, check_size, evaluate_claims, sweep_plan
from nasch.report._claims import c_p0, c_particle_hole, c_sim_vs_exact_vmax1, c_symmetry
from nasch.report._html import render_index


def _exact(c):
    return 0.5 * (1 - np.sqrt(1 - 4 * 0.5 * c * (1 - c)))  # Eq. (v1flow) at p = 1/2


def _vmax1(shift: float = 0.0, seed: int = 5) -> pd.DataFrame:
    """Simulation rows = exact flow + Gaussian noise of the stated error (+ shift)."""
    rng = np.random.default_rng(seed)
    c = np.round(np.linspace(0.1, 0.9, 9), 10)
    err = np.full(c.size, 1e-3)
    sim = pd.DataFrame(
        {
            "kind": "simulate",
            "vmax": 1,
            "p": 0.5,
            "density": c,
            "flow": _exact(c) + err * rng.standard_normal(c.size) + shift,
            "flow_stderr": err,
        }
    )
    exact = pd.DataFrame({"kind": "exact", "vmax": 1, "p": 0.5, "density": c, "flow": _exact(c)})
    return pd.concat([sim, exact], ignore_index=True)


def _data(**tables) -> ReportData:
    return ReportData(size=SIZES["tiny"], seed=0, tables=dict(tables))


def test_agreement_holds_and_a_shift_of_ten_errors_does_not():
    # Seed 5: |noise| stays below 4 s.e. at all 9 points (K = 4 of the module).
    assert c_sim_vs_exact_vmax1(_data(**{"vmax1_p0.5": _vmax1()})).verdict == "holds"
    claim = c_sim_vs_exact_vmax1(_data(**{"vmax1_p0.5": _vmax1(shift=0.01)}))
    assert claim.verdict == "does not hold" and "s.e." in claim.numbers


def test_symmetry_claim_sees_an_asymmetric_diagram():
    table = _vmax1()
    assert c_symmetry(_data(**{"vmax1_p0.5": table})).verdict == "holds"
    skew = table.copy()
    sim = skew["kind"] == "simulate"
    skew.loc[sim, "flow"] += 0.02 * skew.loc[sim, "density"]
    assert c_symmetry(_data(**{"vmax1_p0.5": skew})).verdict == "does not hold"


def test_particle_hole_from_cluster_probabilities():
    c = np.linspace(0.1, 0.9, 5)

    def table(excess):
        p10 = c * (1 - c) + excess
        return pd.DataFrame(
            {
                "kind": "simulate",
                "vmax": 1,
                "p": 0.5,
                "density": c,
                "cluster3_100": p10 / 2,
                "cluster3_101": p10 / 2,
                "cluster3_100_stderr": 1e-4,
                "cluster3_101_stderr": 1e-4,
            }
        )

    good = _data(**{"vmax1_p0.5": table(0.01), "vmax2_p0.5": table(0.02)})
    assert c_particle_hole(good).verdict == "holds"
    bad = _data(**{"vmax1_p0.5": table(0.01), "vmax2_p0.5": table(0.0)})
    assert c_particle_hole(bad).verdict == "does not hold"


def test_p0_claim_uses_the_actual_density():
    c = np.array([0.1, 0.3, 0.6])
    used = np.round(c * 101) / 101
    rows = []
    for init in ("random", "homogeneous"):
        rows.append(
            pd.DataFrame(
                {
                    "kind": "simulate",
                    "vmax": 5,
                    "p": 0.0,
                    "density": c,
                    "density_used": used,
                    "init": init,
                    "flow": np.minimum(5 * used, 1 - used),
                }
            )
        )
    table = pd.concat(rows, ignore_index=True)
    assert c_p0(_data(p0=table)).verdict == "holds"
    table.loc[0, "flow"] -= 0.01
    claim = c_p0(_data(p0=table))
    assert claim.verdict == "does not hold" and "c = 0.1" in claim.numbers


def test_missing_data_gives_not_available_with_reason():
    data = _data()
    data.missing["vmax2_p0.5"] = "sweep vmax2_p0.5 failed: boom"
    claims = evaluate_claims(data)
    assert len(claims) == len(CLAIMS)
    assert all(c.verdict.startswith("not available: ") for c in claims if c.section != "4.3")
    assert any("boom" in c.verdict for c in claims)


def test_error_rows_are_left_out_of_the_data():
    table = _vmax1()
    table["error"] = None
    table.loc[0, "error"] = "ConvergenceError: x"
    table.loc[0, "flow"] = 99.0
    data = _data(**{"vmax1_p0.5": table})
    assert data.table("vmax1_p0.5")["flow"].max() < 1
    assert c_sim_vs_exact_vmax1(data).verdict == "holds"


def test_sizes_and_plan():
    with pytest.raises(ParameterError, match="size"):
        check_size("huge")
    for name in ("tiny", "quick", "full"):
        plan = sweep_plan(name)
        names = [s.name for s in plan]
        assert len(set(names)) == len(names)
        keys = [pt.key for s in plan for pt in s.points]
        assert len(keys) == len(set(keys)), f"duplicate points in {name}"
        assert 0.2 in SIZES[name].densities() and 0.5 in SIZES[name].densities()
    sims = [pt for s in sweep_plan("quick") for pt in s.points if pt.kind == "simulate"]
    assert all(pt.option("length") == SIZES["quick"].length for pt in sims)
    slow = [pt for pt in sims if pt.p <= 0.01]
    assert slow and all(pt.option("warmup") == SIZES["quick"].slow_warmup for pt in slow)


def test_html_escapes_text():
    from nasch.report import Claim

    html = render_index(
        version="0",
        size={"name": "tiny", "note": "n<1"},
        seed=0,
        executor="serial",
        seconds=1.0,
        figures=[{"stem": "a", "title": "A", "caption": "x<y", "missing": "r&d"}],
        claims=[Claim("1", "<b>", "c", "n", "holds")],
        sweeps=[],
        files={},
    )
    assert "&lt;b&gt;" in html and "x&lt;y" in html and "not available: r&amp;d" in html
