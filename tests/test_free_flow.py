"""The free-flow start and the lifetime of the free-flow state (VDR metastability)."""

from __future__ import annotations

import numpy as np
import pytest

from nasch import ParameterError, Params
from nasch.lattice import gaps, initial_configuration
from nasch.lifetime import free_flow_lifetime, lifetime_estimate
from nasch.simulate import simulate

VDR = [0.5] + [0.01] * 5


@pytest.mark.parametrize(("length", "cars", "vmax"), [(50, 7, 5), (50, 17, 3), (30, 30, 2),
                                                       (10, 1, 4), (40, 0, 2)])  # fmt: skip
def test_free_flow_start_is_evenly_spaced_at_velocity_min_vmax_gap(length, cars, vmax):
    params = Params(vmax=vmax, p=0.5, length=length, cars=cars)
    pos, vel = initial_configuration(params, "free-flow", np.random.default_rng(1))
    assert pos.size == cars and np.all(np.diff(pos) > 0)
    if cars:
        d = gaps(pos, length)
        assert np.ptp(d) <= 1
        assert vel.tolist() == np.minimum(d, vmax).tolist()
    homogeneous, _ = initial_configuration(params, "homogeneous", np.random.default_rng(1))
    assert pos.tolist() == homogeneous.tolist()


def test_free_flow_start_is_stationary_without_noise():
    # p = 0, c < 1/(vmax + 1): every car keeps vmax from the first step (flow vmax c exactly);
    # the same cells at velocity 0 (homogeneous) need steps to start.
    ff = simulate(5, 0.0, length=600, cars=60, steps=50, warmup=0, replicas=2, seed=1,
                  init="free-flow", observables=["flow"])  # fmt: skip
    assert ff.flow.value == pytest.approx(5 * 60 / 600, abs=0)
    hom = simulate(5, 0.0, length=600, cars=60, steps=50, warmup=0, replicas=2, seed=1,
                   init="homogeneous", observables=["flow"])  # fmt: skip
    assert hom.flow.value < ff.flow.value


def test_evenly_spaced_start_at_rest_jams_under_vdr_but_free_flow_does_not():
    # c = 0.14 < 1/6: the free-flow start lives far longer than the run at p = 0.01; an evenly
    # spaced start at rest has stopped cars that start at random times (p0 = 0.5) and jam.
    kw = dict(length=500, density=0.14, steps=3000, replicas=4, seed=2)
    ff = free_flow_lifetime(5, VDR, **kw)
    assert ff.censored.all()
    hom = free_flow_lifetime(5, VDR, init="homogeneous", **kw)
    assert hom.times.tolist() == [0, 0, 0, 0]
    free = simulate(5, VDR, warmup=1000, init="free-flow", observables=["flow"], **kw)
    rest = simulate(5, VDR, warmup=1000, init="homogeneous", observables=["flow"], **kw)
    assert free.flow.value - rest.flow.value > 0.1


def test_lifetime_is_reproducible_and_finite_above_the_free_flow_limit():
    # c = 0.25 > 1/6: gaps below vmax, a car stops within a few hundred steps (measured
    # 17..72 at seed 1 on 1000 cells).
    kw = dict(length=400, density=0.25, steps=5000, replicas=6, seed=5)
    a, b = free_flow_lifetime(5, VDR, **kw), free_flow_lifetime(5, VDR, threads=1, **kw)
    assert a.times.tolist() == b.times.tolist()
    assert not a.censored.any() and np.all(a.times >= 1) and a.mean.value < 1000
    assert a.mean.value == pytest.approx(a.times.mean())
    assert a.mean.stderr == pytest.approx(a.times.std(ddof=1) / np.sqrt(6))


def test_lifetime_of_a_start_with_stopped_cars_is_zero():
    r = free_flow_lifetime(2, 0.5, length=20, cars=10, steps=10, replicas=2, seed=0,
                           init="megajam")  # fmt: skip
    assert r.times.tolist() == [0, 0] and not r.censored.any()


def test_estimator_without_censoring_is_the_mean_over_replicas():
    est = lifetime_estimate([4, 8, 6, 2], [False] * 4, horizon=10)
    assert est["mean"].value == 5.0
    assert est["mean"].stderr == pytest.approx(np.std([4, 8, 6, 2], ddof=1) / 2)
    assert est["median"] == 4.0  # survival 1/2 after t = 4
    assert est["censored_fraction"] == 0.0
    assert est["restricted_mean"] == pytest.approx(5.0)


def test_estimator_does_not_average_censored_replicas_as_events():
    # Two events (10, 30), two replicas alive at the end (100): counted as stopping at 100
    # they would give 60; the exponential MLE is total time / events = 240 / 2.
    est = lifetime_estimate([10, 30, 100, 100], [False, False, True, True], horizon=100)
    assert est["mean"].value == 120.0
    assert est["mean"].stderr == pytest.approx(120 / np.sqrt(2))
    assert est["censored_fraction"] == 0.5
    assert est["median"] == 30.0  # KM: 3/4 after 10, 1/2 after 30
    # Restricted mean: 10 * 1 + 20 * 3/4 + 70 * 1/2, a lower bound of the mean.
    assert est["restricted_mean"] == pytest.approx(60.0)


def test_estimator_with_most_or_all_censored():
    est = lifetime_estimate([5, 50, 50], [False, True, True], horizon=50)
    assert np.isnan(est["median"]) and est["mean"].value == 105.0
    none = lifetime_estimate([50, 50], [True, True], horizon=50)
    assert np.isnan(none["mean"].value) and none["restricted_mean"] == 50.0


def test_estimator_kaplan_meier_with_censoring_before_the_horizon():
    # Censored at 3 (leaves the risk set), events at 2 and 5: S = 2/3 after 2, 0 after 5.
    est = lifetime_estimate([2, 3, 5], [False, True, False], horizon=10)
    assert est["median"] == 5.0
    assert est["restricted_mean"] == pytest.approx(2 + 3 * 2 / 3)


def test_bad_lifetime_arguments_are_named():
    with pytest.raises(ParameterError, match="same length"):
        lifetime_estimate([1, 2], [False], horizon=5)
    with pytest.raises(ParameterError, match=r"times must lie in \[0, horizon=5\]"):
        lifetime_estimate([6], [False], horizon=5)
    with pytest.raises(ParameterError, match="named initial condition"):
        free_flow_lifetime(2, 0.5, length=5, init="..1..")
    with pytest.raises(ParameterError, match="init must be one of"):
        free_flow_lifetime(2, 0.5, length=5, cars=1, init="jam")
