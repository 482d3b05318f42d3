"""The Estimate type: mean and standard error of independent samples, JSON, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from nasch import ParameterError
from nasch.estimates import Estimate

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.lists(finite, min_size=2, max_size=30))
def test_from_samples_is_the_mean_and_the_standard_error_of_the_mean(xs):
    est = Estimate.from_samples(xs)
    n = len(xs)
    mean = sum(xs) / n
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    assert est.value == pytest.approx(mean, abs=1e-6)
    assert est.stderr == pytest.approx(math.sqrt(var / n), abs=1e-6)
    assert min(xs) - 1e-9 <= est.value <= max(xs) + 1e-9 and est.stderr >= 0
    # Shifting every sample shifts the value and leaves the error unchanged.
    moved = Estimate.from_samples([x + 10.0 for x in xs])
    assert moved.value == pytest.approx(est.value + 10.0, abs=1e-6)
    assert moved.stderr == pytest.approx(est.stderr, abs=1e-6)


def test_arrays_axis_single_sample_json_and_indexing():
    samples = np.arange(12.0).reshape(3, 4)
    est = Estimate.from_samples(samples, axis=0)
    assert est.value.tolist() == [4.0, 5.0, 6.0, 7.0]
    np.testing.assert_allclose(est.stderr, 4 / math.sqrt(3))
    assert Estimate.from_samples(samples, axis=-1).value.tolist() == [1.5, 5.5, 9.5]
    one = Estimate.from_samples([2.5])
    assert one.value == 2.5 and math.isnan(one.stderr)
    assert one.to_json() == {"value": 2.5, "stderr": None}
    assert est[1].value == 5.0 and est[1].stderr == pytest.approx(4 / math.sqrt(3))
    assert est.to_json()[0] == {"value": 4.0, "stderr": pytest.approx(4 / math.sqrt(3))}
    assert Estimate(1.0, 0.5).deviation(0.0) == 2.0


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: Estimate.from_samples([]), r"^samples must hold at least one sample along"),
        (lambda: Estimate.from_samples(np.zeros((3, 0)), axis=1), r"^samples must hold"),
        (lambda: Estimate.from_samples(["a", "b"]), r"^samples must be an array of numbers"),
        (lambda: Estimate.from_samples([1.0, 2.0], axis=1), r"^axis must be in \[-1, 0\]"),
        (lambda: Estimate.from_samples([1.0, 2.0], axis=0.0), r"^axis must be an integer"),
        (lambda: Estimate(np.zeros(3), np.zeros(2)), r"^value and stderr must have the same"),
        (lambda: Estimate(np.zeros(3), 0.0), r"^value and stderr must have the same shape"),
    ],
)
def test_bad_input(call, message):
    with pytest.raises(ParameterError, match=message):
        call()
