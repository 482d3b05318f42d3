"""Sweep point keys: a property of the point, not of how its options were spelled."""

from __future__ import annotations

import json

from hypothesis import given
from hypothesis import strategies as st

from nasch.sweeps import Point, point_seed
from nasch.sweeps._points import _INTEGER_OPTIONS

COUNTS = sorted(_INTEGER_OPTIONS)
counts = st.dictionaries(st.sampled_from(COUNTS), st.integers(0, 10**9), max_size=4)
labels = st.dictionaries(
    st.sampled_from(["ordering", "init", "method"]),
    st.sampled_from(["R1234", "R2341", "random", "jammed"]),
    max_size=2,
)
sequences = st.lists(st.sampled_from(["flow", "headway", "jams", "clusters"]), max_size=3)
points = st.builds(
    lambda kind, vmax, p, density, c, lab, obs: (kind, vmax, p, density, {**c, **lab}, obs),
    st.sampled_from(["simulate", "mf", "cluster", "comf"]),
    st.integers(1, 6),
    st.floats(0, 1),
    st.floats(0, 1),
    counts,
    labels,
    sequences,
)


def _point(spec, *, floats=False, reverse=False, as_list=False) -> Point:
    kind, vmax, p, density, options, obs = spec
    opts = {k: float(v) if floats and k in COUNTS else v for k, v in options.items()}
    opts["observables"] = list(obs) if as_list else tuple(obs)
    items = sorted(opts.items(), reverse=reverse)
    return Point(kind, float(vmax) if floats else vmax, p, density, dict(items))


@given(points, st.booleans(), st.booleans(), st.booleans())
def test_key_ignores_spelling(spec, floats, reverse, as_list):
    """Counts as int or float, options in any order, sequences as tuple or list: one key."""
    plain = _point(spec)
    other = _point(spec, floats=floats, reverse=reverse, as_list=as_list)
    assert other == plain and other.key == plain.key
    assert point_seed(other, 3) == point_seed(plain, 3)


@given(points, points)
def test_distinct_points_have_distinct_keys(a, b):
    pa, pb = _point(a), _point(b)
    assert (pa.key == pb.key) == (pa.to_dict() == pb.to_dict())


@given(points)
def test_key_is_a_hash_of_the_canonical_json(spec):
    """The key depends on nothing but the point's plain values (so it is stable across
    processes and releases, and cached points of earlier runs stay valid)."""
    import hashlib

    pt = _point(spec)
    text = json.dumps(pt.to_dict(), sort_keys=True, separators=(",", ":"))
    assert pt.key == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert Point(**pt.__dict__).key == pt.key


def test_keys_of_recorded_points_do_not_change():
    """Keys written by earlier releases into caches of the report: fixed strings."""
    assert Point("mf", 1, 0.5, 0.2).key == KEYS["mf"]
    assert Point("cluster", 2, 0.1, 0.35, {"n": 3, "ordering": "R2341"}).key == KEYS["cluster"]
    sim = Point("simulate", 2, 0.5, 0.3, {"length": 1000, "steps": 2000, "replicas": 4})
    assert sim.key == KEYS["simulate"]


KEYS = {"mf": "cda891aa1f97a07e", "cluster": "751c209a343ceca0", "simulate": "bfc5d5ca2153bd4f"}
