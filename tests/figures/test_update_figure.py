"""The parallel vs random-sequential figure, drawn from the report's real tiny sweep."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer

from nasch import figures as F
from nasch.report import FIGURES, SIZES, ReportData, report_point, sweep_plan
from nasch.report._plan import UPDATE_DENSITIES, UPDATE_THEORY
from nasch.sweeps import run_sweep


@pytest.fixture(scope="module")
def table():
    (spec,) = [s for s in sweep_plan("tiny") if s.name == "update"]
    return run_sweep(spec.points, func=report_point, client="serial", progress=False)


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_both_updates_with_mf_and_the_exact_flows(table, tmp_path):
    assert "error" not in table or table["error"].isna().all()
    fig = F.fig_update(table)
    left, right = fig.axes
    assert _legend(left) == ["parallel exact (= pMF)", "MF = random-sequential exact",
                             "simulation, parallel", "simulation, random-sequential"]  # fmt: skip
    assert _legend(right) == ["MF", "simulation, parallel", "simulation, random-sequential"]
    n = len(UPDATE_DENSITIES["tiny"])
    for ax in (left, right):
        bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
        assert [len(c.lines[0].get_xdata()) for c in bars] == [n, n]
        assert all(c.has_yerr for c in bars)
        assert all(len(line.get_xdata()) == len(UPDATE_THEORY) for line in ax.get_lines()
                   if not line.get_label().startswith("_"))  # fmt: skip
    # At vmax=1 the parallel points lie on the exact line, the random-sequential ones on MF,
    # well below it at c=1/2: each series is drawn with its own update's numbers.
    exact_line, mf_line = left.get_lines()[:2]
    par, rs = (np.asarray(c.lines[0].get_ydata(), float) for c in left.containers)
    exact_at, mf_at = (np.interp(UPDATE_DENSITIES["tiny"], *line.get_data())
                       for line in (exact_line, mf_line))  # fmt: skip
    assert np.abs(par - exact_at).max() < 0.003 and np.abs(rs - mf_at).max() < 0.003
    assert (par - mf_at).max() > 0.015
    paths = F.save_figure(fig, tmp_path / "update")
    assert paths[0].read_bytes()[:4] == b"\x89PNG"


def test_the_report_job_draws_it_with_its_data(table):
    (job,) = [j for j in FIGURES if j.stem == "sec31_update"]
    fig, data = job.build(ReportData(size=SIZES["tiny"], seed=0, tables={"update": table}))
    assert len(fig.axes) == 2
    assert set(data["kind"]) == {"simulate", "exact", "mf"}
    assert set(data["update"].dropna()) == {"random-sequential"}
    assert (data.groupby("kind").size() >= 100).drop("simulate").all()
