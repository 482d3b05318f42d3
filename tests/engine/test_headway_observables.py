"""The time headway and the distances between jams against a trajectory read in Python.

``spacetime`` and ``simulate`` with one replica and the same seed run the same ring (the same
streams of the same seed sequence), so row ``t + 1`` of the diagram is the configuration
after the measured step ``t``. From the rows alone, in plain Python: the steps at which a
car crossed the detector bond (cell ``length - 1`` to cell 0: a car in cell ``x < v`` moved
over it), their differences (time headways), and per row the distances between stopped cars
and between jams (maximal runs of stopped cars in adjacent cells).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nasch.simulate import simulate, spacetime

OBS = ["flow", "detector", "jams", "time_headway", "jam_spacing"]


def _trajectory_reference(rows: np.ndarray):
    """(time headways, stop-to-stop distances, jam spacings) of rows 1.. of a diagram."""
    length = rows.shape[1]
    crossings, stops, spacings = [], [], []
    for t, row in enumerate(rows[1:]):
        cars = [x for x in range(length) if row[x] >= 0]
        if any(x < row[x] for x in cars):
            crossings.append(t)
        stopped = [x for x in cars if row[x] == 0]
        for i, x in enumerate(stopped):
            ahead = stopped[(i + 1) % len(stopped)]
            d = (ahead - x) % length or length  # the only stopped car: once round the ring
            stops.append(d)
            if d >= 2:  # x is a jam's front car: the cell ahead holds no stopped car
                spacings.append(d)
    return np.diff(crossings), np.array(stops, int), np.array(spacings, int)


def _pair(vmax, p, length, cars, steps, warmup, seed):
    kw = dict(length=length, cars=cars, warmup=warmup, seed=seed, init="random")
    rows = spacetime(vmax, p, steps=steps + 1, **kw)
    r = simulate(vmax, p, steps=steps, replicas=1, blocks=1, sample_every=1, observables=OBS, **kw)
    return rows, r


def _check(rows, r):
    headways, stops, spacings = _trajectory_reference(rows)
    if headways.size:
        want = np.bincount(headways, minlength=len(r.time_headway.value) + 1)[1:]
        assert np.allclose(r.time_headway.value, want / headways.size)
        assert r.mean_time_headway.value == pytest.approx(headways.mean(), rel=1e-12)
    else:
        assert np.isnan(r.mean_time_headway.value)
    if stops.size:
        want = np.bincount(stops, minlength=len(r.jam_distances.value) + 1)[1:]
        assert np.allclose(r.jam_distances.value, want / stops.size)
    if spacings.size:
        want = np.bincount(spacings, minlength=len(r.jam_spacing.value) + 2)[2:]
        assert np.allclose(r.jam_spacing.value, want / spacings.size)
    else:
        assert np.isnan(r.jam_spacing.value).all()


@pytest.mark.parametrize(
    ("vmax", "p", "length", "cars"), [(1, 0.5, 40, 12), (5, 0.5, 80, 16), (2, 0.25, 30, 20)]
)
def test_counts_equal_the_trajectory(vmax, p, length, cars):
    rows, r = _pair(vmax, p, length, cars, steps=300, warmup=20, seed=11)
    assert r.time_headway.value.sum() == pytest.approx(1.0)  # some crossings happened
    assert r.jam_spacing.value.sum() == pytest.approx(1.0)
    _check(rows, r)


@settings(max_examples=25, deadline=None)
@given(
    vmax=st.integers(1, 5),
    p=st.sampled_from([0.0, 0.2, 0.5, 0.9]),
    length=st.integers(3, 40),
    fill=st.floats(0.05, 0.95),
    seed=st.integers(0, 2**16),
)
def test_counts_equal_the_trajectory_on_random_rings(vmax, p, length, fill, seed):
    cars = max(1, min(length - 1, round(fill * length)))
    rows, r = _pair(vmax, p, length, cars, steps=60, warmup=5, seed=seed)
    _check(rows, r)


def test_new_observables_are_opt_in():
    kw = dict(length=100, density=0.3, steps=200, warmup=50, seed=2)
    plain = simulate(2, 0.5, **kw).to_json()
    assert "mean_time_headway" not in plain and "jam_spacing" not in plain
    extra = simulate(2, 0.5, observables=OBS, **kw)
    out = extra.to_json()
    assert set(out) - set(plain) == {"mean_time_headway", "jam_spacing"}
    # The mean of the unclipped headways is the inverse local flow up to the run's ends.
    assert extra.mean_time_headway.value == pytest.approx(1 / extra.local_flow.value, rel=0.05)
    # jam_spacing implies the jams pass.
    only = simulate(2, 0.5, observables=["jam_spacing"], **kw)
    assert "jams" in only.observables and only.jam_sizes is not None
