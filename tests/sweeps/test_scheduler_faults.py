"""Scheduler addresses that are not a usable Dask scheduler fail at once with one line, and
a cluster that fails during a sweep stops it with one line, its finished points cached.

Every server here listens on 127.0.0.1 only, runs in a thread (or, for Dask, in this process)
and stops by itself: a silent TCP server, an HTTP server (what the dashboard's port is), a
Dask worker, and a real Dask scheduler without workers. None of them may make a sweep wait
forever; each gives :class:`SchedulerUnreachable` (``nasch``: exit code 2, one line on stderr,
no traceback) before anything is written; so does a port outside 1..65535.

During a sweep (real ``dask scheduler`` / ``dask worker`` processes on 127.0.0.1, killed by
the test): a killed scheduler and a killed only worker (past ``--worker-timeout``) are one
line and exit code 1 (:class:`ClusterLost`); without a timeout the sweep waits with a notice,
and goes on when a worker comes back; Ctrl-C on a LocalCluster is one line, exit code 130,
no worker tracebacks and no worker process left.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from test_sweeps import counting_point, noisy_point

import nasch
from nasch.cli import main
from nasch.params import ParameterError
from nasch.sweeps import ClusterLost, SchedulerUnreachable, grid, open_client, run_sweep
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


def _in_thread(call):
    """A started daemon thread running ``call()`` and the list it appends ``(value,
    exception)`` to when done."""
    outcome = []

    def target():
        try:
            outcome.append((call(), None))
        except BaseException as exc:
            outcome.append((None, exc))

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    return thread, outcome


def _bounded(call):
    """``(value, exception)`` of ``call()`` in a thread given ``GUARD_S`` seconds: a
    regression that hangs fails the test instead of hanging the suite (a daemon thread)."""
    thread, outcome = _in_thread(call)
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


@pytest.mark.parametrize("port", ["99999", "65536", "0"])
def test_a_port_outside_its_range_is_refused_before_anything_starts(port, tmp_path, capsys):
    address = f"tcp://127.0.0.1:{port}"
    # Before the fix, 99999 went on to the connection: an OverflowError and its traceback.
    with pytest.raises(ParameterError, match=r"^scheduler must be .* with PORT in 1\.\.65535"):
        _sweep(address, tmp_path / "cache")
    assert not (tmp_path / "cache").exists()
    out, report = tmp_path / "t.csv", tmp_path / "report"
    written = [out, tmp_path / "t.csv.cache", report]
    sweep = ["sweep", "--kind", "mf", "--density", "0.2", "--out", str(out), "--no-progress"]
    line = _one_line_exit_2([*sweep, "--scheduler", address], capsys, written)
    assert line == ("nasch sweep: error: --scheduler must be an address tcp://HOST:PORT with "
                    f"PORT in 1..65535, got '{address}'")  # fmt: skip
    argv = ["reproduce", "--out", str(report), "--tiny", "--no-progress", "--scheduler", address]
    line = _one_line_exit_2(argv, capsys, written)
    assert line.startswith("nasch reproduce: error: --scheduler must be") and "1..65535" in line


# --- faults during a sweep: real scheduler and worker processes, killed by the test ---------

SRC = Path(nasch.__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent  # test_sweeps.py: the point functions of the workers
PATH = os.pathsep.join([str(SRC), str(HERE), os.environ.get("PYTHONPATH", "")])
ENV = {**os.environ, "PYTHONPATH": PATH}

# Ten simulation points of about 0.2 s each on an idle core (a few times that under load):
# long enough to kill a process between two of them.
SLOW_SWEEP = ["sweep", "--kind", "simulate", "--vmax", "2", "--p", "0.5", "--density",
              "0.05:0.95:0.1", "--length", "8000", "--steps", "6000", "--warmup", "500",
              "--replicas", "2", "--no-progress"]  # fmt: skip


def _wait_until(condition, what: str, proc=None) -> None:
    """Poll ``condition`` for at most ``GUARD_S`` seconds; fail if ``proc`` ends first."""
    deadline = time.monotonic() + GUARD_S
    while not condition():
        assert proc is None or proc.poll() is None, f"ended before {what}"
        assert time.monotonic() < deadline, f"no {what} after {GUARD_S:g} s"
        time.sleep(0.02)


def _stop(proc) -> None:
    proc.kill()
    proc.wait(timeout=GUARD_S)


def _start_worker(address: str, log: Path):
    """A ``dask worker`` (no nanny: killing it kills the worker) that has joined ``address``."""
    with open(log, "w") as err:
        worker = subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--no-nanny", "--nthreads", "1",
             "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=err, env=ENV,
        )  # fmt: skip
    try:
        _wait_until(lambda: "Registered to" in log.read_text(), "worker joining", worker)
    except BaseException:
        _stop(worker)
        raise
    return worker


@contextlib.contextmanager
def dask_processes(tmp_path: Path):
    """A ``dask scheduler`` process on 127.0.0.1 and one worker process that has joined it:
    ``(address, scheduler, worker)``; both are killed at the end (if the test did not)."""
    info = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(info)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV,
    )  # fmt: skip
    worker = None
    try:
        _wait_until(lambda: info.exists() and info.read_text().strip(), "scheduler", scheduler)
        address = json.loads(info.read_text())["address"]
        worker = _start_worker(address, tmp_path / "worker.log")
        yield address, scheduler, worker
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                _stop(proc)


def _nasch(argv, **kw):
    return subprocess.Popen([sys.executable, "-m", "nasch.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, **kw)  # fmt: skip


@pytest.mark.parametrize("killed", ["scheduler", "worker"])
def test_a_cluster_lost_mid_sweep_is_one_line_and_the_next_run_resumes(killed, tmp_path, capsys):
    """Before the fix: a killed scheduler gave a FutureCancelledError traceback, a killed
    only worker a sweep that waited without a word for as long as one let it."""
    out, cache = tmp_path / "t.csv", tmp_path / "t.csv.cache"
    argv = [*SLOW_SWEEP, "--out", str(out)]
    with dask_processes(tmp_path) as (address, scheduler, worker):
        proc = _nasch([*argv, "--scheduler", address, "--worker-timeout", "2"])
        try:
            _wait_until(lambda: len(list(cache.glob("*.json"))) >= 2, "point cached", proc)
            _stop(scheduler if killed == "scheduler" else worker)
            stopped = time.monotonic()
            stdout, stderr = proc.communicate(timeout=GUARD_S)
            elapsed = time.monotonic() - stopped
        finally:
            _stop(proc)
    kept = len(list(cache.glob("*.json")))
    assert proc.returncode == 1, stderr
    if killed == "scheduler":
        cause = f"lost the Dask scheduler {address}"
    else:  # the worker timeout (2 s) and a check a second: 2 to 3 s, and start-up margin
        cause = f"no Dask worker alive at {address} for 2 s (the worker timeout): gave up"
        assert elapsed >= 2.0
    assert stderr == (f"nasch sweep: error: {cause} after {kept} of 10 points; the {kept} are "
                      "cached: run the same command again to resume\n")  # fmt: skip
    assert stdout == "" and 2 <= kept < 10 and not out.exists()
    capsys.readouterr()
    assert main([*argv, "--serial"]) == 0
    assert f"10 points ({kept} cached, {10 - kept} computed)" in capsys.readouterr().err


def test_reproduce_stops_at_the_sweep_that_lost_its_cluster(tmp_path, capsys, monkeypatch):
    """Every later sweep would fail the same way: the report stops, naming the sweep, instead
    of going on with each sweep missing."""
    lost = ("lost the Dask scheduler tcp://127.0.0.1:1 after 3 of 9 points; the 3 are cached: "
            "run the same command again to resume")  # fmt: skip
    calls = []

    def run_sweep(points, **kw):
        calls.append(kw["name"])
        raise ClusterLost(lost)

    monkeypatch.setattr("nasch.report._stages.run_sweep", run_sweep)
    out = tmp_path / "report"
    code = main(["reproduce", "--out", str(out), "--tiny", "--serial", "--no-progress"])
    captured = capsys.readouterr()
    assert code == 1 and len(calls) == 1, captured.err
    assert captured.err == f"nasch reproduce: error: sweep {calls[0]}: {lost}\n"
    assert not (out / "index.html").exists()


def test_without_a_live_worker_a_sweep_waits_with_a_notice_and_goes_on(
    tmp_path, monkeypatch, caplog
):
    """No ``worker_timeout``: one notice, after NO_WORKER_NOTICE seconds (0.5 here, 30 by
    default) without a live worker, then the sweep goes on on a worker started later."""
    monkeypatch.setattr("nasch.sweeps._run.NO_WORKER_NOTICE", 0.5)
    counter = tmp_path / "counter"
    points = grid("noisy", 1, 0.5, [i / 10 for i in range(1, 9)], counter=str(counter), sleep=0.3)
    caplog.set_level(logging.WARNING, logger="nasch.sweeps")
    cache = tmp_path / "cache"
    with dask_processes(tmp_path) as (address, _, worker), open_client(scheduler=address) as h:
        thread, outcome = _in_thread(lambda: run_sweep(
            points, func=counting_point, client=h, cache_dir=cache, progress=False))  # fmt: skip
        _wait_until(lambda: len(list(cache.glob("*.json"))) >= 2, "point cached")
        _stop(worker)
        _wait_until(lambda: caplog.records, "notice")
        assert len(list(cache.glob("*.json"))) < 8 and thread.is_alive()
        worker = _start_worker(address, tmp_path / "worker2.log")
        try:
            thread.join(GUARD_S)
        finally:
            _stop(worker)
    assert outcome, f"no table after {GUARD_S:g} s with a new worker"
    table, exc = outcome[0]
    assert exc is None, repr(exc)
    assert len(table) == 8 and table["flow"].notna().all()
    assert len(list(cache.glob("*.json"))) == 8
    (record,) = caplog.records
    assert record.getMessage() == (
        f"no Dask worker alive at {address} for 0.5 s; waiting (--worker-timeout S "
        "(worker_timeout in Python) gives up after S s)"
    )


def test_ctrl_c_on_a_local_cluster_is_one_line_and_leaves_no_worker(tmp_path):
    """Ctrl-C in a terminal sends SIGINT to the whole foreground process group: the command
    and its LocalCluster's worker processes. Before the fix each worker printed a
    KeyboardInterrupt traceback (79 lines for two)."""
    psutil = pytest.importorskip("psutil")  # installed with distributed
    cache = tmp_path / "t.csv.cache"

    def own_group_default_sigint():
        # A group of its own, as a terminal's foreground job; SIGINT not ignored (a shell
        # starts background jobs with it ignored, and children would inherit that).
        os.setpgrp()
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = _nasch([*SLOW_SWEEP, "--out", str(tmp_path / "t.csv"), "--workers", "2"],
                  preexec_fn=own_group_default_sigint)  # fmt: skip
    children = []
    try:
        _wait_until(lambda: list(cache.glob("*.json")), "point cached", proc)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert children, "no worker process"
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=GUARD_S)
    finally:
        _stop(proc)
        _, alive = psutil.wait_procs(children, timeout=10)
        for child in alive:
            child.kill()
    assert proc.returncode == 130, stderr
    assert stderr == "nasch sweep: interrupted; finished work is kept\n" and stdout == ""
    assert not alive, f"worker processes left: {alive}"


def test_a_connection_closed_while_a_result_is_fetched_is_a_lost_scheduler():
    # A race seen once: the scheduler was killed while a finished point's result was being
    # fetched, and the comm error escaped as that point's failure (a traceback) instead of
    # the one line of a lost scheduler. A point's own OSError must still be its own.
    from distributed.comm.core import CommClosedError

    from nasch.sweeps._run import _Fault, _gather

    class Future:
        def __init__(self, status, error):
            self.status, self.error = status, error

        def result(self, timeout=None):
            raise self.error

    class Watch:
        address = "tcp://127.0.0.1:1"

    with pytest.raises(_Fault, match=r"^lost the Dask scheduler tcp://127\.0\.0\.1:1$"):
        _gather(Future("finished", CommClosedError("in <TCP ...>: Stream is closed")), Watch())
    with pytest.raises(FileNotFoundError):
        _gather(Future("error", FileNotFoundError(2, "gone")), Watch())
