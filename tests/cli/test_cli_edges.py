"""The command line's remaining paths: helpers, warnings, interrupts (Ctrl-C, SIGTERM),
``python -m``, stdout that cannot be written, and output paths that are broken symlinks."""

from __future__ import annotations

import argparse
import errno
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from nasch import ParameterError
from nasch.cli import main
from nasch.cli._common import number, parse_densities, print_json
from nasch.cli.sweep import options_from_args


def test_parse_densities():
    assert parse_densities("0.1:0.3:0.1") == [0.1, 0.2, 0.3]
    assert parse_densities("0.2, 0.4,") == [0.2, 0.4]
    with pytest.raises(ParameterError, match=r"^density range step must be > 0, got 0.0"):
        parse_densities("0.1:0.5:0")
    with pytest.raises(ParameterError, match=r"^density must be a number, a list"):
        parse_densities("0.1:0.5")


def test_print_json_converts_numpy_and_refuses_the_rest(capsys):
    print_json({"a": np.arange(2), "b": np.float32(0.5), "c": np.int64(3)})
    assert json.loads(capsys.readouterr().out) == {"a": [0, 1], "b": 0.5, "c": 3}
    with pytest.raises(TypeError, match="not JSON serialisable: object"):
        print_json({"x": object()})


def test_number():
    assert number("1e-3") == 0.001
    with pytest.raises(argparse.ArgumentTypeError, match="expected a number, got 'half'"):
        number("half")


def _sweep_args(*option: str, **given) -> argparse.Namespace:
    names = ("n", "ordering", "length", "steps", "warmup", "replicas", "init")
    return argparse.Namespace(**{k: given.get(k) for k in names}, option=list(option))


def test_sweep_options_keep_types():
    args = _sweep_args("tol=1e-9", "max_iter=20", "progress=false", "x = y ", n=3, warmup=0)
    assert options_from_args(args) == {
        "n": 3, "warmup": 0, "tol": 1e-9, "max_iter": 20, "progress": False, "x": "y"
    }  # fmt: skip
    with pytest.raises(ParameterError, match=r"^--option must be NAME=VALUE, got 'tol'"):
        options_from_args(_sweep_args("tol"))
    with pytest.raises(ParameterError, match=r"^--option must be NAME=VALUE"):
        options_from_args(_sweep_args("=3"))


def test_sweep_bad_vmax_list_is_one_line(capsys, tmp_path):
    argv = ["sweep", "--kind", "mf", "--vmax", "1,x", "--out", str(tmp_path / "t.csv")]
    assert main([*argv, "--serial", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "vmax must be an integer or a comma list, got '1,x'" in err and err.count("\n") == 1


def test_simulate_needs_a_length_for_a_named_start(capsys):
    assert main(["simulate", "--vmax", "1", "--p", "0.5", "--cars", "3"]) == 2
    assert "length must be given (--length" in capsys.readouterr().err


def test_simulate_prints_drift_warnings(capsys):
    # A megajam start with no warm-up drifts: the result warns, the command says so on stderr.
    argv = ["simulate", "--vmax", "5", "--p", "0.5", "--length", "400", "--cars", "100",
            "--init", "megajam", "--warmup", "0", "--steps", "200", "--replicas", "2",
            "--seed", "1", "--json"]  # fmt: skip
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "nasch simulate: warning:" in captured.err and json.loads(captured.out)


def test_theory_needs_a_density(capsys):
    assert main(["theory", "mf", "--vmax", "1", "--p", "0.5", "--density", ","]) == 2
    assert "density must name at least one value" in capsys.readouterr().err


def test_exact_closed_form_needs_vmax1_and_table_shortens_lists(capsys):
    argv = ["exact", "--vmax", "2", "--p", "0.5", "--length", "6", "--cars", "2"]
    assert main([*argv, "--closed-form"]) == 2
    assert "--closed-form needs vmax=1, got vmax=2" in capsys.readouterr().err
    argv = ["exact", "--vmax", "1", "--p", "0.5", "--length", "30", "--cars", "3"]
    assert main([*argv, "--closed-form"]) == 0
    out = capsys.readouterr().out
    assert "headway_distribution" in out and "'...'" in out


def test_interrupt_is_exit_130_and_one_line(capsys, monkeypatch):
    import nasch.simulate

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(nasch.simulate, "spacetime", interrupted)
    assert main(["spacetime", "--vmax", "1", "--p", "0.5", "--length", "5", "--cars", "1"]) == 130
    assert capsys.readouterr().err == "nasch spacetime: interrupted\n"  # it keeps no work


def test_python_dash_m():
    out = subprocess.run(
        [sys.executable, "-m", "nasch.cli", "spacetime", "--vmax", "1", "--p", "1",
         "--init", "1.", "--steps", "2"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert out.stdout.split() == ["1.", "0."]  # at p=1 the lone car brakes to a stop


def test_a_closed_pipe_on_stdout_ends_quietly():
    # ``nasch ... --json | head -1``: the reader leaves early; no traceback on stderr.
    import subprocess
    import sys

    # 999 records, about 16 MB: far more than a pipe holds, so the writer meets the closed end.
    cmd = (
        f"{sys.executable} -m nasch.cli theory mf --vmax 2 --p 0.5 "
        "--density 0.001:0.999:0.001 --json | head -1"
    )
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "["
    assert "Traceback" not in out.stderr and "BrokenPipe" not in out.stderr, out.stderr


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("density", ["0.2", "0.1:0.9:0.1"], ids=["at-exit", "mid-write"])
def test_stdout_on_a_full_device_is_one_line_and_exit_1(density):
    """One record stays in stdout's buffer until the final flush; nine (about 150 kB) fill it
    while the JSON is written. Either way: one line naming stdout and the errno, no second
    message from the interpreter's own flush at exit."""
    cmd = [sys.executable, "-m", "nasch.cli", "theory", "mf", "--vmax", "2", "--p", "0.5",
           "--density", density, "--json"]  # fmt: skip
    with open("/dev/full", "w") as full:
        out = subprocess.run(cmd, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert out.returncode == 1
    assert out.stderr == (
        "nasch theory: error: cannot write stdout: No space left on device (ENOSPC)\n"
    )


SWEEP = ["sweep", "--kind", "mf", "--vmax", "1", "--density", "0.2", "--serial", "--no-progress"]
SPACETIME = ["spacetime", "--vmax", "1", "--p", "0.5", "--length", "5", "--cars", "1"]

#: Where the broken link is (its name) and the command line that meets it there.
LINK_CASES = {
    "sweep --out": ("t.csv", lambda d, link: [*SWEEP, "--out", str(link)]),
    "sweep --cache-dir": (
        "c",
        lambda d, link: [*SWEEP, "--out", str(d / "t.csv"), "--cache-dir", str(link)],
    ),
    "sweep, a parent of --out": ("sub", lambda d, link: [*SWEEP, "--out", str(link / "t.csv")]),
    "reproduce --out": ("report", lambda d, link: ["reproduce", "--tiny", "--out", str(link)]),
    "spacetime --out": ("st.png", lambda d, link: [*SPACETIME, "--out", str(link)]),
}


@pytest.mark.parametrize("kind", ["dangling", "loop"])
@pytest.mark.parametrize("case", LINK_CASES)
def test_a_broken_symlink_as_an_output_path_is_refused_before_the_run(tmp_path, capsys, kind, case):
    """Refused, not followed: a dangling link's target is most often a directory that is gone
    (a disk not mounted), and a file created there would be one nobody looks for."""
    name, argv = LINK_CASES[case]
    link = tmp_path / name
    link.symlink_to(tmp_path / "gone" if kind == "dangling" else link)
    assert main(argv(tmp_path, link)) == 2
    err = capsys.readouterr().err
    why = "which does not exist" if kind == "dangling" else "is a symlink loop"
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert "cannot be written" in err and f"{str(link)!r}" in err and why in err, err
    assert [p.name for p in tmp_path.iterdir()] == [name]  # nothing created, not even "gone"


def test_an_out_that_is_a_symlink_to_a_file_is_written_through(tmp_path, capsys):
    target = tmp_path / "data" / "table.csv"
    target.parent.mkdir()
    target.write_text("an earlier table")
    link = tmp_path / "t.csv"
    link.symlink_to(target)
    assert main([*SWEEP, "--out", str(link)]) == 0
    assert link.is_symlink() and link.resolve() == target
    assert target.read_text().startswith("kind,vmax,p,density")


def test_a_full_disk_under_spacetime_out_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    out = tmp_path / "st.png"
    monkeypatch.setattr(os, "fsync", full)
    assert main([*SPACETIME, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err == f"nasch spacetime: error: cannot write {out}: No space left on device (ENOSPC)\n"
    assert list(tmp_path.iterdir()) == []  # no image, no temporary file


def test_sigterm_is_exit_143_one_line_and_the_handler_is_restored(capsys, monkeypatch):
    import nasch.cli.sweep

    def terminated(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here, in the main thread
        raise AssertionError("SIGTERM did not stop the command")

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(nasch.cli.sweep, "run", terminated)
    assert main([*SWEEP, "--out", "t.csv"]) == 143
    assert capsys.readouterr().err == "nasch sweep: terminated; finished work is kept\n"
    assert signal.getsignal(signal.SIGTERM) is before
    # A caller that ignores SIGTERM keeps it ignored.
    monkeypatch.setattr(nasch.cli.sweep, "run", lambda args: signal.getsignal(signal.SIGTERM))
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        assert main([*SWEEP, "--out", "t.csv"]) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_quiet_sweep_prints_nothing_but_writes_the_table(tmp_path, capsys):
    argv = ["sweep", "--kind", "mf", "--vmax", "1", "--p", "0.5", "--density", "0.2,0.4"]
    out = tmp_path / "t.csv"
    assert main([*argv, "--serial", "--out", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert len(out.read_text().splitlines()) == 3
    # Without --quiet the same run (now cached) says what it did.
    assert main([*argv, "--serial", "--out", str(out)]) == 0
    assert "2 points (2 cached, 0 computed)" in capsys.readouterr().err
