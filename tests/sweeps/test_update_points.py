"""Simulate points with ``update``: the option reaches ``simulate``; parallel points keep the
keys (and caches) they had before the option existed."""

from __future__ import annotations

import pytest

from nasch.params import ParameterError
from nasch.report import sweep_plan
from nasch.simulate import simulate
from nasch.sweeps import Point, evaluate_point

OPTS = {"length": 60, "steps": 300, "warmup": 100, "replicas": 2, "observables": ("flow",)}
#: The key of this parallel point, recorded before ``update`` was a sweep option.
PARALLEL_KEY = "812ca34ead91611c"


def test_random_sequential_point_is_the_random_sequential_simulation():
    pt = Point("simulate", 1, 0.5, 0.3, {**OPTS, "update": "random-sequential"})
    row = evaluate_point(pt, 777)
    want = simulate(1, 0.5, density=0.3, seed=777, update="random-sequential",
                    **{**OPTS, "observables": ["flow"]})  # fmt: skip
    assert row["flow"] == want.flow.value and row["flow_stderr"] == want.flow.stderr
    parallel = evaluate_point(Point("simulate", 1, 0.5, 0.3, OPTS), 777)
    assert parallel["flow"] != row["flow"]


def test_parallel_keys_do_not_change_and_the_update_is_part_of_the_key():
    parallel = Point("simulate", 1, 0.5, 0.3, OPTS)
    assert parallel.key == PARALLEL_KEY
    assert Point("simulate", 1, 0.5, 0.3, {**OPTS, "update": "random-sequential"}).key != (
        PARALLEL_KEY
    )
    # No point of the report spells out the default: parallel points have no update option.
    updates = {pt.option("update") for s in sweep_plan("quick") for pt in s.points}
    assert updates == {None, "random-sequential"}


def test_an_unknown_update_is_refused():
    with pytest.raises(ParameterError, match="update"):
        evaluate_point(Point("simulate", 1, 0.5, 0.3, {**OPTS, "update": "sequential"}), 0)
