"""Rows of a sweep read every result type by the shared names of its quantities."""

from __future__ import annotations

import numpy as np
import pytest

from nasch._results import CLUSTER3_KEYS, QUANTITIES, StationaryResult
from nasch.exact import exact_stationary
from nasch.simulate import simulate
from nasch.sweeps import flatten_result
from nasch.theory import comf


def _stems(row: dict) -> set[str]:
    """The quantity column stems of a row (``headway_3_stderr`` -> ``headway``)."""
    stems = set()
    for col in row:
        col = col.removesuffix("_stderr")
        head, _, tail = col.rpartition("_")
        stems.add(head if tail.isdigit() or tail in CLUSTER3_KEYS else col)
    return stems


@pytest.fixture(scope="module")
def results() -> dict[str, StationaryResult]:
    return {
        "simulation": simulate(2, 0.5, length=90, cars=30, steps=200, warmup=50, replicas=2),
        "theory": comf(2, 0.5, 1 / 3),
        "exact": exact_stationary(2, 0.5, length=9, cars=3),
    }


def test_every_result_type_flattens_to_the_same_quantity_columns(results):
    shared = {"flow", "mean_velocity", "g", "velocity", "headway", "jam_size", "cluster3"}
    for name, result in results.items():
        assert isinstance(result, StationaryResult), name
        assert shared <= _stems(flatten_result(result)), name


def test_a_row_holds_the_values_of_the_result(results):
    for name, result in results.items():
        row = flatten_result(result)
        for q in QUANTITIES:
            field = result.quantity(q.name)
            if field is None:
                continue
            value = getattr(field, "value", field)
            if q.kind == "scalar":
                assert row[q.column] == pytest.approx(float(value), nan_ok=True), (name, q)
            elif q.kind == "array":
                first = np.ravel(value)[0]
                assert row[f"{q.column}_{q.first}"] == pytest.approx(first, nan_ok=True)
            else:
                assert list(field) == list(CLUSTER3_KEYS), name
                for key, entry in field.items():
                    assert row[f"cluster3_{key}"] == getattr(entry, "value", entry)
        if name == "simulation":
            assert row["flow_stderr"] == result.flow.stderr
        else:
            assert not any(c.endswith("_stderr") for c in row), name


def test_unknown_quantity_is_an_error(results):
    with pytest.raises(KeyError, match="shared quantity"):
        results["theory"].quantity("gap_distribution")
    assert results["theory"].quantity("correlation_length") is None
