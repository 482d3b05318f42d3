"""Open-road sweep points: point -> row -> cache round trip, the options in the key, the rows
equal to the library's results, refusals."""

from __future__ import annotations

import numpy as np
import pytest

from nasch import simulate_open_road
from nasch.exact import open_road_exact, open_vmax1_limit
from nasch.params import ParameterError
from nasch.report import sweep_plan
from nasch.sweeps import Point, evaluate_point, point_seed, run_sweep

OPTS = {"alpha": 0.3, "beta": 0.7, "length": 20, "steps": 400, "warmup": 200, "replicas": 2}


def test_open_point_row_is_the_simulation_and_survives_the_cache(tmp_path):
    pt = Point("open", 1, 0.25, 0.0, OPTS)
    first = run_sweep([pt], client="serial", progress=False, cache_dir=tmp_path, seed=3)
    assert len(list(tmp_path.rglob("*.json"))) == 1
    again = run_sweep([pt], client="serial", progress=False, cache_dir=tmp_path, seed=3)
    assert first.equals(again)
    row = first.iloc[0]
    want = simulate_open_road(1, 0.25, seed=point_seed(pt, 3), **OPTS)
    assert row["alpha"] == 0.3 and row["beta"] == 0.7
    assert row["current"] == want.current.value
    assert row["current_stderr"] == want.current.stderr
    assert row["bulk_density"] == want.bulk_density.value
    assert row["bulk_density_stderr"] == want.bulk_density.stderr
    profile = [row[f"density_profile_{x}"] for x in range(20)]
    np.testing.assert_array_equal(profile, want.density_profile.value)
    assert row["density_profile_19_stderr"] == want.density_profile.stderr[19]
    assert "density_profile_20" not in first and np.isfinite(row["drift_current"])


def test_alpha_beta_and_copy_are_part_of_the_key():
    base = Point("open", 1, 0.25, 0.0, OPTS)
    keys = {
        base.key,
        Point("open", 1, 0.25, 0.0, {**OPTS, "alpha": 0.31}).key,
        Point("open", 1, 0.25, 0.0, {**OPTS, "beta": 0.71}).key,
        Point("open", 1, 0.25, 0.0, {**OPTS, "copy": 1}).key,
    }
    assert len(keys) == 4
    # The copy index only makes runs independent: the same simulation otherwise.
    a = evaluate_point(Point("open", 1, 0.25, 0.0, {**OPTS, "copy": 1}), 5)
    assert a["current"] == evaluate_point(base, 5)["current"]


def test_exact_and_limit_rows():
    row = evaluate_point(Point("open-exact", 1, 0.25, 0.0, {"alpha": 0.9, "beta": 0.9,
                                                            "length": 8}), 0)  # fmt: skip
    want = open_road_exact(1, 0.25, alpha=0.9, beta=0.9, length=8)
    assert row["current"] == want.current and "current_stderr" not in row
    assert row["density_profile_7"] == want.density_profile[7]
    lim = evaluate_point(Point("open-limit", 1, 0.25, 0.0, {"alpha": 0.3, "beta": 0.6}), 0)
    want = open_vmax1_limit(0.25, 0.3, 0.6)
    assert lim == {"current": want.current, "bulk_density": want.bulk_density,
                   "phase": "low-density", "critical_rate": 0.5}  # fmt: skip


@pytest.mark.parametrize(
    ("point", "match"),
    [
        (Point("open-limit", 2, 0.25, 0.0, {"alpha": 0.3, "beta": 0.6}), "vmax"),
        (Point("open-limit", 1, 0.25, 0.0, {"alpha": 0.3}), "beta"),
    ],
)
def test_bad_open_points_are_refused(point, match):
    with pytest.raises(ParameterError, match=match):
        evaluate_point(point, 0)


def test_an_option_an_open_road_does_not_take_is_refused_with_the_point():
    with pytest.raises(ParameterError, match=r"open point option .* got \['cars'\]"):
        Point("open", 1, 0.25, 0.0, {**OPTS, "cars": 3})


def test_the_report_plans_the_open_sweeps_together():
    names = [s.name for s in sweep_plan("tiny")]
    first = names.index("open_vmax1")
    assert names[first : first + 3] == ["open_vmax1", "open_vmax5", "open_profile"]
    v1 = sweep_plan("tiny")[first].points
    kinds = {pt.kind for pt in v1}
    assert kinds == {"open", "open-exact", "open-limit"}
    # No simulated point sits on the vmax=1 boundaries alpha_c = beta_c = 1/2 (p = 1/4).
    assert all(0.5 not in (pt.option("alpha"), pt.option("beta")) for pt in v1)
