"""The vmax=1 finite-ring closed form against the enumeration and the infinite system."""

import math
from fractions import Fraction

import numpy as np
import pytest

from nasch import ParameterError
from nasch.exact import exact_stationary
from nasch.exact._space import decode
from nasch.exact.enumerate import _orbit_sizes
from nasch.exact.ring_vmax1 import (
    finite_size_deviation,
    flow_infinite,
    ring_vmax1,
    stationary_weight,
)


@pytest.mark.parametrize("p", [0.1, 0.5, 0.8])
@pytest.mark.parametrize(("length", "cars"), [(5, 2), (8, 3), (9, 5), (10, 4)])
def test_product_measure_is_the_enumerated_stationary_state(p, length, cars):
    r = exact_stationary(1, p, length=length, cars=cars, return_distribution=True)
    rows, pi = r.extra["rows"], r.extra["pi"]
    d, v = decode(rows, 1)
    # pi is the weight of a whole translation orbit; compare configuration by configuration.
    per_config = pi / _orbit_sizes(rows, length)
    weight = np.array([stationary_weight(a, b, p) for a, b in zip(d, v, strict=True)])
    weight /= weight @ _orbit_sizes(rows, length)
    np.testing.assert_allclose(per_config, weight, rtol=0, atol=1e-13)


def test_closed_form_equals_enumeration_on_every_small_ring():
    worst = 0.0
    for p in (0.05, 0.3, 0.5, 0.9):
        for length in range(1, 12):
            for cars in range(1, length + 1):
                e = exact_stationary(1, p, length=length, cars=cars)
                c = ring_vmax1(p, length=length, cars=cars)
                worst = max(
                    worst,
                    abs(e.flow - c.flow),
                    float(np.max(np.abs(e.g - np.array(c.g)))),
                    float(np.max(np.abs(e.headway_distribution - c.headway_distribution))),
                )
    assert worst <= 1e-12


def test_fractions_by_hand():
    # L=4, N=2: gap pairs (0,2), (2,0), (1,1) with weights p, p, 1; flow q E[#gaps>0] / L.
    r = ring_vmax1(Fraction(1, 2), length=4, cars=2, fraction=True)
    assert r.flow == Fraction(3, 16)
    assert r.headway_distribution == [Fraction(1, 4), Fraction(1, 2), Fraction(1, 4)]
    assert r.g == [Fraction(5, 8), Fraction(3, 8)]
    # With fraction=True a float p means the decimal it prints as.
    exact = ring_vmax1(0.3, length=30, cars=11, fraction=True)
    approx = ring_vmax1(0.3, length=30, cars=11)
    assert exact.params.p == 0.3 and abs(float(exact.flow) - approx.flow) < 1e-15
    assert sum(exact.headway_distribution) == 1
    assert r.to_json()["flow"] == "3/16"


def test_converges_to_the_infinite_ring():
    p, c = 0.5, 0.5
    lengths = [100, 200, 400, 800, 1600, 3200]
    dev = finite_size_deviation(p, c, lengths)
    # f(L) - f(inf) falls like 1/L: the ratio of successive deviations tends to 1/2.
    assert np.all(dev > 0) and dev[-1] < 1e-4
    np.testing.assert_allclose(dev[1:] / dev[:-1], 0.5, atol=0.01)
    # Eq. (gapdist) is the limit of the headway distribution.
    q = 1 - p
    big = ring_vmax1(p, length=4000, cars=1000)
    cc = 0.25
    p0 = (2 * q * cc - 1 + math.sqrt(1 - 4 * q * cc * (1 - cc))) / (2 * q * cc)
    x = p * (1 - p0) / (p0 + p * (1 - p0))
    geometric = np.array([p0] + [p0 / p * x**n for n in range(1, 40)])
    np.testing.assert_allclose(big.headway_distribution[:40], geometric, rtol=0, atol=2e-4)
    assert abs(big.flow - flow_infinite(p, cc)) < 1e-4


def test_large_ring():
    # Its speed is measured in benchmarks/, not asserted here.
    r = ring_vmax1(0.25, length=10_000, cars=3_000)
    assert abs(r.flow - flow_infinite(0.25, 0.3)) < 1e-4
    assert len(r.headway_distribution) == 7001


def test_bad_input():
    with pytest.raises(ParameterError, match=r"p must be in \(0, 1\).*depends on the start"):
        ring_vmax1(0.0, length=10, cars=3)
    with pytest.raises(ParameterError, match=r"p must be in \(0, 1\)"):
        ring_vmax1(1, length=10, cars=3)
    with pytest.raises(ParameterError, match=r"cars must be an integer in \[0, 10\]"):
        ring_vmax1(0.5, length=10, cars=11)


@pytest.mark.parametrize(
    "p", [Fraction(1, 2), Fraction(3, 10), Fraction(7, 100), Fraction(93, 100)]
)
@pytest.mark.parametrize(("length", "cars"), [(300, 250), (1000, 20), (2000, 1000), (40, 39)])
def test_float_path_equals_exact_rationals(p, length, cars):
    exact = ring_vmax1(p, length=length, cars=cars, fraction=True)
    approx = ring_vmax1(float(p), length=length, cars=cars)
    assert abs(approx.flow - float(exact.flow)) < 1e-15
    ref = np.array([float(x) for x in exact.headway_distribution])
    got = np.array(approx.headway_distribution)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15)
    big = ref > 1e-250
    np.testing.assert_allclose(got[big], ref[big], rtol=1e-11, atol=0)
