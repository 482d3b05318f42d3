"""Invariants of the estimators: what every estimate must satisfy whatever the counts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from nasch.estimates import Estimate
from nasch.observables import correlation_length, drift, normalised, ratio, valid_mean

finite = st.floats(-1e6, 1e6, allow_nan=False)
#: (samples, bins) integer counts, as the kernel accumulates them.
counts = st.tuples(st.integers(1, 8), st.integers(1, 6)).flatmap(
    lambda shape: arrays(np.int64, shape, elements=st.integers(0, 50))
)
samples = st.integers(2, 12).flatmap(lambda n: arrays(np.float64, n, elements=finite))


@given(samples, finite, st.floats(0.01, 100))
def test_from_samples_is_the_mean_with_a_shift_free_scaled_error(x, shift, scale):
    est = Estimate.from_samples(x)
    assert est.value == pytest.approx(x.mean(), abs=1e-6)
    assert est.stderr >= 0.0
    moved = Estimate.from_samples(scale * x + shift)
    assert moved.value == pytest.approx(scale * est.value + shift, rel=1e-9, abs=1e-3)
    assert moved.stderr == pytest.approx(scale * est.stderr, rel=1e-6, abs=1e-3)


@given(finite)
def test_one_sample_has_no_error_bar(x):
    est = Estimate.from_samples(np.array([x]))
    assert est.value == x and np.isnan(est.stderr)
    assert est.to_json() == {"value": x, "stderr": None}


@given(counts)
def test_normalised_distributions_sum_to_one(c):
    est = normalised(c)
    ok = c.sum(axis=1) > 0
    value, stderr = np.asarray(est.value), np.asarray(est.stderr)
    if not ok.any():
        assert np.all(np.isnan(value))
        return
    assert value.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all((value >= 0) & (value <= 1))
    assert np.all(np.isnan(stderr) | (stderr >= 0))
    # Samples without a single event are left out, not counted as zeros.
    kept = normalised(c[ok])
    assert np.allclose(value, kept.value) and np.allclose(stderr, kept.stderr, equal_nan=True)


@given(counts, st.integers(1, 1000))
def test_ratio_does_not_depend_on_units(c, k):
    num, den = c[:, 0], c.sum(axis=1)
    a, b = ratio(num, den), ratio(k * num, k * den)
    assert a.value == pytest.approx(b.value, nan_ok=True)
    assert a.stderr == pytest.approx(b.stderr, nan_ok=True)
    if (den > 0).any():
        assert 0.0 <= a.value <= 1.0


@given(samples, st.floats(0.5, 50))
def test_ratio_with_a_fixed_denominator_is_the_scaled_mean(x, d):
    est = ratio(x, np.full(x.shape, d))
    plain = Estimate.from_samples(x / d)
    assert est.value == pytest.approx(plain.value, abs=1e-9)
    assert est.stderr == pytest.approx(plain.stderr, abs=1e-9)


@given(samples, st.lists(st.booleans(), min_size=12, max_size=12))
def test_valid_mean_leaves_out_nan_samples(x, drop):
    mask = np.array(drop[: x.size])
    y = np.where(mask, np.nan, x)
    est, rest = valid_mean(y), x[~mask]
    if rest.size == 0:
        assert np.isnan(est.value) and np.isnan(est.stderr)
    elif rest.size == 1:
        assert est.value == rest[0] and np.isnan(est.stderr)
    else:
        want = Estimate.from_samples(rest)
        assert est.value == pytest.approx(want.value, abs=1e-6)
        assert est.stderr == pytest.approx(want.stderr, rel=1e-9, abs=1e-6)


@given(finite, st.floats(0.0, 1e3), finite, st.floats(0.0, 1e3))
def test_drift_changes_sign_with_the_halves(v1, s1, v2, s2):
    a, b = Estimate(v1, s1), Estimate(v2, s2)
    forward, backward = drift(a, b), drift(b, a)
    if np.isnan(forward):
        assert np.isnan(backward)
    else:
        assert forward == -backward
        assert forward == 0.0 or np.sign(forward) == np.sign(v2 - v1)
    assert drift(a, a) == 0.0


@given(arrays(np.float64, 5, elements=finite), arrays(np.float64, 5, elements=st.floats(1e-3, 1e3)))
def test_deviation_and_indexing(value, stderr):
    est = Estimate(value, stderr)
    assert np.allclose(est.deviation(value), 0.0)
    assert np.allclose(est.deviation(value - stderr), 1.0)
    part = est[1:3]
    assert np.array_equal(part.value, value[1:3]) and np.array_equal(part.stderr, stderr[1:3])
    assert [e["value"] for e in est.to_json()] == value.tolist()


@given(st.integers(2, 6), st.floats(0.5, 8.0), st.floats(1e-3, 0.2), st.sampled_from([-1, 1]))
def test_correlation_length_of_identical_samples_is_the_exact_decay(k, xi, amplitude, sign):
    # Identical samples (deterministic replicas) have zero error bars: the fit is unweighted
    # and recovers the decay length, with no statistical error from the jackknife.
    r = np.arange(8)
    corr = sign * amplitude * np.exp(-r / xi)
    est = correlation_length(np.tile(corr, (k, 1)))
    assert est.value == pytest.approx(xi, rel=1e-9)
    # Up to rounding in the means of equal numbers.
    assert est.stderr < 1e-9 * xi if k >= 3 else np.isnan(est.stderr)


def test_correlation_length_of_noisy_samples_is_near_the_decay():
    rng = np.random.default_rng(3)
    r = np.arange(10)
    corr = 0.2 * np.exp(-r / 2.0) + rng.normal(0.0, 1e-4, size=(6, 10))
    est = correlation_length(corr)
    assert abs(est.value - 2.0) < 5 * est.stderr and est.stderr > 0.0
