"""The braking law on the command line: --p0, --cruise-control, --p-by-velocity on every
command that takes --p, the law echoed in the JSON, bad laws refused in one line (exit 2)."""

from __future__ import annotations

import json

import pytest

from nasch.cli import main

RING = ["--vmax", "2", "--length", "30", "--density", "0.3", "--seed", "1"]
SIM = ["simulate", *RING, "--steps", "50", "--warmup", "10", "--replicas", "1", "--json"]
EXACT = ["exact", "--vmax", "2", "--length", "7", "--cars", "3", "--json"]


def refused(argv: list[str], capsys) -> str:
    """Run ``nasch argv``: exit code 2, one line on stderr, nothing on stdout; the line."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    return err


def _json(argv, capsys):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(
    ("law", "want"),
    [
        (["--p", "0.1", "--p0", "0.5"], [0.5, 0.1, 0.1]),
        (["--p", "0.1", "--cruise-control"], [0.1, 0.1, 0.0]),
        (["--p", "0.1", "--p0", "0.5", "--cruise-control"], [0.5, 0.1, 0.0]),
        (["--p-by-velocity", "0.5,0.2,0.1"], [0.5, 0.2, 0.1]),
        (["--p-by-velocity", "1/2, 1/5, 0.1"], [0.5, 0.2, 0.1]),
    ],
)
def test_law_options_reach_simulate_and_exact(law, want, capsys):
    assert _json([*SIM, *law], capsys)["p"] == want
    assert _json([*EXACT, *law], capsys)["p"] == want


def test_law_equal_to_nasch_is_nasch(capsys):
    # --p0 equal to --p is the constant law: the same output as --p alone, p one number.
    plain = _json([*SIM, "--p", "0.25"], capsys)
    assert _json([*SIM, "--p", "0.25", "--p0", "0.25"], capsys) == plain
    assert _json([*SIM, "--p-by-velocity", "0.25,0.25,0.25"], capsys) == plain
    assert plain["p"] == 0.25


def test_spacetime_takes_a_law(capsys):
    argv = ["spacetime", *RING, "--steps", "3", "--p", "0.1", "--p0", "1"]
    assert main(argv) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([*SIM, "--p-by-velocity", "0.5,0.1"], "p-by-velocity must have vmax + 1 = 3 values"),
        ([*SIM, "--p-by-velocity", "0.5,0.1,2"], "p-by-velocity[2] must be a number in [0, 1]"),
        ([*SIM, "--p-by-velocity", "0.5,,0.1"], "p-by-velocity[1] must be a number in [0, 1]"),
        ([*SIM, "--p-by-velocity", "0.5,0.1,0.1", "--p0", "0.3"], "--p0 changes the law"),
        ([*SIM, "--p-by-velocity", "0.5,0.1,0.1", "--cruise-control"], "--cruise-control"),
        ([*SIM, "--p", "0.1", "--p-by-velocity", "0.5,0.1,0.1"], "not allowed with argument"),
        ([*SIM, "--p", "0.1", "--p0", "1.5"], "p0 must be a number in [0, 1], got 1.5"),
        ([*SIM, "--p", "0.1", "--p0", "x"], "argument --p0: expected a number"),
        ([*SIM, "--p", "-0.1", "--cruise-control"], "p must be a number in [0, 1], got -0.1"),
        ([*SIM, "--p0", "0.5"], "one of the arguments --p --p-by-velocity is required"),
        (
            [
                *["theory", "mf", "--vmax", "2", "--p", "0.1", "--cruise-control"],
                *["--ordering", "R2341", "--density", "0.2"],
            ],
            "p: mean field in ordering R2341 sees a car's velocity only as min(v + 1, vmax)",
        ),
        (
            ["theory", "pmf", "--vmax", "2", "--p", "0.1", "--cruise-control", "--density", "0.2"],
            "every p_v of a braking law too",
        ),
        (
            ["theory", "comf", "--vmax", "2", "--p-by-velocity", "1,0.1,0.1", "--density", "0.2"],
            "p[0] must be in (0, 1) for COMF",
        ),
        (
            [
                "theory",
                "cluster",
                "--vmax",
                "2",
                "--p",
                "0.1",
                "--cruise-control",
                "--n",
                "2",
                "--density",
                "0.2",
            ],
            "p: the n-cluster approximation in ordering R2341 sees a car's velocity only",
        ),
        (
            [
                "exact",
                "--vmax",
                "1",
                "--p",
                "0.1",
                "--p0",
                "0.5",
                "--length",
                "5",
                "--cars",
                "2",
                "--closed-form",
            ],
            "--closed-form is the NaSch measure",
        ),
        (
            [
                "sweep",
                "--kind",
                "simulate",
                "--serial",
                "--no-progress",
                "--vmax",
                "2",
                "--p-by-velocity",
                "0.5,0.1",
                "--density",
                "0.2",
                "--out",
                "t.csv",
            ],
            "p-by-velocity must have vmax + 1 = 3 values p_0..p_2",
        ),
    ],
)
def test_bad_laws_are_refused_in_one_line(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert message in refused(argv, capsys)
    assert list(tmp_path.iterdir()) == []  # refused before anything is written


@pytest.mark.parametrize(
    ("method", "extra"),
    [
        ("mf", []),
        ("mf", ["--ordering", "R2341"]),
        ("pmf", []),
        ("cluster", ["--n", "3"]),
        ("cluster", ["--n", "2", "--ordering", "R1234", "--cruise-control"]),
    ],
)
def test_theories_run_with_a_law(method, extra, capsys):
    argv = ["theory", method, "--vmax", "2", "--p", "0.1", "--p0", "0.5", "--density", "0.2"]
    row = _json([*argv, *extra, "--json"], capsys)
    want = [0.5, 0.1, 0.0] if "--cruise-control" in extra else [0.5, 0.1, 0.1]
    assert row["p"] == want and 0.0 < row["flow"] < 0.4


def test_help_names_the_law_options(capsys):
    for command in ("simulate", "spacetime", "theory", "exact", "sweep"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        out = capsys.readouterr().out
        assert all(o in out for o in ("--p0", "--cruise-control", "--p-by-velocity")), command


def test_constant_laws_pass_where_only_nasch_is_implemented(capsys, tmp_path):
    # A law that is constant is NaSch: theories, the closed form and sweeps take it.
    mf = ["theory", "mf", "--vmax", "2", "--density", "0.2", "--json"]
    assert _json([*mf, "--p-by-velocity", "0.3,0.3,0.3"], capsys) == _json(
        [*mf, "--p", "0.3"], capsys
    ) | {"seconds": pytest.approx(0, abs=10)}
    out = tmp_path / "t.csv"
    sweep = ["sweep", "--kind", "mf", "--vmax", "2", "--density", "0.2", "--serial"]
    argv = [*sweep, "--no-progress", "--p-by-velocity", "0.3,0.3,0.3", "--out", str(out)]
    assert main(argv) == 0
    assert out.read_text().splitlines()[1].startswith("mf,2,0.3,0.2,")
    closed = ["exact", "--vmax", "1", "--length", "6", "--cars", "2", "--closed-form", "--json"]
    assert _json([*closed, "--p", "0.3", "--p0", "0.3"], capsys) == _json(
        [*closed, "--p", "0.3"], capsys
    ) | {"seconds": pytest.approx(0, abs=10)}
