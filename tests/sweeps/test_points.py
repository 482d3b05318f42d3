"""Sweep points: keys that are a property of the point, not of how its options were spelled,
and the options each kind of the default point function takes."""

from __future__ import annotations

import inspect
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from nasch.params import ParameterError
from nasch.sweeps import Point, grid, point_seed, run_sweep
from nasch.sweeps._kinds import kind_options, known_kinds
from nasch.sweeps._points import _INTEGER_OPTIONS
from nasch.theory import METHODS, get_method

COUNTS = sorted(_INTEGER_OPTIONS)
counts = st.dictionaries(st.sampled_from(COUNTS), st.integers(0, 10**9), max_size=4)
labels = st.dictionaries(
    st.sampled_from(["ordering", "init", "method"]),
    st.sampled_from(["R1234", "R2341", "random", "jammed"]),
    max_size=2,
)
sequences = st.lists(st.sampled_from(["flow", "headway", "jams", "clusters"]), max_size=3)
# Kinds of a custom point function, which take any options (the default point function's
# kinds take only their own: test_known_kinds_take_only_their_own_options).
points = st.builds(
    lambda kind, vmax, p, density, c, lab, obs: (kind, vmax, p, density, {**c, **lab}, obs),
    st.sampled_from(["my-simulation", "my-theory", "xi"]),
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


@pytest.mark.parametrize(
    ("kind", "options", "allowed"),
    [
        ("mf", {"bogus": 1}, "ordering, braking"),
        ("cluster", {"n": 3, "goe": "n-step"}, "n, ordering, tol, max_iter, braking"),
        ("comf", {"n": 3}, "ordering, tol, braking"),
        ("pmf", {"tol": 1e-10}, "ordering, goe, braking"),
        ("exact", {"length": 10}, "ordering, braking"),
        ("simulate", {"length": 100, "n": 3}, "length, cars, steps, warmup, replicas, init"),
        ("lifetime", {"length": 100, "warmup": 5}, "length, cars, steps, replicas, init, update"),
        ("open", {"alpha": 0.5, "beta": 0.5, "cars": 3}, "alpha, beta, length, steps, warmup"),
        ("open-limit", {"alpha": 0.5, "beta": 0.5, "length": 9}, "alpha, beta, got"),
    ],
)
def test_known_kinds_take_only_their_own_options(kind, options, allowed):
    bad = sorted(set(options) - set(kind_options(kind)))
    message = f"{kind} point option must be one of .*{allowed}.*{bad}"
    with pytest.raises(ParameterError, match=message.replace("[", r"\[").replace("]", r"\]")):
        Point(kind, 1, 0.5, 0.3, options)
    with pytest.raises(ParameterError, match=f"{kind} point option"):
        grid(kind, 1, 0.5, [0.2, 0.4], **options)


def test_a_bad_option_is_refused_before_a_sweep_computes_anything(tmp_path):
    def never(point, seed):
        raise AssertionError("a point was computed")

    with pytest.raises(ParameterError, match=r"mf point option .* got \['bogus'\]"):
        run_sweep(
            grid("mf", 1, 0.5, [0.2, 0.4], bogus=1), func=never, client="serial",
            cache_dir=tmp_path / "cache", progress=False,
        )  # fmt: skip
    assert not (tmp_path / "cache").exists()


def test_theory_options_are_the_keyword_only_parameters_of_each_method():
    for kind in METHODS:
        params = inspect.signature(get_method(kind)).parameters.values()
        keywords = [q.name for q in params if q.kind is q.KEYWORD_ONLY]
        assert kind_options(kind) == (*keywords, "braking")
        Point(kind, 1, 0.5, 0.3, dict.fromkeys(keywords, 1))  # every one of them is taken
    assert set(METHODS) < set(known_kinds())
    assert kind_options("xi") is None and Point("xi", 1, 0.5, 0.3, {"bogus": 1}).options
