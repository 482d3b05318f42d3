"""Figures from small synthetic tables: every function returns a Figure with the expected
artists, files are written atomically as valid PNG/SVG, pyplot is never imported."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from nasch import figures as F

DENS = np.linspace(0.1, 0.9, 5)


def _rows(kind: str, **extra) -> list[dict]:
    rows = []
    for c in DENS:
        row = {"kind": kind, "vmax": 2, "p": 0.5, "density": c, "flow": c * (1 - c), **extra}
        if kind == "simulate":
            row["flow_stderr"] = 0.01
        for a in range(3):
            row[f"g_{a}"] = [0.2, 0.3, 0.5][a]
            row[f"g_{a}_stderr"] = 0.01
        for occ in F.OCCUPATIONS:
            row[f"cluster3_{occ}"] = c / 6
            row[f"cluster3_{occ}_stderr"] = 0.001
        for n in range(6):
            row[f"headway_{n}"] = 0.5**n * c
            row[f"jam_size_{n + 1}"] = 0.5 ** (n + 1)
        rows.append(row)
    return rows


def _table(*kinds: str) -> pd.DataFrame:
    rows = []
    for kind in kinds:
        if kind.startswith("cluster"):
            rows += _rows("cluster", n=int(kind[len("cluster") :]))
        else:
            rows += _rows(kind)
    return pd.DataFrame(rows)


def _lines(fig: Figure) -> list[str]:
    return [line.get_label() for ax in fig.axes for line in ax.get_lines()]


def test_fundamental_diagrams_draw_every_method():
    fig = F.fig3_vmax1(_table("simulate", "exact", "mf"))
    assert isinstance(fig, Figure)
    assert {"exact", "MF"} <= set(_lines(fig))
    fig = F.fig4_fund2(_table("simulate", *(f"cluster{n}" for n in range(1, 6))))
    assert [f"{n}-cluster" for n in range(1, 6)] == [x for x in _lines(fig) if "cluster" in x]
    assert {"MF", "pMF"} <= set(_lines(F.fig5_goe(_table("simulate", "mf", "pmf"))))
    fig = F.fig7_smallp(_table("simulate", "cluster2", "cluster3", "comf"))
    assert len(fig.axes) == 2
    assert fig.axes[0].get_lines()[0].get_linestyle() == ":"  # 2-cluster dotted, as the paper
    assert "COMF" in [line.get_label() for line in fig.axes[1].get_lines()]


def test_missing_method_leaves_it_out_instead_of_failing():
    fig = F.fig4_fund2(_table("simulate", "cluster1"))
    assert [x for x in _lines(fig) if "cluster" in x] == ["1-cluster"]


def test_p0_random_and_homogeneous():
    sim = pd.DataFrame(_rows("simulate", init="random") + _rows("simulate", init="homogeneous"))
    det = pd.DataFrame(_rows("deterministic"))
    fig = F.fig_p0(pd.concat([sim, det], ignore_index=True))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("random" in x for x in labels) and any("homogeneous" in x for x in labels)


def test_distributions():
    left = _table("simulate", "comf")
    right = _table("simulate")
    assert len(F.fig6_headways(left, right).axes) == 2
    fig = F.fig8_g(_table("simulate", "comf"))
    assert sum("COMF" in x for x in _lines(fig)) == 3
    fig = F.fig9_p3(_table("simulate", "cluster3"), title="Fig. 11")
    assert len(fig.axes) == 6 and "Fig. 11" in fig._suptitle.get_text()
    fig = F.fig_jam_sizes(_table("simulate", "comf", "cluster2").query("density == 0.5"))
    assert {"COMF", "2-cluster"} <= set(_lines(fig))
    assert fig.axes[0].get_yscale() == "log"


def test_array_columns_sorted_numerically():
    table = pd.DataFrame([{"headway_10": 1, "headway_2": 2, "headway_2_stderr": 0, "x": 1}])
    assert F.array_columns(table, "headway") == [(2, "headway_2"), (10, "headway_10")]


def test_special_figures():
    grid = np.full((20, 30), -1)
    grid[:, ::3] = 1
    fig = F.fig_spacetime({0.0: grid, 0.5: grid}, vmax=2, density=1 / 3)
    assert len(fig.axes) == 2
    series = pd.DataFrame(
        {"time": [0, 1, 0, 1], "label": ["a", "a", "b", "b"], "flow": [1 / 3] * 4}
    )
    assert len(F.fig_p1(series, _table("simulate", "deterministic")).axes) == 2
    p = np.geomspace(0.01, 0.5, 6)
    fig = F.fig_correlation_length(
        pd.DataFrame({"p": p, "correlation_length": p**-0.5}),
        pd.DataFrame({"p": p, "correlation_length": p**-0.5, "correlation_length_stderr": 0.1}),
    )
    assert fig.axes[0].get_xscale() == "log" and fig.axes[0].get_yscale() == "log"
    fig = F.fig11_goe("..12..", vmax=2, has_predecessor=False)
    assert "Garden of Eden" in fig.axes[0].get_title()


def test_save_figure_writes_png_and_svg(tmp_path):
    paths = F.save_figure(F.fig3_vmax1(_table("simulate", "exact")), tmp_path / "fig3")
    assert [p.name for p in paths] == ["fig3.png", "fig3.svg"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in paths[1].read_bytes()[:500]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig3.png", "fig3.svg"]


@pytest.mark.parametrize("module", ["nasch.figures"])
def test_pyplot_never_imported(module):
    code = (
        f"import sys, {module} as m; m.fig3_vmax1; "
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.fixture(scope="module")
def sweep_table() -> pd.DataFrame:
    """A real sweep table: columns as the sweeps name them, not as this file spells them."""
    from nasch.sweeps import grid, run_sweep

    sim = {"length": 60, "steps": 200, "warmup": 50, "replicas": 2}
    points = (
        grid("simulate", 2, 0.5, [0.2, 0.5], **sim)
        + grid("comf", 2, 0.5, [0.2, 0.5])
        + grid("cluster", 2, 0.5, [0.2, 0.5], n=3)
    )
    return run_sweep(points, client="serial", progress=False)


def _data_points(fig: Figure) -> int:
    return sum(len(line.get_xdata()) for ax in fig.axes for line in ax.get_lines())


def test_distributions_draw_the_columns_of_a_real_sweep(sweep_table):
    """Every distribution figure finds its data under the sweeps' column names (a figure
    looking for columns the sweeps do not write draws lines without points)."""
    figures = {
        "fig6": F.fig6_headways(sweep_table, sweep_table),
        "fig8": F.fig8_g(sweep_table),
        "fig9": F.fig9_p3(sweep_table),
        "jams": F.fig_jam_sizes(sweep_table.query("density == 0.5")),
    }
    for name, fig in figures.items():
        lines = [line for ax in fig.axes for line in ax.get_lines()]
        assert lines and all(len(line.get_xdata()) > 0 for line in lines), name


def test_goe_figure_draws_both_pmf_variants_and_their_distance():
    one = pd.DataFrame(_rows("pmf", goe="one-step"))
    many = pd.DataFrame(_rows("pmf", goe="n-step")).assign(flow=lambda t: t["flow"] + 0.01)
    fig = F.fig5_goe(pd.concat([_table("simulate", "mf"), one, many], ignore_index=True))
    assert len(fig.axes) == 2
    top, bottom = ([line.get_label() for line in ax.get_lines()] for ax in fig.axes)
    assert {"MF", "pMF, one-step GoE", "pMF, n-step GoE"} <= set(top)
    assert {"pMF, one-step GoE", "pMF, n-step GoE"} <= set(bottom)
    # The distance panel: theory minus simulation (the synthetic sim equals one-step pMF).
    dist = {line.get_label(): line.get_ydata() for line in fig.axes[1].get_lines()}
    assert np.allclose(dist["pMF, one-step GoE"], 0.0)
    assert np.allclose(dist["pMF, n-step GoE"], 0.01)
    # Legends name exactly the drawn lines' styles.
    for ax in fig.axes:
        legend = {t.get_text() for t in ax.get_legend().get_texts()}
        assert {"pMF, one-step GoE", "pMF, n-step GoE"} <= legend
