"""Scheduler addresses that are not a usable Dask scheduler fail at once with one line.

Every server here listens on 127.0.0.1 only, runs in a thread (or, for Dask, in this process)
and stops by itself: a silent TCP server, an HTTP server (what the dashboard's port is), a
Dask worker, and a real Dask scheduler without workers. None of them may make a sweep wait
forever; each gives :class:`SchedulerUnreachable` (``nasch``: exit code 2, one line on stderr,
no traceback) before anything is written.
"""

from __future__ import annotations

import contextlib
import logging
import re
import socket
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
from test_sweeps import noisy_point

from nasch.cli import main
from nasch.sweeps import SchedulerUnreachable, grid, open_client, run_sweep
from nasch.sweeps._run import WORKER_TIMEOUT

# Not a timing: the point of these tests is that nothing hangs. Each check is bounded by a
# timeout of a few seconds; the guard is generous for a loaded 2-core machine.
GUARD_S = 60.0


@contextlib.contextmanager
def silent_server(greeting: bytes = b""):
    """A TCP server on 127.0.0.1 that accepts connections and says ``greeting``, then nothing
    (by default not a word)."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.1)
    stop, accepted = threading.Event(), []

    def serve():
        deadline = time.monotonic() + GUARD_S  # stops by itself should the test not end it
        while not stop.is_set() and time.monotonic() < deadline:
            with contextlib.suppress(OSError):
                accepted.append(server.accept()[0])
                accepted[-1].sendall(greeting)
        # Hang up: a client that still waits fails (late) instead of hanging the suite.
        for conn in accepted:
            conn.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}", accepted
    finally:
        stop.set()
        thread.join(GUARD_S)
        server.close()


class _Page(BaseHTTPRequestHandler):
    timeout = GUARD_S  # a request line that never comes: give up, close, let the test end

    def do_GET(self):
        self.send_response(200)
        self.end_headers()
        self.wfile.write(b"<html>a dashboard</html>")

    def log_message(self, *args):  # keep the test's stderr clean
        pass


@contextlib.contextmanager
def http_server():
    """An HTTP server on 127.0.0.1 (a scheduler's dashboard port given by mistake)."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Page)
    server.timeout = 0.1
    thread = threading.Thread(target=server.serve_forever, args=(0.1,), daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(GUARD_S)


@contextlib.contextmanager
def dask_cluster(n_workers: int):
    """A scheduler (and ``n_workers`` thread workers) in this process, on loopback TCP."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    ) as cluster:
        yield cluster


def _sweep(address: str, cache, **kw):
    return run_sweep(grid("noisy", 1, 0.5, [0.1, 0.2]), func=noisy_point, scheduler=address,
                     cache_dir=cache, progress=False, **kw)  # fmt: skip


def _bounded(call):
    """``(value, exception)`` of ``call()`` in a thread given ``GUARD_S`` seconds: a
    regression that hangs fails the test instead of hanging the suite (a daemon thread)."""
    outcome = []

    def target():
        try:
            outcome.append((call(), None))
        except BaseException as exc:
            outcome.append((None, exc))

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(GUARD_S)
    assert outcome, f"still waiting after {GUARD_S:g} s"
    return outcome[0]


def _fails_quickly(address: str, tmp_path, match: str, **kw) -> None:
    _, exc = _bounded(lambda: _sweep(address, tmp_path / "cache", **kw))
    assert isinstance(exc, SchedulerUnreachable), repr(exc)
    assert re.search(match, str(exc)), str(exc)
    assert address in str(exc) and "\n" not in str(exc)
    assert not (tmp_path / "cache").exists()


def test_a_silent_server_fails_within_the_timeout(tmp_path):
    with silent_server() as (address, accepted):
        _fails_quickly(address, tmp_path, r"did not answer as a Dask scheduler within 1 s",
                       timeout=1.0)  # fmt: skip
        assert accepted, "the check never reached the server"


def test_a_server_that_answers_garbage_fails_at_once(tmp_path):
    # Read as a Dask frame, an HTTP status line is a length of exabytes.
    with silent_server(b"HTTP/1.1 400 Bad Request\r\n\r\n") as (address, _):
        _fails_quickly(address, tmp_path, r"answered, but not as a Dask scheduler", timeout=30.0)


def test_an_http_server_is_not_taken_for_a_scheduler(tmp_path):
    with http_server() as address:
        _fails_quickly(address, tmp_path, r"not as a Dask scheduler|did not answer", timeout=2.0)


def test_a_real_dashboard_port_fails(tmp_path):
    with dask_cluster(0) as cluster:
        port = cluster.scheduler.services["dashboard"].port
        _fails_quickly(f"tcp://127.0.0.1:{port}", tmp_path, r"as a Dask scheduler", timeout=2.0)


def test_a_worker_address_is_not_a_scheduler(tmp_path):
    with dask_cluster(1) as cluster:
        (worker,) = cluster.workers.values()
        _fails_quickly(worker.address, tmp_path, r"is a Dask Worker, not a Dask scheduler")


def test_a_scheduler_without_workers_fails_after_the_stated_wait(tmp_path, monkeypatch):
    assert WORKER_TIMEOUT == 10.0  # the wait docs/reproduce.md states
    with dask_cluster(0) as cluster:
        address = cluster.scheduler_address
        start = time.monotonic()
        with pytest.raises(SchedulerUnreachable, match=r"has no workers: none joined within 0\.5"):
            open_client(scheduler=address, worker_timeout=0.5)
        assert time.monotonic() - start < GUARD_S
        # run_sweep's own handle waits the module's default, and says so.
        monkeypatch.setattr("nasch.sweeps._run.WORKER_TIMEOUT", 0.7)
        with pytest.raises(SchedulerUnreachable, match=r"within 0\.7 s \(start one with: dask"):
            _sweep(address, tmp_path / "cache")
        assert not (tmp_path / "cache").exists()


def test_a_worker_that_joins_during_the_wait_is_used(tmp_path):
    with dask_cluster(0) as cluster:
        # The scheduler is found with no worker; one is started a moment later.
        timer = threading.Timer(0.5, cluster.scale, args=(1,))
        timer.start()
        try:
            with open_client(scheduler=cluster.scheduler_address, worker_timeout=GUARD_S) as h:
                table = run_sweep(grid("noisy", 1, 0.5, [0.1, 0.2]), func=noisy_point,
                                  client=h, progress=False)  # fmt: skip
        finally:
            timer.join()
    assert len(table) == 2 and table["flow"].notna().all()


def test_a_real_scheduler_with_a_worker_is_accepted(tmp_path):
    with dask_cluster(1) as cluster:
        table = _sweep(cluster.scheduler_address, tmp_path / "cache")
    serial = run_sweep(grid("noisy", 1, 0.5, [0.1, 0.2]), func=noisy_point, client="serial",
                       progress=False)  # fmt: skip
    assert table["flow"].tolist() == serial["flow"].tolist()


def _one_line_exit_2(argv, capsys, written) -> str:
    code, exc = _bounded(lambda: main(argv))
    captured = capsys.readouterr()
    assert exc is None, repr(exc)
    lines = captured.err.splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert captured.out == ""
    assert not any(path.exists() for path in written)
    return lines[0]


@pytest.mark.parametrize("server", ["silent", "http"])
def test_sweep_and_reproduce_commands_give_one_line(server, tmp_path, capsys):
    out, report = tmp_path / "t.csv", tmp_path / "report"
    written = [out, tmp_path / "t.csv.cache", report]
    with contextlib.ExitStack() as stack:
        if server == "silent":
            address, _ = stack.enter_context(silent_server())
        else:
            address = stack.enter_context(http_server())
        sweep = ["sweep", "--kind", "mf", "--density", "0.2", "--out", str(out), "--no-progress"]
        line = _one_line_exit_2([*sweep, "--scheduler", address], capsys, written)
        assert line.startswith("nasch sweep: error: scheduler") and address in line
        argv = ["reproduce", "--out", str(report), "--tiny", "--no-progress"]
        line = _one_line_exit_2([*argv, "--scheduler", address], capsys, written)
        assert line.startswith("nasch reproduce: error: scheduler") and address in line


def test_sweep_command_on_a_scheduler_without_workers(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("nasch.sweeps._run.WORKER_TIMEOUT", 0.5)
    out = tmp_path / "t.csv"
    with dask_cluster(0) as cluster:
        argv = ["sweep", "--kind", "mf", "--density", "0.2", "--out", str(out), "--no-progress",
                "--scheduler", cluster.scheduler_address]  # fmt: skip
        line = _one_line_exit_2(argv, capsys, [out, tmp_path / "t.csv.cache"])
    assert "has no workers: none joined within 0.5 s" in line
