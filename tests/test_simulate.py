"""simulate(): exact results it must reproduce, reproducibility, drift check, bad input.

Monte Carlo comparisons state their seed and allow 4 standard errors; the standard errors
come from 16 independent replicas (15 degrees of freedom: |t| > 4 has probability of about
0.1 % per comparison; with 8 replicas the noisy error bar made that 0.5 %, and one seed in
fifteen failed somewhere).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nasch import ParameterError
from nasch.simulate import simulate

K = 4.0


def exact_vmax1(p: float, c: float) -> dict:
    """vmax = 1: flow Eq. (v1flow), gap distribution Eq. (gapdist), 2-cluster Eq. (2clustsol1).

    Checked here for consistency rather than trusted: P_n must sum to 1, the mean gap must be
    1/c - 1 (each car with its gap occupies n + 1 cells, Eq. (COMFdensity)), and
    1 - P_0 = P(1,0) / c (a car has a non-zero gap iff the cell ahead is empty).
    """
    q = 1 - p
    root = math.sqrt(1 - 4 * q * c * (1 - c))
    p10 = (1 - root) / (2 * q)
    p0 = (2 * q * c - 1 + root) / (2 * q * c)
    ratio = p * (1 - p0) / (p0 + p * (1 - p0))
    n = np.arange(1, 400)
    gaps = np.concatenate([[p0], p0 / p * ratio**n])
    assert gaps.sum() == pytest.approx(1, abs=1e-12)
    assert (np.arange(gaps.size) * gaps).sum() == pytest.approx(1 / c - 1, rel=1e-10)
    assert 1 - p0 == pytest.approx(p10 / c, rel=1e-12)
    pair = {"00": 1 - c - p10, "01": p10, "10": p10, "11": c - p10}
    single = {"0": 1 - c, "1": c}
    # The 2-cluster measure is a Markov chain along the ring: P(abc) = P(ab) P(bc) / P(b).
    triple = {
        f"{a}{b}{d}": pair[a + b] * pair[b + d] / single[b]
        for a in "01"
        for b in "01"
        for d in "01"
    }
    # Independent gaps (COMF is exact for vmax = 1): a compact jam of n cars has n - 1 zero
    # gaps, so C_n = (1 - P_0) P_0^(n - 1) (Eq. (COMFjamdist)).
    jams = (1 - p0) * p0 ** np.arange(12)
    return {"flow": 0.5 * (1 - root), "gaps": gaps, "cluster3": triple, "jams": jams}


@pytest.mark.parametrize(("p", "c"), [(0.25, 0.2), (0.5, 0.5), (0.75, 0.3)])
def test_vmax1_against_exact_solution(p, c):
    r = simulate(1, p, length=2000, density=c, steps=4000, warmup=4000, replicas=16, seed=11)
    exact = exact_vmax1(p, c)
    assert abs(r.flow.deviation(exact["flow"])) < K
    assert abs(r.local_flow.deviation(exact["flow"])) < K
    head = r.headway_distribution[:12]
    assert np.all(np.abs(head.deviation(exact["gaps"][:12])) < K)
    for key, est in r.cluster3_occupation.items():
        assert abs(est.deviation(exact["cluster3"][key])) < K, key
    seen = exact["jams"] > 1e-4  # rarer jam sizes may not occur at all in this run
    assert np.all(np.abs(r.jam_sizes[:12][seen].deviation(exact["jams"][seen])) < K)
    assert not r.warnings


@pytest.mark.parametrize("vmax", [1, 2, 5])
@pytest.mark.parametrize("c", [0.1, 0.25, 0.5, 0.8])
def test_p0_homogeneous_is_exact(vmax, c):
    r = simulate(vmax, 0.0, length=200, density=c, steps=200, warmup=400, replicas=2, seed=1,
                 init="homogeneous")  # fmt: skip
    assert r.flow.value == pytest.approx(min(vmax * c, 1 - c), abs=1e-15)
    assert r.flow.stderr == 0.0


def test_p1_stationary_pattern():
    # Density 1/3, every car v = 1 with gap 2: R1 gives 2, R2 keeps 2, R3 (p = 1) gives 1.
    r = simulate(2, 1.0, init="..1..1..1", steps=50, warmup=0, replicas=2, seed=3)
    assert r.flow.value == pytest.approx(1 / 3, abs=1e-15)
    # The string "..1..1..1.." has 11 cells: every car keeps v = 1, so the flow
    # is its density 3/11 (the value 1/3 is that of the periodic pattern "..1").
    r = simulate(2, 1.0, init="..1..1..1..", steps=50, warmup=0, replicas=2, seed=3)
    assert r.mean_velocity.value == 1.0 and r.flow.value == pytest.approx(3 / 11)
    assert r.params.length == 11 and r.params.cars == 3


def test_p1_dense_ring_stops():
    # At p = 1 a stopped car never restarts, and above c = 1/3 some car must stop.
    r = simulate(2, 1.0, length=300, density=0.4, steps=100, warmup=2000, replicas=2, seed=2,
                 init="random-velocities")  # fmt: skip
    assert r.flow.value == 0.0


def test_same_json_for_one_and_two_threads():
    kw = dict(length=500, density=0.3, steps=2000, warmup=500, replicas=4, seed=9)
    one = simulate(3, 0.4, threads=1, observables=["headway", "jams", "correlation"], **kw)
    two = simulate(3, 0.4, threads=2, observables=["headway", "jams", "correlation"], **kw)
    assert json.dumps(one.to_json()) == json.dumps(two.to_json())
    assert np.array_equal(one.final_positions, two.final_positions)


def test_seed_none_reports_a_reproducible_seed():
    a = simulate(2, 0.5, length=100, density=0.3, steps=200, warmup=10)
    b = simulate(2, 0.5, length=100, density=0.3, steps=200, warmup=10, seed=a.seed)
    assert a.flow == b.flow


def test_orderings_share_the_dynamics():
    kw = dict(length=300, density=0.3, steps=1000, warmup=300, seed=4)
    a = simulate(2, 0.5, ordering="R1234", **kw)
    b = simulate(2, 0.5, ordering="R2-R3-R4-R1", **kw)
    assert a.flow == b.flow and np.array_equal(a.g.value, b.g.value)
    assert b.ordering == "R2341" and b.velocity_distribution.value[0] == 0.0
    assert b.velocity_distribution.value.sum() == pytest.approx(1.0)


def test_drift_warning_when_not_relaxed():
    # A megajam dissolves for thousands of steps: without warm-up the flow drifts.
    r = simulate(2, 0.5, length=4000, density=0.3, steps=1000, warmup=0, seed=1, init="megajam")
    assert abs(r.drift["flow"]) > 4 and "not relaxed" in r.warnings[0]


def test_single_replica_uses_blocks():
    r = simulate(2, 0.5, length=500, density=0.3, steps=4000, warmup=1000, replicas=1, seed=5)
    assert r.blocks == 10 and np.isfinite(r.flow.stderr) and r.flow.stderr > 0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vmax": 0}, "vmax"),
        ({"p": 1.5}, "p"),
        ({"p": math.nan}, "p"),
        ({"cars": 101, "density": None}, "cars"),
        ({"length": 0}, "length"),
        ({"steps": -1}, "steps"),
        ({"warmup": -5}, "warmup"),
        ({"replicas": 0}, "replicas"),
        ({"observables": ["flow", "speed"]}, "observables"),
        ({"ordering": "R4321"}, "ordering"),
        ({"init": "..1..x.."}, "configuration"),
        ({"init": "..3.."}, "configuration"),
        ({"init": "sideways"}, "^init must be one of random"),
        ({"seed": -1}, "seed"),
        ({"cluster_size": 6}, "cluster_size"),
        ({"density": 1.5}, "density"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    base = dict(vmax=2, p=0.5, length=100, density=0.2, steps=10, warmup=0)
    base.update(kwargs)
    vmax, p = base.pop("vmax"), base.pop("p")
    with pytest.raises(ParameterError, match=name):
        simulate(vmax, p, **base)


def test_bad_configuration_message_points_at_the_character():
    with pytest.raises(ParameterError, match=r"'x' at position 5"):
        simulate(2, 0.5, init="..1..x..", steps=1)


@pytest.mark.slow
@pytest.mark.parametrize(("vmax", "p", "c"), [(5, 0.01, 1 / 6), (2, 0.75, 0.15), (5, 0.25, 0.1)])
def test_default_warmup_is_long_enough_for_its_error_bar(vmax, p, c):
    # Near the flow maximum and at p near 0 or 1, where the issue reports a bias of a few
    # 1e-4 after 1e4 steps at length 2e4: the default warm-up (4e4 steps here) agrees with a
    # ten times longer one within 4 combined standard errors (seeds 1 and 2, 8 replicas).
    kw = dict(length=20000, density=c, steps=20000, replicas=8)
    short = simulate(vmax, p, seed=1, **kw)
    long = simulate(vmax, p, seed=2, warmup=10 * short.warmup, **kw)
    assert short.warmup == 40000
    diff = short.flow.value - long.flow.value
    assert abs(diff) < K * math.hypot(short.flow.stderr, long.flow.stderr)
    assert not short.warnings and not long.warnings


def _vmax1_markov(p: float, c: float) -> float:
    """Second eigenvalue of the exact vmax = 1 occupation chain along the ring.

    The 2-cluster measure Eq. (2clustsol1) is a Markov chain with P(1|0) = P(1,0) / (1 - c)
    and P(0|1) = P(1,0) / c, so <n_j n_{j+r}> - c^2 = c (1 - c) mu^r with
    mu = 1 - P(1|0) - P(0|1) and xi = -1 / ln|mu|; the same as the transfer-matrix result of
    Sec. 4.3 at z = 1, written without the fugacity.
    """
    q = 1 - p
    p10 = (1 - math.sqrt(1 - 4 * q * c * (1 - c))) / (2 * q)
    return 1 - p10 / (c * (1 - c))


@pytest.mark.parametrize(("p", "c"), [(0.5, 0.5), (0.75, 0.2)])
def test_vmax1_density_correlation(p, c):
    length = 2000
    mu = _vmax1_markov(p, c)
    r = np.arange(6)
    # Fixed car number: sum_r C(r) = 0 on the ring, which lowers C(r) by S(0)/L to first
    # order, S(0) = c (1 - c) (1 + mu) / (1 - mu) (the r-sum of the infinite-ring C).
    exact = c * (1 - c) * (mu**r - (1 + mu) / (1 - mu) / length)
    res = simulate(1, p, length=length, density=c, steps=8000, warmup=8000, replicas=16,
                   seed=11, observables=["correlation"], correlation_range=5)  # fmt: skip
    assert res.correlation.value[0] == pytest.approx(c - c * c)
    assert np.all(np.abs(res.correlation[1:].deviation(exact[1:])) < K)


@pytest.mark.parametrize(("p", "c"), [(0.5, 0.5), (0.1, 0.5)])
def test_vmax1_correlation_length(p, c):
    xi = -1 / math.log(abs(_vmax1_markov(p, c)))
    res = simulate(1, p, length=2000, density=c, steps=8000, warmup=8000, replicas=16,
                   seed=11, observables=["correlation"], correlation_range=20)  # fmt: skip
    assert abs(res.correlation_length.deviation(xi)) < K


def test_spacetime_keeps_velocities_above_127():
    """A ring of at most 128 cells was returned as int8 whatever its start: random velocities
    up to vmax = 200 in row 0 (warmup 0) wrapped to negative numbers."""
    from nasch.simulate import spacetime

    out = spacetime(200, 0.5, length=100, cars=10, init="random-velocities", steps=2, seed=3)
    assert out.dtype == np.int32 and out.min() == -1 and out[0].max() > 127
    assert np.count_nonzero(out[0] >= 0) == 10
    # After a step no velocity exceeds a gap (< 100): int8 for every other start.
    assert spacetime(200, 0.5, length=100, cars=10, steps=2, seed=3).dtype == np.int8
