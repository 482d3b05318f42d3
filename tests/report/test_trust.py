"""Verdicts a reader can trust: theories on a fine grid for the figures but compared at the
simulation densities, no verdict on a point that failed the drift check, and "not resolved"
where the size cannot tell an approximation from exact."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.figures import fig3_vmax1, fig7_smallp
from nasch.figures._style import UNRELAXED_LABEL
from nasch.report import SIZES, Claim, ReportData, evaluate_claims, sweep_plan
from nasch.report._claims_fd import c_pmf_improves, c_sim_vs_exact_vmax1, c_symmetry
from nasch.report._compare import NOT_RESOLVED, unresolved
from nasch.report._plan import UPDATE_THEORY
from nasch.report._relaxed import claims_view, guard_relaxation
from nasch.report._spec import CURVE_DENSITIES

#: The sweeps whose figures draw theories against density.
CURVE_SWEEPS = ("vmax1_p0.5", "vmax2_p0.5", "vmax2_p0.1", "vmax2_p0.01", "vmax2_p0.75", "p0", "p1")


def _exact(c):
    return 0.5 * (1 - np.sqrt(1 - 2 * c * (1 - c)))  # Eq. (v1flow) at p = 1/2


def _vmax1(drift_at: float | None = None) -> pd.DataFrame:
    """Simulation at the exact flow (error bars 1e-3, no noise) and the exact theory on the
    same densities; ``drift_at``: the density whose drift check failed (9 s.e.)."""
    c = np.round(np.linspace(0.1, 0.9, 9), 10)
    sim = pd.DataFrame({"kind": "simulate", "vmax": 1, "p": 0.5, "density": c,
                        "flow": _exact(c), "flow_stderr": 1e-3, "drift_flow": 0.5})  # fmt: skip
    if drift_at is not None:
        sim.loc[np.isclose(c, drift_at), "drift_flow"] = 9.0
    exact = pd.DataFrame({"kind": "exact", "vmax": 1, "p": 0.5, "density": c, "flow": _exact(c)})
    return pd.concat([sim, exact], ignore_index=True)


def _data(**tables) -> ReportData:
    return ReportData(size=SIZES["tiny"], seed=0, tables=dict(tables))


# -- theories on a fine grid -------------------------------------------------------------------
@pytest.mark.parametrize("size", ["tiny", "quick", "full"])
def test_every_theory_curve_has_100_densities_and_the_simulation_ones(size):
    plan = {spec.name: spec for spec in sweep_plan(size)}
    for name in CURVE_SWEEPS:
        spec = plan[name]
        sim = {round(pt.density, 9) for pt in spec.points if pt.kind == "simulate"}
        curves: dict = {}
        for pt in spec.points:
            if pt.kind != "simulate":
                curves.setdefault((pt.kind, pt.vmax, pt.p, pt.options), set()).add(
                    round(pt.density, 9)
                )
        assert curves, name
        for key, dens in curves.items():
            assert len(dens) >= 100, (name, key)
            assert sim <= dens, (name, key)  # the claims compare there
        # What only draws the curves is declared: the theory densities off the simulation grid.
        assert {round(c, 9) for c in spec.curves} == set().union(*curves.values()) - sim
        assert not {round(c, 9) for c in spec.curves} & sim


def test_curve_grid_never_repeats_a_theory_point_of_the_update_sweep():
    assert len(CURVE_DENSITIES) >= 100
    assert not {round(c, 9) for c in CURVE_DENSITIES} & {round(c, 9) for c in UPDATE_THEORY}
    for vmax in (1, 2, 3, 5):  # the kinks of the p = 0, 1 limits lie on the grid
        assert np.isclose(CURVE_DENSITIES, 1 / (vmax + 1), atol=1e-9).any()


def test_claims_read_theories_only_at_the_simulation_densities():
    table = _vmax1()
    fine = np.round(np.arange(1, 120) / 120, 10)
    fine = fine[~np.isclose(fine[:, None], table["density"].to_numpy()[None, :]).any(axis=1)]
    extra = pd.DataFrame({"kind": "exact", "vmax": 1, "p": 0.5, "density": fine,
                          "flow": _exact(fine) + 1.0})  # fmt: skip  # wrong on purpose
    data = _data(**{"vmax1_p0.5": pd.concat([table, extra], ignore_index=True)})
    data.curves["vmax1_p0.5"] = tuple(fine)
    view = claims_view(data).table("vmax1_p0.5")
    pd.testing.assert_frame_equal(view, table)
    assert c_sim_vs_exact_vmax1(claims_view(data)).verdict == "holds"
    assert c_sim_vs_exact_vmax1(data).verdict == "holds"  # pair() compares at common c anyway
    assert len(data.table("vmax1_p0.5")) == len(table) + len(fine)  # the figures see all


def test_legend_shows_the_dotted_two_cluster_line():
    c = np.round(np.arange(1, 120) / 120, 10)
    rows = [pd.DataFrame({"kind": "cluster", "n": n, "vmax": 2, "p": 0.1, "density": c,
                          "flow": c * (1 - c) * n}) for n in (2, 3)]  # fmt: skip
    rows.append(pd.DataFrame({"kind": "comf", "vmax": 2, "p": 0.1, "density": c, "flow": c}))
    fig = fig7_smallp(pd.concat(rows, ignore_index=True))
    ax = fig.axes[0]
    legend = {t.get_text(): h for t, h in zip(ax.get_legend().texts, ax.get_legend().legend_handles,
                                              strict=True)}  # fmt: skip
    lines = {line.get_label(): line for line in ax.get_lines()}
    for name in ("2-cluster", "3-cluster"):
        assert legend[name].get_linestyle() == lines[name].get_linestyle()
        assert len(lines[name].get_xdata()) == len(c)
    assert lines["2-cluster"].get_linestyle() == ":"


# -- drift -------------------------------------------------------------------------------------
def test_a_point_that_failed_the_drift_check_is_ringed_in_the_figure():
    fig = fig3_vmax1(_vmax1(drift_at=0.3))
    ax = fig.axes[0]
    rings = [line for line in ax.get_lines() if line.get_label() == UNRELAXED_LABEL]
    assert len(rings) == 1 and np.allclose(rings[0].get_xdata(), [0.3])
    assert UNRELAXED_LABEL in [t.get_text() for t in ax.get_legend().texts]
    relaxed = fig3_vmax1(_vmax1()).axes[0]
    assert UNRELAXED_LABEL not in [line.get_label() for line in relaxed.get_lines()]


def test_a_claim_on_an_unrelaxed_point_says_not_relaxed_with_the_drift():
    assert c_symmetry(_data(**{"vmax1_p0.5": _vmax1()})).verdict == "holds"
    claims = evaluate_claims(_data(**{"vmax1_p0.5": _vmax1(drift_at=0.3)}))
    row = next(c for c in claims if c.claim.startswith("The vmax=1 fundamental diagram is symm"))
    assert row.verdict.startswith("not relaxed: vmax1_p0.5 vmax=1, p=0.5, density=0.3: drift 9.0")
    assert row.verdict.endswith("(limit 4 s.e.); with them: holds")
    # The row itself (criterion, numbers) is the one computed with the point.
    assert row.numbers == c_symmetry(_data(**{"vmax1_p0.5": _vmax1(drift_at=0.3)})).numbers
    # A claim that does not read the drifting sweep keeps its verdict.
    assert all(not c.verdict.startswith("not relaxed") for c in claims if "4.1" not in c.section
               and "3.2" not in c.section and "4.2" not in c.section)  # fmt: skip


def test_an_unrelaxed_point_the_claim_does_not_use_changes_nothing():
    data = _data(**{"vmax1_p0.5": _vmax1(drift_at=0.9)})

    def low_densities(d: ReportData) -> Claim:
        t = d.table("vmax1_p0.5")
        sim = t[(t["kind"] == "simulate") & (t["density"] < 0.5)]
        return Claim("x", "y", numbers=f"{sim['flow'].sum():.6f}", verdict="holds")

    assert guard_relaxation(low_densities, data) == low_densities(data)

    def every_density(d: ReportData) -> Claim:
        t = d.table("vmax1_p0.5")
        return Claim("x", "y", numbers=f"{(t['kind'] == 'simulate').sum()}", verdict="holds")

    assert guard_relaxation(every_density, data).verdict.startswith("not relaxed: vmax1_p0.5")


# -- statistical power -------------------------------------------------------------------------
def test_unresolved_names_the_bound_at_the_point_closest_to_resolution():
    assert unresolved([0.0, 0.05], [0.01, 0.01]) is None  # 5 s.e.: resolved
    text = unresolved([0.001, 0.003], [0.001, 0.001])
    assert text == f"{NOT_RESOLVED}: |Δ| = 0.003 < 4 s.e. = 0.004"
    # A floor (finite-ring bound) above K s.e. is the bound, by its name.
    assert unresolved([0.003], [1e-4], floor=0.005, floor_name="1/L").endswith("< 1/L = 0.005")
    assert unresolved([0.006], [1e-4], floor=0.005, floor_name="1/L") is None
    assert unresolved([1e-6], [0.0]) is None  # never fluctuated: any difference is resolved


def _vmax2(pmf_offset: float) -> pd.DataFrame:
    c = np.round(np.linspace(0.1, 0.9, 9), 10)
    flow = 0.2 * c * (1 - c) * 4
    rows = [pd.DataFrame({"kind": "simulate", "vmax": 2, "p": 0.5, "density": c, "flow": flow,
                          "flow_stderr": 1e-3})]  # fmt: skip
    rows.append(
        pd.DataFrame({"kind": "mf", "vmax": 2, "p": 0.5, "density": c, "flow": flow - 0.05})
    )
    rows.append(pd.DataFrame({"kind": "pmf", "vmax": 2, "p": 0.5, "density": c,
                              "flow": flow - pmf_offset}))  # fmt: skip
    return pd.concat(rows, ignore_index=True)


def test_not_exact_within_the_resolution_is_not_resolved_instead_of_partly():
    assert c_pmf_improves(_data(**{"vmax2_p0.5": _vmax2(0.01)})).verdict == "holds"  # 10 s.e.
    claim = c_pmf_improves(_data(**{"vmax2_p0.5": _vmax2(0.002)}))  # 2 s.e.: size cannot tell
    assert claim.verdict == f"{NOT_RESOLVED}: |Δ| = 0.002 < 4 s.e. = 0.004"
    assert claim.numbers.startswith("MF 0.05; pMF 0.002")
    # Not better than MF: that part is resolved and fails, whatever the resolution.
    assert c_pmf_improves(_data(**{"vmax2_p0.5": _vmax2(0.04)})).verdict == "partly"


def test_page_counts_the_new_verdicts_by_their_word_and_greys_them():
    from nasch.report._html import render_index

    claims = [
        Claim("1", "a", verdict="not relaxed: vmax1_p0.5 density=0.3: drift 9.0 s.e."),
        Claim("2", "b", verdict=f"{NOT_RESOLVED}: |Δ| = 0.002 < 4 s.e. = 0.004"),
        Claim("3", "c", verdict=f"{NOT_RESOLVED}: |Δ| = 0.001 < 4 s.e. = 0.004"),
    ]
    html = render_index(version="0", size={"name": "tiny", "note": ""}, seed=0, executor="serial",
                        seconds=1.0, figures=[], claims=claims, sweeps=[], files={})  # fmt: skip
    assert "1 not relaxed, 2 not resolved at this size" in html
    assert html.count('<tr class="na">') == 3
