"""The command line's remaining paths: helpers, warnings, interrupts and ``python -m``."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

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
