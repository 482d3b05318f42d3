"""In-kernel measurements equal the same observables computed with NumPy from the state.

With ``steps=1``, one replica, one block and ``sample_every=1`` every estimate is the
observable of the single measured configuration, which is the final configuration.
"""

from __future__ import annotations

import numpy as np
import pytest

from nasch.simulate import simulate

ALL = ["flow", "detector", "headway", "jams", "correlation", "clusters"]


def _one(vmax, p, length, cars, ordering="R1234", seed=5, init="random-velocities"):
    return simulate(
        vmax, p, length=length, cars=cars, steps=1, warmup=7, replicas=1, blocks=1,
        seed=seed, init=init, ordering=ordering, observables=ALL, sample_every=1,
        correlation_range=min(6, length // 2), cluster_size=3,  # farther ones wrap around
    )  # fmt: skip


def _state(result):
    length = result.params.length
    x, v = result.final_positions[0], result.final_velocities[0]
    order = np.argsort(x)
    x, v = x[order], v[order]
    cells = np.full(length, -1)
    cells[x] = v
    gaps = (np.roll(x, -1) - x - 1) % length if x.size else x
    if x.size == 1:
        gaps = np.array([length - 1])
    return x, v, cells, gaps


def _runs(occ):
    """Lengths of the runs of 1s of a periodic 0/1 array."""
    if occ.all():
        return [occ.size]
    k = int(np.flatnonzero(occ == 0)[0])
    occ = np.roll(occ, -k)
    runs, run = [], 0
    for bit in [*occ.tolist(), 0]:
        if bit:
            run += 1
        elif run:
            runs.append(run)
            run = 0
    return runs


CASES = [(2, 0.5, 40, 13), (5, 0.25, 60, 30), (3, 0.3, 25, 1), (1, 0.5, 30, 15), (4, 0.6, 9, 8)]


@pytest.mark.parametrize(("vmax", "p", "length", "cars"), CASES)
@pytest.mark.parametrize("ordering", ["R1234", "R2341"])
def test_single_configuration(vmax, p, length, cars, ordering):
    r = _one(vmax, p, length, cars, ordering)
    x, v, cells, gaps = _state(r)
    occ = (cells >= 0).astype(int)
    c = cars / length
    assert r.flow.value == pytest.approx(v.sum() / length)
    assert np.allclose(r.g.value, np.bincount(v, minlength=vmax + 1) / cars)
    shown = np.minimum(v + 1, vmax) if ordering == "R2341" else v
    assert np.allclose(r.velocity_distribution.value, np.bincount(shown, minlength=vmax + 1) / cars)
    if ordering == "R2341":
        assert r.velocity_distribution.value[0] == 0.0
    ph = np.bincount(gaps, minlength=length - cars + 1) / cars
    assert np.allclose(r.headway_distribution.value, ph)
    for w in range(vmax + 1):
        sel = gaps[shown == w]
        if sel.size:
            want = np.bincount(sel, minlength=length - cars + 1) / sel.size
            assert np.allclose(r.headway_by_velocity.value[w], want)
        else:
            assert np.all(np.isnan(r.headway_by_velocity.value[w]))
    triples = [occ, np.roll(occ, -1), np.roll(occ, -2)]
    for key, est in r.cluster3_occupation.items():
        want = np.mean([all(t[j] == int(b) for t, b in zip(triples, key, strict=True))
                        for j in range(length)])  # fmt: skip
        assert est.value == pytest.approx(want), key
    runs = _runs(occ)
    assert np.allclose(r.jam_sizes.value, np.bincount(runs, minlength=cars + 1)[1:] / len(runs))
    stopped = x[v == 0]
    if stopped.size:
        d = (np.roll(stopped, -1) - stopped - 1) % length + 1
        want = np.bincount(d, minlength=length + 1)[1:] / d.size
        assert np.allclose(r.jam_distances.value, want)
    corr = [np.mean(occ * np.roll(occ, -k)) - c * c for k in range(min(6, length // 2) + 1)]
    assert np.allclose(r.correlation.value, corr)
    assert r.correlation.value[0] == pytest.approx(c - c * c)  # n_j^2 = n_j
    state = np.where(
        cells < 0, 0, np.minimum(cells + 1, vmax) if ordering == "R2341" else cells + 1
    )
    base = vmax + (1 if ordering == "R2341" else 2)
    codes = state * base**2 + np.roll(state, -1) * base + np.roll(state, -2)
    want = np.bincount(codes, minlength=base**3) / length
    assert np.allclose(np.ravel(r.clusters.value), want)
    probs = r.cluster_probabilities(1)
    assert probs["."].value == pytest.approx(1 - c)


def test_cluster_keys_read_like_configurations():
    r = _one(2, 0.5, 40, 13, "R1234")
    keys = list(r.cluster_probabilities(2))
    assert keys[:5] == ["..", ".0", ".1", ".2", "0."]
    r = _one(2, 0.5, 40, 13, "R2341")
    assert list(r.cluster_probabilities(1)) == [".", "1", "2"]


def test_edge_rings():
    empty = _one(2, 0.5, 10, 0)
    assert empty.flow.value == 0.0 and np.isnan(empty.mean_velocity.value)
    full = _one(2, 0.5, 10, 10, init="random")
    assert full.flow.value == 0.0 and full.jam_sizes.value[-1] == 1.0
    assert full.headway_distribution.value.tolist() == [1.0]
    alone = simulate(3, 0.0, length=10, cars=1, steps=5, warmup=3, replicas=2, seed=1)
    assert alone.flow.value == 0.3 and alone.headway_distribution.value[-1] == 1.0
    json = alone.to_json()
    assert json["cars"] == 1 and json["flow"] == {"value": 0.3, "stderr": 0.0}


def test_detector_time_headways_of_a_deterministic_ring():
    # p = 0, two cars of velocity 2 on 10 cells, starting in cells 0 and 5: they pass the
    # bond 9|0 at steps 3, 5, 8, 10, ...: time headways alternate 2 and 3, 2 cars per 5 steps.
    r = simulate(2, 0.0, init="2....2....", steps=1000, warmup=0, replicas=2, seed=1)
    assert r.local_flow.value == pytest.approx(0.4, abs=2e-3) and r.flow.value == 0.4
    # 400 passages in 1000 steps make 399 headways per replica: 200 of one value, 199 of the
    # other.
    assert sorted(r.time_headway.value[:3] * 399) == pytest.approx([0, 199, 200])


def test_progress_bar_gives_the_same_result(capsys):
    kw = dict(length=200, density=0.3, steps=500, warmup=100, seed=3)
    quiet = simulate(2, 0.5, **kw)
    loud = simulate(2, 0.5, progress=True, **kw)
    assert quiet.to_json() == loud.to_json()


def test_samples_without_events_are_left_out():
    from nasch.observables import ratio

    est = ratio(np.array([1.0, 3.0, 0.0]), np.array([2.0, 2.0, 0.0]))
    assert est.value == 1.0 and est.stderr == pytest.approx(0.5)
    one = ratio(np.array([1.0, 0.0]), np.array([2.0, 0.0]))
    assert one.value == 0.5 and np.isnan(one.stderr)
