"""simulate_open_road: against the exact enumeration, the long-road limit, exact corners."""

from __future__ import annotations

import numpy as np
import pytest

from nasch.exact.open_road import open_road_exact
from nasch.exact.open_vmax1 import open_vmax1_limit
from nasch.open_road import simulate_open_road
from nasch.params import ParameterError

K = 4  # standard errors; every seed below is fixed


@pytest.mark.parametrize(
    ("vmax", "p", "alpha", "beta", "length", "seed"),
    [(1, 0.25, 0.6, 0.4, 8, 11), (1, 0.5, 0.3, 0.8, 7, 12), (2, 0.25, 0.7, 0.5, 5, 13)],
)
def test_short_road_matches_the_enumeration(vmax, p, alpha, beta, length, seed):
    exact = open_road_exact(vmax, p, alpha=alpha, beta=beta, length=length)
    r = simulate_open_road(
        vmax, p, alpha=alpha, beta=beta, length=length, steps=40000, warmup=2000,
        replicas=8, seed=seed, sample_every=1,
    )  # fmt: skip
    assert abs(r.current.deviation(exact.current)) < K
    assert abs(r.entry_current.deviation(exact.current)) < K
    assert abs(r.bulk_density.deviation(exact.bulk_density)) < K
    assert np.all(np.abs(r.density_profile.deviation(exact.density_profile)) < K)
    assert np.all(np.abs(r.velocity_profile.deviation(exact.velocity_profile)) < K)
    assert r.current.stderr < 2e-3  # the test has power: errors of 10^-3


@pytest.mark.parametrize(
    ("vmax", "law", "alpha", "beta", "length", "seed"),
    [
        (1, (0.7, 0.2), 0.6, 0.7, 6, 21),  # VDR at vmax = 1
        (2, (0.6, 0.2, 0.2), 0.6, 0.5, 5, 22),  # VDR
        (2, (0.3, 0.3, 0.0), 0.8, 0.6, 5, 23),  # cruise control
    ],
)
def test_short_road_with_a_braking_law_matches_the_enumeration(
    vmax, law, alpha, beta, length, seed
):
    exact = open_road_exact(vmax, law, alpha=alpha, beta=beta, length=length)
    nasch = open_road_exact(vmax, law[1], alpha=alpha, beta=beta, length=length)
    r = simulate_open_road(
        vmax, law, alpha=alpha, beta=beta, length=length, steps=40000, warmup=2000,
        replicas=8, seed=seed, sample_every=1,
    )  # fmt: skip
    assert r.to_json()["p"] == list(law)
    assert abs(r.current.deviation(exact.current)) < K
    assert abs(r.bulk_density.deviation(exact.bulk_density)) < K
    assert np.all(np.abs(r.density_profile.deviation(exact.density_profile)) < K)
    assert np.all(np.abs(r.velocity_profile.deviation(exact.velocity_profile)) < K)
    assert r.current.stderr < 2e-3
    # The law matters here: the NaSch road of the other p is many errors away.
    assert abs(r.current.deviation(nasch.current)) > 10


def test_a_constant_law_runs_bit_identical_to_its_number():
    kw = dict(alpha=0.6, beta=0.4, length=30, steps=3000, warmup=500, replicas=2, seed=9)
    a = simulate_open_road(3, 0.25, **kw).to_json()
    b = simulate_open_road(3, [0.25] * 4, **kw).to_json()
    assert a == b and b["p"] == 0.25


@pytest.mark.parametrize(
    ("alpha", "beta", "phase"),
    [(0.3, 0.7, "low-density"), (0.7, 0.3, "high-density"), (0.9, 0.9, "maximal-current")],
)
def test_long_road_current_is_the_thermodynamic_limit(alpha, beta, phase):
    p, length = 0.25, 200
    limit = open_vmax1_limit(p, alpha, beta)
    assert limit.phase == phase
    r = simulate_open_road(1, p, alpha=alpha, beta=beta, length=length, steps=20000,
                           replicas=8, seed=21)  # fmt: skip
    assert not r.warnings
    expected = limit.current
    if phase == "maximal-current":
        # The current of a finite road exceeds the limit by b / L: b = 0.285 from the
        # enumeration of roads of 8..16 cells (docs/exact.md), 1.4e-3 here, 6 errors.
        expected += 0.285 / length
    else:
        assert abs(r.bulk_density.deviation(limit.bulk_density)) < K
    assert abs(r.current.deviation(expected)) < K


def test_deterministic_corners_are_exact():
    r = simulate_open_road(1, 0.0, alpha=1.0, beta=1.0, length=10, steps=1000, warmup=50,
                           replicas=2, seed=1, sample_every=1)  # fmt: skip
    assert r.current.value == 0.5 and r.current.stderr == 0.0
    assert np.all(r.density_profile.value == 0.5)
    for vmax, length in ((2, 6), (3, 7)):
        exact = open_road_exact(vmax, 0.0, alpha=1.0, beta=1.0, length=length)
        r = simulate_open_road(vmax, 0.0, alpha=1.0, beta=1.0, length=length, steps=1200,
                               warmup=60, replicas=2, seed=1, sample_every=1)  # fmt: skip
        # One periodic orbit: the time average over whole periods is the exact value.
        assert abs(r.current.value - exact.current) <= 2 / 1200
    closed = simulate_open_road(2, 0.3, alpha=0.0, beta=1.0, length=9, steps=100, seed=1)
    assert closed.current.value == 0.0 and np.all(closed.density_profile.value == 0.0)
    jammed = simulate_open_road(1, 0.3, alpha=0.5, beta=0.0, length=9, steps=100, seed=1)
    assert jammed.current.value == 0.0 and np.all(jammed.density_profile.value == 1.0)
    stuck = simulate_open_road(1, 1.0, alpha=0.5, beta=0.5, length=9, steps=100, seed=1)
    assert stuck.current.value == 0.0 and stuck.density_profile.value.tolist() == [1] + [0] * 8


def test_results_do_not_depend_on_threads():
    import numba

    kw = dict(alpha=0.6, beta=0.5, length=60, steps=500, warmup=100, replicas=3, seed=4)
    a = simulate_open_road(3, 0.25, threads=1, **kw).to_json()
    b = simulate_open_road(3, 0.25, threads=min(2, numba.config.NUMBA_NUM_THREADS), **kw)
    assert a == b.to_json()
    assert a["seed"] == 4 and len(a["density_profile"]) == 60


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        (dict(alpha=1.5), "alpha"),
        (dict(beta=-0.1), "beta"),
        (dict(alpha=float("nan")), "alpha"),
        (dict(length=3), "length"),
        (dict(p=2.0), "p"),
        (dict(steps=0), "steps"),
    ],
)
def test_bad_input_names_the_parameter(kw, name):
    args = dict(vmax=3, p=0.25, alpha=0.5, beta=0.5, length=10, steps=10, seed=1) | kw
    with pytest.raises(ParameterError, match=f"^{name}"):
        simulate_open_road(args.pop("vmax"), args.pop("p"), **args)
