"""RunOptions: one validated description of a run, and the random streams every run draws.

The outputs in :data:`RECORDED` were computed with the code before ``simulate``,
``simulate_open_road`` and ``free_flow_lifetime`` were built on :class:`RunOptions`: each run
must still give them bit for bit (``tests/golden`` covers ``simulate``'s command line).
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import re

import numba
import numpy as np
import pytest

from nasch._run_options import RunOptions
from nasch.lifetime import free_flow_lifetime
from nasch.open_road import simulate_open_road
from nasch.params import ParameterError
from nasch.simulate import simulate, spacetime

THREADS = numba.config.NUMBA_NUM_THREADS

#: Each run on a small lattice, with an option given as ``kw``.
RUNS = {
    "simulate": lambda **kw: simulate(2, 0.5, length=20, cars=5, **({"steps": 10} | kw)),
    "open road": lambda **kw: simulate_open_road(
        2, 0.5, alpha=0.5, beta=0.5, length=20, **({"steps": 10} | kw)
    ),
    "lifetime": lambda **kw: free_flow_lifetime(2, 0.5, length=20, cars=5, **({"steps": 10} | kw)),
}
#: The options a lifetime takes (it has no warm-up, blocks, sampling or progress bar).
LIFETIME = {"steps", "replicas", "threads", "seed"}


def test_defaults_are_those_of_simulate_and_the_open_road():
    opts = RunOptions()
    assert (opts.steps, opts.warmup, opts.replicas, opts.sample_every) == (20000, None, 4, 10)
    assert (opts.blocks, opts.threads, opts.seed, opts.progress) == (2, None, None, False)
    for run in (simulate, simulate_open_road):
        defaults = inspect.signature(run).parameters
        for field in dataclasses.fields(RunOptions):
            assert defaults[field.name].default == field.default, (run, field.name)


@pytest.mark.parametrize(
    ("replicas", "steps", "blocks"), [(4, 20000, 2), (1, 20000, 10), (1, 5, 5), (3, 1, 1)]
)
def test_blocks_default_to_halves_or_ten_blocks(replicas, steps, blocks):
    assert RunOptions(steps=steps, replicas=replicas).blocks == blocks


def test_values_become_plain_ints_and_the_options_are_frozen():
    opts = RunOptions(steps=np.int64(100), warmup=50.0, replicas=np.int32(3), seed=np.uint8(7))
    assert (opts.steps, opts.warmup, opts.replicas, opts.seed) == (100, 50, 3, 7)
    assert all(type(v) is int for v in (opts.steps, opts.warmup, opts.replicas, opts.seed))
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.steps = 5  # type: ignore[misc]
    assert opts == RunOptions(steps=100, warmup=50, replicas=3, seed=7)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"steps": 0}, "steps must be an integer >= 1, got 0"),
        ({"steps": 2.5}, "steps must be an integer >= 1, got 2.5"),
        ({"steps": None}, "steps must be an integer >= 1, got None"),
        ({"warmup": -5}, "warmup must be an integer >= 0, got -5"),
        ({"replicas": 0}, "replicas must be an integer >= 1, got 0"),
        ({"replicas": True}, "replicas must be an integer >= 1, got True"),
        ({"sample_every": 0}, "sample_every must be an integer >= 1, got 0"),
        ({"blocks": 0}, "blocks must be an integer in [1, 10], got 0"),
        ({"blocks": 11}, "blocks must be an integer in [1, 10], got 11"),
        ({"threads": 0}, f"threads must be an integer in [1, {THREADS}], got 0"),
        ({"threads": THREADS + 1},
         f"threads must be an integer in [1, {THREADS}], got {THREADS + 1}"),
        ({"seed": -1}, "seed must be a non-negative integer or None, got -1"),
        ({"seed": True}, "seed must be a non-negative integer or None, got True"),
        ({"seed": "1"}, "seed must be a non-negative integer or None, got '1'"),
        ({"progress": 1}, "progress must be True or False, got 1"),
    ],
)  # fmt: skip
def test_a_bad_option_gives_the_runs_one_message(kw, message):
    # The messages are those the three runs gave before they shared RunOptions.
    pattern = f"^{re.escape(message)}$"
    with pytest.raises(ParameterError, match=pattern):
        RunOptions(**({"steps": 10} | kw))
    for name, run in RUNS.items():
        if name != "lifetime" or set(kw) <= LIFETIME:
            with pytest.raises(ParameterError, match=pattern):
                run(**kw)


def test_streams_are_spawned_from_the_seed_as_before():
    ring = RunOptions(replicas=3, seed=5).streams()
    assert ring.root.entropy == 5
    assert [s.spawn_key for s in ring.starts] == [(0, 0), (1, 0), (2, 0)]
    assert [s.spawn_key for s in ring.lanes] == [(0, 1), (1, 1), (2, 1)]
    road = RunOptions(replicas=2, seed=5).streams(starts=False)
    assert road.starts == () and [s.spawn_key for s in road.lanes] == [(0,), (1,)]
    before = [c.spawn(2)[1] for c in np.random.SeedSequence(5).spawn(3)]
    assert all(
        np.array_equal(a.generate_state(8), b.generate_state(8))
        for a, b in zip(ring.lanes, before, strict=True)
    )


def test_a_seed_sequence_is_the_root_and_none_draws_fresh_entropy():
    seq = np.random.SeedSequence(11)
    opts = RunOptions(replicas=2, seed=seq)
    assert opts.seed is seq and opts.streams().root is seq
    # The root counts its children, as it did before: a second run draws new streams.
    assert [s.spawn_key for s in opts.streams().lanes] == [(2, 1), (3, 1)]
    fresh = RunOptions()
    assert fresh.streams().root.entropy != fresh.streams().root.entropy


def test_each_run_keeps_its_defaults():
    # simulate warms up max(10000, 2 * length), the open road max(10000, 4 * length): at
    # these lengths only the length term exceeds 10^4.
    r = simulate(1, 0.5, length=5001, cars=5, steps=10, replicas=1, seed=1)
    assert (r.warmup, r.replicas, r.blocks) == (10002, 1, 10)
    road = simulate_open_road(1, 0.5, alpha=0.1, beta=0.9, length=2501, steps=10, replicas=1,
                              seed=1)  # fmt: skip
    assert (road.warmup, road.blocks) == (10004, 10)
    life = free_flow_lifetime(1, 0.9, length=10, cars=3, seed=1)
    assert (life.steps, life.replicas) == (100000, 16) and not life.censored.any()
    assert RunOptions().warmup_or(123) == 123 and RunOptions(warmup=0).warmup_or(123) == 0


def _digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


def _seed(kw: dict) -> dict:
    """``seed="ss:N"`` stands for ``SeedSequence(N)`` (a fresh one per run)."""
    if isinstance(kw.get("seed"), str):
        return kw | {"seed": np.random.SeedSequence(int(kw["seed"][3:]))}
    return kw


#: (run, keywords, outputs) recorded with the code before RunOptions.
RECORDED = {
    "open-plain": (
        "open",
        dict(vmax=1, p=0.25, alpha=0.3, beta=0.6, length=40, steps=400, warmup=100, seed=1),
        {"current": (0.21062499999999998, 0.007386290792181599), "warmup": 100, "blocks": 2,
         "seed": 1, "digest": "d95dbc955a8242de"},
    ),
    "open-law-one-replica": (
        "open",
        dict(vmax=3, p=[0.5, 0.1, 0.1, 0.1], alpha=0.7, beta=0.4, length=30, steps=300,
             replicas=1, seed=7),
        {"current": (0.26, 0.022110831935702666), "warmup": 10000, "blocks": 10, "seed": 7,
         "digest": "3f37925b88f9d221"},
    ),
    "open-seed-sequence": (
        "open",
        dict(vmax=2, p=0.3, alpha=0.5, beta=0.5, length=25, steps=240, warmup=50, replicas=3,
             blocks=6, sample_every=3, seed="ss:12345"),
        {"current": (0.3, 0.0024056261216234324), "warmup": 50, "blocks": 6, "seed": 12345,
         "digest": "2bee751e127a1d4e"},
    ),
    "lifetime-vdr": (
        "lifetime",
        dict(vmax=5, p=[0.5] + [0.01] * 5, length=500, density=0.2, steps=20000, replicas=4,
             seed=1),
        {"times": [39, 265, 149, 145], "censored": [False] * 4,
         "mean": (149.5, 46.16185293796888), "seed": 1},
    ),
    "lifetime-vdr-censored": (
        "lifetime",
        dict(vmax=5, p=[0.5] + [0.01] * 5, length=500, density=0.2, steps=200, replicas=4,
             seed="ss:1"),
        {"times": [39, 200, 149, 145], "censored": [False, True, False, False],
         "mean": (177.66666666666666, 102.5758978260235), "seed": 1},
    ),
    "lifetime-nasch-one-thread": (
        "lifetime",
        dict(vmax=2, p=0.3, length=60, cars=15, steps=500, replicas=5, seed=3, threads=1),
        {"times": [6, 9, 10, 3, 9], "censored": [False] * 5,
         "mean": (7.4, 1.2884098726725124), "seed": 3},
    ),
    "lifetime-random-sequential": (
        "lifetime",
        dict(vmax=3, p=0.02, length=80, cars=10, steps=300, replicas=6, seed="ss:99",
             update="random-sequential"),
        {"times": [4, 2, 3, 6, 2, 7], "censored": [False] * 6,
         "mean": (4.0, 0.8563488385776754), "seed": 99},
    ),
    "simulate-law-seed-sequence": (
        "simulate",
        dict(vmax=3, p=[0.4, 0.1, 0.1, 0.1], length=60, density=0.3, steps=300, warmup=50,
             replicas=3, seed="ss:2024"),
        {"flow": (0.4251666666666667, 0.010349499500830726), "warmup": 50, "blocks": 2,
         "seed": 2024, "digest": "c38a68cc0c1efb01"},
    ),
    "simulate-random-sequential-one-replica": (
        "simulate",
        dict(vmax=2, p=0.25, length=50, cars=12, steps=400, warmup=40, replicas=1, seed=17,
             update="random-sequential", init="random-velocities"),
        {"flow": (0.2445, 0.005469613027140649), "warmup": 40, "blocks": 10, "seed": 17,
         "digest": "05ec569886fe94ba"},
    ),
    "simulate-default-warmup": (
        "simulate",
        dict(vmax=2, p=0.5, length=30, cars=9, steps=100, seed=5, blocks=4),
        {"flow": (0.25758333333333333, 0.0025508713108356646), "warmup": 10000, "blocks": 4,
         "seed": 5, "digest": "de38278897745ae7"},
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(RECORDED))
def test_runs_give_the_recorded_outputs_bit_for_bit(case):
    run, kw, expected = RECORDED[case]
    kw = _seed(dict(kw))
    vmax, p = kw.pop("vmax"), kw.pop("p")
    if run == "open":
        r = simulate_open_road(vmax, p, **kw)
        positions = [x.tolist() for x in r.final_positions]
        got = {
            "current": (r.current.value, r.current.stderr),
            "warmup": r.warmup,
            "blocks": r.blocks,
            "seed": r.seed,
            "digest": _digest([r.to_json(), positions]),
        }
    elif run == "lifetime":
        r = free_flow_lifetime(vmax, p, **kw)
        got = {
            "times": r.times.tolist(),
            "censored": r.censored.tolist(),
            "mean": (r.mean.value, r.mean.stderr),
            "seed": r.seed,
        }
    else:
        r = simulate(vmax, p, **kw)
        ring = [r.final_positions.tolist(), r.final_velocities.tolist()]
        got = {
            "flow": (r.flow.value, r.flow.stderr),
            "warmup": r.warmup,
            "blocks": r.blocks,
            "seed": r.seed,
            "digest": _digest([r.to_json(), *ring]),
        }
    assert got == expected


def test_spacetime_is_seeded_as_before():
    seed = np.random.SeedSequence(77)
    rows = spacetime(2, 0.4, length=30, cars=8, steps=20, warmup=5, seed=seed).tolist()
    assert _digest(rows) == "0eaa11107acd7e0c"
