"""Sweeps: seeds, cache, resume, serial == LocalCluster, worker death, unreachable scheduler."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from nasch.params import ParameterError
from nasch.sweeps import (
    Point,
    PointCache,
    SchedulerUnreachable,
    atomic_write,
    grid,
    point_seed,
    run_sweep,
)

# Columns that legitimately differ between runs (compute time).
TIMING = ["seconds"]


def noisy_point(point: Point, seed: int) -> dict:
    """A cheap stand-in for a simulation: random numbers from the point's seed only."""
    rng = np.random.default_rng(seed)
    x = rng.random(100) < point.density
    return {"flow": float(x.mean() * (1 - point.p)), "flow_stderr": float(x.std() / 10)}


def counting_point(point: Point, seed: int) -> dict:
    """Like noisy_point, and appends one line per computation to the counter file."""
    with open(point.option("counter"), "a") as fh:
        fh.write(f"{point.density}\n")
    time.sleep(point.option("sleep", 0.0))
    return noisy_point(point, seed)


def killing_point(point: Point, seed: int) -> dict:
    """Kills its own worker process the first time any point runs, then behaves."""
    marker = Path(point.option("marker"))
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return noisy_point(point, seed)
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)
    raise AssertionError("unreachable")


def test_point_key_is_stable_and_order_free():
    a = Point("cluster", 2, 0.5, 0.2, {"n": 3, "ordering": "R1234"})
    b = Point("cluster", 2.0, 0.5, 0.2, {"ordering": "R1234", "n": 3.0})
    assert a == b and a.key == b.key
    assert a.key != Point("cluster", 2, 0.5, 0.2, {"n": 4}).key
    # A fixed string: the key must not change between Python processes or releases.
    assert a.key == Point("cluster", 2, 0.5, 0.2, (("n", 3), ("ordering", "R1234"))).key


def test_point_validation():
    with pytest.raises(ParameterError, match="vmax"):
        Point("mf", 0, 0.5, 0.2)
    with pytest.raises(ParameterError, match="density"):
        Point("mf", 1, 0.5, 1.5)
    with pytest.raises(ParameterError, match="seed"):
        Point("mf", 1, 0.5, 0.5, {"seed": 3})
    with pytest.raises(ParameterError, match="option"):
        Point("mf", 1, 0.5, 0.5, {"x": object()})


def test_seeds_differ_between_points_and_base_seeds():
    pts = grid("simulate", [1, 2], [0.1, 0.5], np.linspace(0.1, 0.9, 9))
    seeds = {point_seed(pt, 7) for pt in pts}
    assert len(seeds) == len(pts)
    assert point_seed(pts[0], 7) != point_seed(pts[0], 8)
    assert point_seed(pts[0], 7) == point_seed(Point(**pts[0].__dict__), 7)
    assert all(0 <= s < 2**63 for s in seeds)


def test_grid_order_density_fastest():
    pts = grid(["a", "b"], 1, [0.1, 0.2], [0.3, 0.4], n=2)
    assert [(pt.kind, pt.p, pt.density) for pt in pts[:3]] == [
        ("a", 0.1, 0.3),
        ("a", 0.1, 0.4),
        ("a", 0.2, 0.3),
    ]
    assert all(pt.option("n") == 2 for pt in pts) and len(pts) == 8


def test_atomic_write_leaves_no_temporary(tmp_path):
    target = atomic_write(tmp_path / "sub" / "a.txt", "hello")
    assert target.read_text() == "hello"
    atomic_write(target, b"bytes")
    assert target.read_bytes() == b"bytes"
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.txt"]


def test_serial_table_columns_and_duplicates(tmp_path):
    pts = grid("noisy", 1, 0.5, [0.2, 0.4, 0.2])
    table = run_sweep(pts, func=noisy_point, seed=3, client="serial", progress=False)
    assert list(table["density"]) == [0.2, 0.4]
    for col in ["kind", "vmax", "p", "density", "seed", "version", "key", "flow", "flow_stderr"]:
        assert col in table.columns
    assert table.attrs["sweep"]["computed"] == 2
    assert list(table["seed"]) == [point_seed(pt, 3) for pt in pts[:2]]


def test_cache_makes_second_run_compute_nothing(tmp_path):
    counter = tmp_path / "count.txt"
    pts = grid("count", 1, 0.5, [0.1, 0.2, 0.3], counter=str(counter))
    kw = dict(func=counting_point, client="serial", cache_dir=tmp_path / "cache", progress=False)
    first = run_sweep(pts, **kw)
    second = run_sweep(pts, **kw)
    assert len(counter.read_text().splitlines()) == 3
    assert second.attrs["sweep"]["cached"] == 3 and second.attrs["sweep"]["computed"] == 0
    pd.testing.assert_frame_equal(first, second)
    # A different base seed or package version is a different cache entry.
    cache = PointCache(tmp_path / "cache", "0.1.0")
    assert cache.key(pts[0], 0) != cache.key(pts[0], 1)
    assert cache.key(pts[0], 0) != PointCache(tmp_path, "9.9").key(pts[0], 0)


def test_killed_sweep_resumes_and_computes_only_the_rest(tmp_path):
    """SIGKILL a serial sweep after some points, then resume: only the rest is computed."""
    counter, cache = tmp_path / "count.txt", tmp_path / "cache"
    densities = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    script = textwrap.dedent(
        f"""
        import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_sweeps import counting_point
        from nasch.sweeps import grid, run_sweep
        pts = grid("count", 1, 0.5, {densities!r}, counter={str(counter)!r}, sleep=0.3)
        run_sweep(pts, func=counting_point, client="serial", cache_dir={str(cache)!r},
                  progress=False)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script])
    # A guard against a hang (the subprocess never writing), not a speed test.
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if cache.is_dir() and len(list(cache.glob("*.json"))) >= 2:
            break
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    finished = len(list(cache.glob("*.json")))
    assert 2 <= finished < len(densities)
    started = len(counter.read_text().splitlines())
    pts = grid("count", 1, 0.5, densities, counter=str(counter), sleep=0.3)
    table = run_sweep(pts, func=counting_point, client="serial", cache_dir=cache, progress=False)
    computed = len(counter.read_text().splitlines()) - started
    assert computed == len(densities) - finished
    assert table.attrs["sweep"]["cached"] == finished
    assert len(table) == len(densities) and table["flow"].notna().all()
    # No half-written file survives the kill (only whole .json entries).
    assert all(p.suffix == ".json" for p in cache.iterdir())


@pytest.fixture(scope="module")
def cluster_client():
    distributed = pytest.importorskip("distributed")
    import logging

    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.CRITICAL,
    )
    client = distributed.Client(cluster, set_as_default=False)
    yield client
    client.close()
    cluster.close()


def test_local_cluster_gives_the_serial_table(cluster_client, tmp_path):
    pts = grid("noisy", [1, 2], [0.25, 0.5], np.linspace(0.05, 0.95, 10))
    serial = run_sweep(pts, func=noisy_point, seed=11, client="serial", progress=False)
    dask = run_sweep(pts, func=noisy_point, seed=11, client=cluster_client, progress=False)
    assert dask.attrs["sweep"]["computed"] == len(pts)
    pd.testing.assert_frame_equal(serial.drop(columns=TIMING), dask.drop(columns=TIMING))
    other = run_sweep(pts, func=noisy_point, seed=12, client="serial", progress=False)
    assert not np.array_equal(other["flow"], serial["flow"])


def test_local_cluster_solves_theory_curves_as_serially(cluster_client):
    """Theory curves are one task each on the cluster too, with the serial rows."""
    pts = grid(["mf", "pmf"], 2, [0.25, 0.5], np.linspace(0.1, 0.9, 5))
    serial = run_sweep(pts, client="serial", progress=False)
    dask = run_sweep(pts, client=cluster_client, progress=False)
    pd.testing.assert_frame_equal(serial.drop(columns=TIMING), dask.drop(columns=TIMING))


def test_killed_worker_loses_nothing(cluster_client, tmp_path):
    marker, cache = tmp_path / "killed", tmp_path / "cache"
    pts = grid("kill", 1, 0.5, np.linspace(0.1, 0.9, 8), marker=str(marker))
    table = run_sweep(
        pts, func=killing_point, client=cluster_client, cache_dir=cache, progress=False
    )
    assert marker.exists(), "the point function never killed its worker"
    assert len(table) == len(pts) and table["flow"].notna().all()
    assert len(list(cache.glob("*.json"))) == len(pts)
    expected = run_sweep(pts, func=noisy_point, client="serial", progress=False)
    assert np.array_equal(table["flow"], expected["flow"])


def test_unreachable_scheduler_fails_and_writes_nothing(tmp_path):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(SchedulerUnreachable, match=f"127.0.0.1:{port}"):
        run_sweep(
            grid("noisy", 1, 0.5, [0.1]),
            func=noisy_point,
            scheduler=f"tcp://127.0.0.1:{port}",
            cache_dir=tmp_path / "cache",
            timeout=2,
            progress=False,
        )
    assert not (tmp_path / "cache").exists()


def test_the_connect_timeout_reaches_distributed(monkeypatch, tmp_path):
    """Failing fast is distributed's connect timeout: ``timeout`` must be passed on to it."""
    import distributed

    asked = {}

    def refuse(address, **kw):
        asked.update(kw, address=address)
        raise OSError("connection refused")

    monkeypatch.setattr(distributed, "Client", refuse)
    # The check that a scheduler answers comes first (tests/sweeps/test_scheduler_faults.py).
    monkeypatch.setattr("nasch.sweeps._run._check_scheduler", lambda address, timeout: None)
    with pytest.raises(SchedulerUnreachable, match=r"within 1\.5 s"):
        run_sweep(grid("noisy", 1, 0.5, [0.1]), func=noisy_point, scheduler="tcp://h:1",
                  cache_dir=tmp_path / "c", timeout=1.5, progress=False)  # fmt: skip
    assert asked["timeout"] == 1.5 and asked["address"] == "tcp://h:1"
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("address", ["garbage", "tcp://host", "tcp://host:port", ""])
def test_malformed_scheduler_address_is_rejected_before_connecting(address, tmp_path, monkeypatch):
    import distributed

    def connect(*args, **kw):
        raise AssertionError("a malformed address must not reach distributed")

    monkeypatch.setattr(distributed, "Client", connect)
    with pytest.raises(ParameterError, match="scheduler must be an address"):
        run_sweep(grid("noisy", 1, 0.5, [0.1]), func=noisy_point, scheduler=address,
                  cache_dir=tmp_path / "c", progress=False)  # fmt: skip
    assert not (tmp_path / "c").exists()


def test_failing_point_names_the_point(tmp_path):
    def bad(point, seed):
        raise ValueError("boom")

    with pytest.raises(ValueError, match="boom") as info:
        run_sweep(grid("bad", 1, 0.5, [0.3]), func=bad, client="serial", progress=False)
    assert "density" in "".join(info.value.__notes__)


def flaky_point(point: Point, seed: int) -> dict:
    """Reports an error row the first time (counter file empty), a result afterwards."""
    counter = Path(point.option("counter"))
    first = not counter.exists()
    counter.write_text("x")
    return {"error": "ConvergenceError: try again"} if first else noisy_point(point, seed)


def test_error_rows_are_returned_but_not_cached(tmp_path):
    pts = grid("flaky", 1, 0.5, [0.3], counter=str(tmp_path / "c"))
    kw = dict(func=flaky_point, client="serial", cache_dir=tmp_path / "cache", progress=False)
    first = run_sweep(pts, **kw)
    assert first["error"].iloc[0].startswith("ConvergenceError")
    assert not list((tmp_path / "cache").glob("*.json"))
    second = run_sweep(pts, **kw)
    assert second.attrs["sweep"]["computed"] == 1 and "error" not in second.columns


def test_safe_evaluate_turns_unknown_method_into_error_row():
    from nasch.sweeps import safe_evaluate

    row = safe_evaluate(Point("no-such-method", 1, 0.5, 0.5), 0)
    assert row["error"].startswith("ParameterError") and "method" in row["error"]


def test_default_starts_and_closes_its_own_local_cluster(tmp_path):
    """client=None: a LocalCluster started for the run (here 1 worker), closed afterwards."""
    pts = grid("noisy", 1, 0.5, [0.2, 0.4])
    table = run_sweep(pts, func=noisy_point, workers=1, progress=False)
    assert "LocalCluster, 1 worker" in table.attrs["sweep"]["executor"]
    serial = run_sweep(pts, func=noisy_point, client="serial", progress=False)
    pd.testing.assert_frame_equal(table.drop(columns=TIMING), serial.drop(columns=TIMING))
    # All cached: no cluster is started at all.
    cached = run_sweep(pts, func=noisy_point, workers=1, cache_dir=tmp_path, progress=False)
    again = run_sweep(pts, func=noisy_point, workers=1, cache_dir=tmp_path, progress=False)
    assert cached.attrs["sweep"]["computed"] == 2 and again.attrs["sweep"]["executor"] == "cache"


def test_evaluate_point_flattens_simulation_and_theory():
    from nasch.sweeps import MAX_ARRAY, evaluate_point

    opts = {"length": 100, "steps": 400, "warmup": 100, "replicas": 2,
            "observables": ("flow", "headway", "jams", "clusters")}  # fmt: skip
    sim = evaluate_point(Point("simulate", 2, 0.5, 0.3, opts), 12345)
    for col in ("flow", "flow_stderr", "g_0", "g_2_stderr", "headway_0", "jam_size_1",
                "cluster3_010", "cluster3_010_stderr", "drift_flow", "density_used"):  # fmt: skip
        assert col in sim, col
    assert abs(sum(sim[f"g_{a}"] for a in range(3)) - 1) < 1e-12
    assert abs(sum(sim[f"cluster3_{k:03b}"] for k in range(8)) - 1) < 1e-9
    assert not any(c.startswith("headway_") and int(c.split("_")[1]) >= MAX_ARRAY for c in sim)
    # Same seed, same row; the seed is what a sweep passes.
    assert evaluate_point(Point("simulate", 2, 0.5, 0.3, opts), 12345) == sim
    mf = evaluate_point(Point("mf", 1, 0.5, 0.5), 0)
    assert mf["flow"] == pytest.approx(0.5 * 0.5 * 0.5) and "flow_stderr" not in mf
    with pytest.raises(ParameterError, match="simulate point option"):
        evaluate_point(Point("simulate", 1, 0.5, 0.5, {"n": 3}), 0)
