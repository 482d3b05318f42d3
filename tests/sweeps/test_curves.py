"""Theory curves in sweeps: one warm-started method call per curve, one cached row per point.

The rows of a curve must be the rows of its points computed alone, bit for bit (a theory's
result at a density depends on that density alone, :mod:`nasch.theory._densities`), so a
resumed table, which solves only the missing points of a curve, is the fresh table; and a
curve the method cannot walk in one call falls back to solving its points one by one.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch import __version__
from nasch.sweeps import Point, PointCache, evaluate_point, grid, run_sweep, safe_evaluate
from nasch.sweeps._curves import group_curves
from nasch.theory import _densities

#: The column that a point computed again cannot reproduce: its compute time.
SOLVER = ["seconds"]
DENS = [0.1, 0.25, 0.4, 0.6, 0.8]


@pytest.fixture
def calls(monkeypatch):
    """Record the densities of every call of the paradisical mean field."""
    from nasch.theory import _paradisical

    seen: list = []
    method = _paradisical.paradisical_mean_field

    def counting(vmax, p, density, **kw):
        seen.append(np.atleast_1d(density).tolist())
        return method(vmax, p, density, **kw)

    monkeypatch.setattr(_paradisical, "paradisical_mean_field", counting)
    return seen


def test_theory_points_of_one_curve_form_one_task():
    pts = (
        grid("pmf", 2, [0.1, 0.5], DENS[:2])
        + grid("cluster", 2, 0.5, DENS[:2], n=2)
        + grid("cluster", 2, 0.5, DENS[:2], n=3)
        + grid("simulate", 2, 0.5, DENS[:2], length=50)
        + grid("noisy", 2, 0.5, DENS[:2])
    )
    tasks = group_curves(pts)
    assert [len(t) for t in tasks] == [2, 2, 2, 2, 1, 1, 1, 1]
    assert {pt.option("n") for pt in tasks[3]} == {3}
    assert [pt for t in tasks for pt in t] == pts


def test_a_curve_is_one_call_and_gives_the_rows_of_its_points_alone(calls):
    pts = grid("pmf", 2, 0.5, DENS[::-1])
    table = run_sweep(pts, client="serial", progress=False)
    assert calls == [sorted(DENS)]
    alone = pd.DataFrame([evaluate_point(pt, 0) for pt in pts])
    got = table[alone.columns].drop(columns=SOLVER, errors="ignore")
    want = alone.drop(columns=SOLVER, errors="ignore")
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    assert list(table["density"]) == DENS[::-1]  # the table keeps the points' order


@pytest.mark.parametrize(
    "points",
    [
        grid("cluster", 2, 0.1, DENS, n=2, ordering="R2341"),
        grid("comf", 2, 0.5, DENS),
        grid("exact", 1, 0.25, DENS),
    ],
    ids=["cluster2", "comf", "exact"],
)
def test_curve_rows_equal_single_point_rows(points):
    table = run_sweep(points, client="serial", progress=False)
    for pt, (_, row) in zip(points, table.iterrows(), strict=True):
        alone = evaluate_point(pt, 0)
        for col, value in alone.items():
            if col not in SOLVER:
                assert row[col] == value, (pt, col)  # iterations and residual too


def test_resume_solves_only_the_missing_points_of_a_curve(calls, tmp_path):
    pts = grid("pmf", 2, 0.5, DENS)
    run_sweep(pts[1:3], client="serial", cache_dir=tmp_path, progress=False)
    calls.clear()
    table = run_sweep(pts, client="serial", cache_dir=tmp_path, progress=False)
    assert calls == [[DENS[0], *DENS[3:]]]
    assert table.attrs["sweep"]["cached"] == 2 and table.attrs["sweep"]["computed"] == 3
    # Seeds and keys are those of the points, as before curves were solved together.
    assert list(table["key"]) == [pt.key for pt in pts]
    assert len(list(tmp_path.glob("*.json"))) == len(pts)


def test_a_curve_the_method_cannot_walk_falls_back_to_single_points(monkeypatch):
    from nasch.params import ParameterError
    from nasch.theory import _paradisical

    method = _paradisical.paradisical_mean_field

    def fussy(vmax, p, density, **kw):
        if np.ndim(density):
            raise ParameterError("no lists today")
        if density == DENS[2]:
            raise ParameterError("not this density")
        return method(vmax, p, density, **kw)

    monkeypatch.setattr(_paradisical, "paradisical_mean_field", fussy)
    table = run_sweep(grid("pmf", 2, 0.5, DENS), func=safe_evaluate, client="serial",
                      progress=False)  # fmt: skip
    errors = table["error"].notna().tolist()
    assert errors == [False, False, True, False, False]
    assert table["flow"].notna().sum() == 4


def test_single_point_seconds_are_its_own_and_curve_seconds_are_shared():
    table = run_sweep(grid("pmf", 2, 0.5, DENS), client="serial", progress=False)
    assert table["seconds"].nunique() == 1 and table["seconds"].iloc[0] > 0


def test_custom_point_function_sees_every_point_of_a_curve():
    """A point function that is no theory is still called once per point, with its seed."""
    seen = []

    def record(point: Point, seed: int) -> dict:
        seen.append((point.density, seed))
        return {"flow": point.density}

    table = run_sweep(grid("mf", 1, 0.5, DENS), func=record, seed=4, client="serial",
                      progress=False)  # fmt: skip
    assert sorted(seen) == sorted(zip(DENS, table["seed"], strict=True))


@pytest.mark.parametrize(
    ("kind", "p", "options"),
    [("cluster", 0.95, {"n": 3}), ("comf", 0.25, {})],
    ids=["cluster3", "comf"],
)
def test_a_resumed_curve_is_bit_identical_to_a_fresh_one(kind, p, options, tmp_path):
    """``nasch sweep --kind cluster --n 3 --vmax 2 --p 0.95 --density ...``, then every
    second cache file deleted and the sweep run again: the same table (it was not: the
    missing points were solved from one another, 1e-10 off)."""
    pts = grid(kind, 2, p, [round(0.06 * k, 10) for k in range(1, 17)], **options)
    fresh = run_sweep(pts, client="serial", cache_dir=tmp_path / "fresh", progress=False)
    cache = PointCache(tmp_path / "resumed", __version__)
    run_sweep(pts, client="serial", cache_dir=cache.directory, progress=False)
    for pt in pts[1::2]:
        cache.path(pt, 0).unlink()
    _densities._kept_rungs.cache_clear()  # as in a new process
    resumed = run_sweep(pts, client="serial", cache_dir=cache.directory, progress=False)
    assert resumed.attrs["sweep"]["computed"] == len(pts[1::2])
    pd.testing.assert_frame_equal(
        resumed.drop(columns=SOLVER), fresh.drop(columns=SOLVER), check_exact=True
    )
