"""Runs in chunks of bounded wall time: Ctrl-C within a second or two, a moving progress bar,
a notice before a long run, and results that do not depend on where the chunks cut."""

from __future__ import annotations

import dataclasses
import json
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import nasch
import nasch._pacing as pacing
import nasch.simulate as sim
from nasch.cli import main
from nasch.engine.backend import BACKENDS, CPU

SRC = str(Path(nasch.__file__).resolve().parents[1])


@pytest.fixture
def tiny_chunks(monkeypatch):
    """Every call of the compiled driver advances one step; returns the list of calls."""
    monkeypatch.setattr(pacing, "FIRST_CHUNK_WORK", 1)
    monkeypatch.setattr(pacing, "CHUNK_SECONDS", 0.0)
    return _count_calls(monkeypatch)


def _count_calls(monkeypatch) -> list[tuple[int, int, int]]:
    # Through the backend seam: the CPU backend, its ring driver counted.
    calls = []
    real = CPU.run_replicas

    def counted(config, rule, plan, counters, warmup, t0, t1):
        calls.append((warmup, t0, t1))
        real(config, rule, plan, counters, warmup, t0, t1)

    monkeypatch.setitem(BACKENDS, "cpu", dataclasses.replace(CPU, run_replicas=counted))
    return calls


KW = dict(
    length=60, density=0.3, steps=37, warmup=25, seed=5, sample_every=3, correlation_range=4,
    observables=("flow", "detector", "headway", "jams", "correlation", "clusters"),
)  # fmt: skip


@pytest.mark.parametrize("replicas", [1, 3])
def test_one_step_chunks_equal_one_call_per_phase(monkeypatch, replicas):
    monkeypatch.setattr(pacing, "FIRST_CHUNK_WORK", 10**18)
    monkeypatch.setattr(pacing, "CHUNK_SECONDS", float("inf"))
    whole_calls = _count_calls(monkeypatch)
    whole = sim.simulate(3, 0.3, replicas=replicas, **KW)
    assert whole_calls == [(25, 0, 0), (0, 0, 37)]

    monkeypatch.setattr(pacing, "FIRST_CHUNK_WORK", 1)
    monkeypatch.setattr(pacing, "CHUNK_SECONDS", 0.0)
    calls = _count_calls(monkeypatch)
    cut = sim.simulate(3, 0.3, replicas=replicas, **KW)
    # One step per call; the last two steps of a phase are one call (a remainder of up to
    # two chunks is not split).
    assert calls == [(1, 0, 0)] * 23 + [(2, 0, 0)] + [(0, t, t + 1) for t in range(35)] + [
        (0, 35, 37)
    ]
    assert json.dumps(cut.to_json()) == json.dumps(whole.to_json())
    np.testing.assert_array_equal(cut.final_positions, whole.final_positions)
    np.testing.assert_array_equal(cut.final_velocities, whole.final_velocities)


def test_spacetime_in_chunks_equals_one_call(monkeypatch):
    kw = dict(length=50, density=0.3, steps=23, warmup=11, seed=2)
    monkeypatch.setattr(pacing, "FIRST_CHUNK_WORK", 10**18)
    monkeypatch.setattr(pacing, "CHUNK_SECONDS", float("inf"))
    whole = sim.spacetime(4, 0.4, **kw)
    monkeypatch.setattr(pacing, "FIRST_CHUNK_WORK", 1)
    monkeypatch.setattr(pacing, "CHUNK_SECONDS", 0.0)
    calls = []
    real = CPU.run_spacetime
    counted = dataclasses.replace(
        CPU, run_spacetime=lambda c, r, w, o: calls.append((w, o.shape[0])) or real(c, r, w, o)
    )
    monkeypatch.setitem(BACKENDS, "cpu", counted)
    cut = sim.spacetime(4, 0.4, **kw)
    # (warm-up steps, rows): row 0 without a step first, every later row one step on.
    assert calls == [(1, 0)] * 9 + [(2, 0), (0, 1)] + [(1, 1)] * 20 + [(1, 2)]
    np.testing.assert_array_equal(cut, whole)


def test_progress_bar_advances_with_every_chunk(monkeypatch, tiny_chunks):
    bars = []

    class Bar:
        def __init__(self, *, total, initial, **_):
            self.total, self.position, self.updates = total, initial, 0
            bars.append(self)

        def update(self, n):
            self.position += n
            self.updates += 1

        def close(self):
            pass

    import tqdm

    monkeypatch.setattr(tqdm, "tqdm", Bar)
    sim.simulate(2, 0.5, length=40, density=0.25, steps=9, warmup=6, seed=1, progress=True)
    (bar,) = bars
    assert (bar.total, bar.position) == (15, 15)
    assert bar.updates == len(tiny_chunks) - 2  # every call after the first two


def test_long_run_notice(monkeypatch, capsys, tiny_chunks):
    monkeypatch.setattr(pacing, "LONG_RUN_SECONDS", -1.0)  # every run counts as long
    args = ["--vmax", "2", "--p", "0.5", "--length", "40", "--cars", "10", "--seed", "1"]
    assert main(["simulate", *args, "--steps", "9", "--warmup", "6", "--replicas", "2"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith("nasch simulate: long run: warm-up 120 car-updates (6 steps x 20)")
    assert "measurement 180 car-updates (9 steps x 20)" in err[0]
    assert all(option in err[0] for option in ("--warmup", "--steps", "--length"))

    assert main(["spacetime", *args, "--steps", "5", "--warmup", "3"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith("nasch spacetime: long run: warm-up 30 car-updates (3 steps x 10)")


def test_no_notice_for_a_short_run(capsys, caplog):
    args = ["--vmax", "2", "--p", "0.5", "--length", "1000", "--density", "0.2", "--seed", "1"]
    assert main(["simulate", *args, "--steps", "3000", "--warmup", "3000"]) == 0
    assert main(["spacetime", *args, "--steps", "100"]) == 0
    assert capsys.readouterr().err == ""
    assert not [r for r in caplog.records if r.name.startswith("nasch")]


def test_keyboard_interrupt_is_one_line_and_exit_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sim, "simulate", interrupted)
    code = main(["simulate", "--vmax", "1", "--p", "0.5", "--length", "10", "--cars", "2"])
    assert code == 130
    assert capsys.readouterr().err == "nasch simulate: interrupted\n"


def test_only_caching_commands_say_work_is_kept(monkeypatch, capsys, tmp_path):
    import nasch.cli.sweep

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(nasch.cli.sweep, "run", interrupted)
    assert main(["sweep", "--kind", "mf", "--out", str(tmp_path / "t.csv"), "--serial"]) == 130
    assert capsys.readouterr().err == "nasch sweep: interrupted; finished work is kept\n"


def _lines(stream, out: queue.Queue) -> None:
    for line in stream:
        out.put(line)
    out.put(None)


#: Seconds an interrupted run may take to exit: a guard against a hang, not a speed target.
GUARD_SECONDS = 60.0
#: More car-updates a second than any CPU does (one core does about 10^8 to 10^9).
FASTEST_RATE = 1e10


def test_sigint_stops_a_long_simulate():
    """A warm-up of 2·10^7 steps on a 10^6 ring (four replicas: 1.6·10^13 car-updates) takes
    days; Ctrl-C must end it.

    Not a timing: even at ``FASTEST_RATE`` the run would outlast the guard more than ten times
    over, so an exit with code 130 before the guard is the interrupt's doing, whatever the
    machine's speed or load. (That it comes within a second or two, the chunks being about
    0.5 s, is the chunking's design, tested above with counted calls, not asserted here.)
    """
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    command = [sys.executable, "-m", "nasch.cli", "simulate", "--length", "1000000"]
    command += ["--density", "0.2", "--vmax", "5", "--p", "0.25", "--steps", "10"]
    command += ["--warmup", "20000000"]
    proc = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        # A shell starts background jobs with SIGINT ignored, and Python keeps it ignored:
        # give the child the default disposition, as an interactive terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    lines: queue.Queue = queue.Queue()
    reader = threading.Thread(target=_lines, args=(proc.stderr, lines), daemon=True)
    reader.start()
    try:
        notice = lines.get(timeout=300)  # start-up and, with a cold cache, compiling
        assert notice is not None and "long run: warm-up 1.6e+13 car-updates" in notice
        updates = float(re.search(r"warm-up (\S+) car-updates", notice)[1])
        assert updates / FASTEST_RATE > 10 * GUARD_SECONDS  # only the interrupt ends it in time
        time.sleep(0.5)  # well inside the run
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=GUARD_SECONDS)
        except subprocess.TimeoutExpired:
            pytest.fail(f"simulate still running {GUARD_SECONDS:.0f} s after SIGINT")
    finally:
        proc.kill()
        proc.wait()
        reader.join(timeout=10)
        stdout = proc.stdout.read()
        proc.stdout.close()
        proc.stderr.close()
    rest = []
    while (line := lines.get(timeout=10)) is not None:
        rest.append(line)
    assert code == 130
    assert rest == ["nasch simulate: interrupted\n"]
    assert stdout == ""


def test_sigterm_stops_a_sweep_and_the_next_run_finishes_it(tmp_path, capsys):
    """SIGTERM (a batch system's stop, ``kill``) is handled like Ctrl-C: exit code 143, one
    line, finished points kept, no temporary file left. The next run removes the temporary
    file of a writer killed outright (planted here, half-written) without reading it, and
    finishes: its table equals a fresh run's."""
    from nasch._io import _writer

    # Ten serial simulation points of about 0.2 s each.
    argv = ["sweep", "--kind", "simulate", "--vmax", "2", "--p", "0.5", "--density",
            "0.05:0.95:0.1", "--length", "8000", "--steps", "6000", "--warmup", "500",
            "--replicas", "2", "--serial", "--no-progress"]  # fmt: skip
    out, cache = tmp_path / "t.csv", tmp_path / "t.csv.cache"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "nasch.cli", *argv, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 300  # start-up and, with a cold cache, compiling
        while len(list(cache.glob("*.json"))) < 3 and proc.poll() is None:
            assert time.monotonic() < deadline, "no point was cached"
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 143, stderr
    assert stderr == "nasch sweep: terminated; finished work is kept\n" and stdout == ""
    kept = len(list(cache.glob("*.json")))
    assert 3 <= kept < 10 and not list(cache.glob(".*")) and not out.exists()
    # A writer killed outright (SIGKILL) leaves its temporary file: the next run removes it.
    host = _writer().split("-")[1]
    stale = cache / f".{'0' * 24}.json.{proc.pid}-{host}.abcdefgh.tmp"
    stale.write_text('{"format": 2, "row": {"flow": ')
    capsys.readouterr()
    assert main([*argv, "--out", str(out)]) == 0
    assert f"10 points ({kept} cached, {10 - kept} computed)" in capsys.readouterr().err
    assert not stale.exists() and not list(cache.glob(".*"))
    assert main([*argv, "--out", str(tmp_path / "fresh.csv")]) == 0
    assert _without_seconds(out) == _without_seconds(tmp_path / "fresh.csv")


def _without_seconds(path: Path) -> list[list[str]]:
    """The table's cells as written, less ``seconds`` (a compute time, not reproducible)."""
    import csv

    rows = list(csv.reader(path.read_text().splitlines()))
    drop = rows[0].index("seconds")
    return [row[:drop] + row[drop + 1 :] for row in rows]
