"""Claims respond to the data (synthetic tables): agreement holds, a shifted simulation does
not, missing data is 'not available' with its reason; the plan's sizes are consistent."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from nasch.params import ParameterError
from nasch.report import (
    CLAIMS,
    FIGURES,
    SIZES,
    Claim,
    ReportData,
    SweepSpec,
    check_size,
    evaluate_claims,
    sweep_plan,
)
from nasch.report._claims import c_p0, c_particle_hole, c_sim_vs_exact_vmax1, c_symmetry
from nasch.report._html import render_index
from nasch.report._stages import (
    FigureOutcome,
    Plan,
    SweepRun,
    stage_claims,
    stage_figures,
    stage_page,
    stage_plan,
    stage_sweeps,
    stage_tables,
)
from nasch.sweeps import grid

FILES = ("png", "svg", "csv")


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
    # The p -> 1 sweep sizes its own rings: its claim needs ~1e-4 relative errors.
    sims = [pt for s in sweep_plan("quick") if s.name != "vmax2_p_to_1" for pt in s.points
            if pt.kind == "simulate"]  # fmt: skip
    assert all(pt.option("length") == SIZES["quick"].length for pt in sims)
    slow = [pt for pt in sims if pt.p <= 0.01]
    assert slow and all(pt.option("warmup") == SIZES["quick"].slow_warmup for pt in slow)


def test_page_escapes_every_inserted_text():
    """Markup in a claim, a number, a message, a caption or a file name reaches the page as
    text, never as markup."""
    evil = "<script>alert(1)</script> & 'x'"
    html = render_index(
        version="0",
        size={"name": "tiny", "note": "n<1"},
        seed=0,
        executor="serial <b>",
        seconds=1.0,
        figures=[
            {"stem": "a", "title": "A", "caption": "x<y", "missing": "r&d"},
            FigureOutcome("b", "B", evil, files={k: f"figures/{evil}.{k}" for k in FILES}),
        ],
        claims=[Claim("1", "<b>", "c", evil, "does not hold"), Claim("2", "d", "e", "f", evil)],
        sweeps=[{"name": "s", "purpose": evil, "points": 1, "missing": f"sweep failed: {evil}"}],
        files={evil: "claims.csv"},
    )
    assert "<script>" not in html and "<b>&lt;" not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; &#39;x&#39;" in html
    assert "&lt;b&gt;" in html and "x&lt;y" in html and "not available: r&amp;d" in html
    assert "serial &lt;b&gt;" in html and "n&lt;1" in html
    # The file name in an attribute is escaped too (quotes included).
    assert 'src="figures/&lt;script&gt;alert(1)&lt;/script&gt; &amp; &#39;x&#39;.png"' in html
    # The only tags are the template's.
    tags = set(re.findall(r"<([a-zA-Z0-9]+)", html))
    assert tags <= {"html", "head", "meta", "title", "style", "body", "h1", "h2", "h3", "p",
                    "b", "ul", "li", "table", "tr", "th", "td", "figure", "img", "figcaption",
                    "a", "br"}  # fmt: skip


def _plan(tmp_path) -> Plan:
    """A plan with one tiny sweep of cheap theory points."""
    spec = SweepSpec("vmax1_p0.5", "test", grid(["exact", "mf"], 1, 0.5, [0.2, 0.5]))
    return Plan(out=tmp_path, size=SIZES["tiny"], seed=0, sweeps=[spec])


def test_stage_plan_is_the_sweep_plan(tmp_path):
    plan = stage_plan(tmp_path, size="tiny", seed=3)
    assert plan.size is SIZES["tiny"] and plan.seed == 3 and plan.out == tmp_path
    assert [s.name for s in plan.sweeps] == [s.name for s in sweep_plan("tiny")]
    with pytest.raises(ParameterError, match="size"):
        stage_plan(tmp_path, size="huge", seed=0)


def test_stage_sweeps_and_tables_write_one_csv_per_sweep(tmp_path):
    plan = _plan(tmp_path)
    runs = stage_sweeps(plan, "serial", progress=False)
    assert [r.spec.name for r in runs] == ["vmax1_p0.5"] and runs[0].missing is None
    assert len(runs[0].table) == 4 and (tmp_path / "cache").is_dir()
    data, rows = stage_tables(plan, runs, progress=False)
    assert list(data.tables) == ["vmax1_p0.5"]
    assert rows[0]["table"] == "tables/vmax1_p0.5.csv" and rows[0]["failed"] == 0
    assert len(pd.read_csv(tmp_path / "tables" / "vmax1_p0.5.csv")) == 4
    assert pd.read_csv(tmp_path / "sweeps.csv")["name"].tolist() == ["vmax1_p0.5"]


def test_a_failed_sweep_is_missing_with_its_reason(tmp_path):
    plan = _plan(tmp_path)
    runs = [SweepRun(plan.sweeps[0], missing="sweep vmax1_p0.5 failed: boom")]
    data, rows = stage_tables(plan, runs, progress=False)
    assert data.missing["vmax1_p0.5"].endswith("boom") and "table" not in rows[0]
    claims = stage_claims(plan, data)
    assert any("boom" in c.verdict for c in claims)
    assert len(pd.read_csv(tmp_path / "claims.csv")) == len(CLAIMS)


def test_stage_figures_says_why_a_figure_is_missing(tmp_path):
    data = ReportData(size=SIZES["tiny"], seed=0)
    data.missing["vmax1_p0.5"] = "sweep vmax1_p0.5 failed: boom"
    figures = stage_figures(_plan(tmp_path), data)
    assert [f.stem for f in figures] == [job.stem for job in FIGURES]
    assert all(f.files is None and f.status.startswith("not available: ") for f in figures)
    assert figures[0].status == "not available: sweep vmax1_p0.5 failed: boom"
    assert not (tmp_path / "figures").exists()


def test_stage_page_renders_the_stages_outcome(tmp_path):
    plan = _plan(tmp_path)
    fig = FigureOutcome("f", "Fig. X", "cap", missing="why")
    claim = Claim("9", "a claim", "c", "n", "holds")
    index = stage_page(plan, version="0", executor="serial", seconds=2.0, figures=[fig],
                       claims=[claim], sweeps=[])  # fmt: skip
    html = index.read_text()
    assert index == tmp_path / "index.html"
    assert "a claim" in html and "not available: why" in html and 'id="f"' in html


@pytest.mark.parametrize("bad", ["", "  "])
def test_reproduce_refuses_an_empty_out_before_anything_runs(bad, tmp_path, monkeypatch):
    from nasch.params import ParameterError
    from nasch.report import reproduce

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ParameterError, match="out must be a path"):
        reproduce(bad, size="tiny", client="serial", progress=False)
    assert list(tmp_path.iterdir()) == []


def test_reproduce_refuses_a_file_as_out(tmp_path):
    from nasch.params import ParameterError
    from nasch.report import reproduce

    (tmp_path / "f").write_text("mine")
    with pytest.raises(ParameterError, match="must be a directory"):
        reproduce(tmp_path / "f", size="tiny", client="serial", progress=False)
    assert (tmp_path / "f").read_text() == "mine"
