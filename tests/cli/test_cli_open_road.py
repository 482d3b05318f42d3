"""``nasch simulate/exact --boundary open`` through ``main([...])``."""

from __future__ import annotations

import json

import pytest

from nasch.cli import main
from nasch.exact.open_road import open_road_exact
from nasch.open_road import simulate_open_road
from nasch.road import BOUNDARIES

ROAD = ["--boundary", "open", "--alpha", "0.6", "--beta", "0.4", "--vmax", "2", "--p", "0.25",
        "--length", "6"]  # fmt: skip
SIM = ["simulate", *ROAD, "--steps", "400", "--warmup", "100", "--replicas", "2", "--seed", "3"]


def test_simulate_json(capsys):
    assert main([*SIM, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["boundary"] == "open" and data["alpha"] == 0.6 and data["seed"] == 3
    assert set(data["current"]) == {"value", "stderr"}
    assert len(data["density_profile"]) == 6 and len(data["velocity_profile"]) == 6
    assert {"bulk_density", "time_headway", "drift", "entry_current"} <= set(data)


def test_simulate_table(capsys):
    assert main(SIM) == 0
    out = capsys.readouterr().out
    for key in ("current", "bulk_density", "density_profile", "velocity_profile", "±"):
        assert key in out


def test_exact_json_is_the_library(capsys):
    assert main(["exact", *ROAD, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = open_road_exact(2, 0.25, alpha=0.6, beta=0.4, length=6)
    assert data["current"] == ref.current and data["bulk_density"] == ref.bulk_density
    assert data["density_profile"] == ref.density_profile.tolist()
    assert len(data["velocity_profile"]) == 6
    assert main(["exact", *ROAD]) == 0
    assert "velocity_profile" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("command", "change", "name"),
    [
        ("simulate", ["--alpha", "1.5"], "alpha"),
        ("simulate", ["--beta", "-0.2"], "beta"),
        ("exact", ["--alpha", "2"], "alpha"),
        ("simulate", ["--length", "2"], "length"),
        ("exact", ["--length", "2"], "length"),
        ("simulate", ["--observables", "flow,jams"], "observables"),
        ("simulate", ["--density", "0.3"], "density"),
        ("simulate", ["--ordering", "R2341"], "ordering"),
        ("simulate", ["--update", "bogus"], "update"),  # random-sequential runs (below)
        ("exact", ["--cars", "3"], "cars"),
        ("exact", ["--closed-form"], "closed_form"),
        ("simulate", ["--boundary", "wall"], "boundary"),
    ],
)
def test_bad_input_is_one_line_naming_the_parameter(command, change, name, capsys):
    args = [*(SIM if command == "simulate" else ["exact", *ROAD])]
    for flag, value in zip(change[::2], [*change[1::2], None], strict=False):
        if flag in args and value is not None:
            args[args.index(flag) + 1] = value
        else:
            args += [flag] if value is None else [flag, value]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and name in err and "error" in err


def test_alpha_on_a_ring_is_an_error(capsys):
    ring = ["simulate", "--vmax", "1", "--p", "0.5", "--length", "20", "--density", "0.3",
            "--steps", "10", "--alpha", "0.5"]  # fmt: skip
    assert main(ring) == 2
    assert "alpha" in capsys.readouterr().err
    assert main(["exact", "--vmax", "1", "--p", "0.5", "--length", "6"]) == 2
    assert "cars" in capsys.readouterr().err


def test_a_braking_law_on_an_open_road(capsys):
    road = ["--boundary", "open", "--alpha", "0.6", "--beta", "0.4", "--vmax", "2",
            "--length", "5"]  # fmt: skip
    run = ["--steps", "400", "--warmup", "100", "--replicas", "2", "--seed", "3", "--json"]
    assert main(["exact", *road, "--p", "0.25", "--p0", "0.6", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = open_road_exact(2, (0.6, 0.25, 0.25), alpha=0.6, beta=0.4, length=5)
    assert data["p"] == [0.6, 0.25, 0.25] and data["current"] == ref.current
    assert main(["simulate", *road, "--p", "0.25", "--p0", "0.6", *run]) == 0
    assert json.loads(capsys.readouterr().out)["p"] == [0.6, 0.25, 0.25]
    assert main(["simulate", *road, "--p-by-velocity", "0.3,0.3,0", *run]) == 0
    assert json.loads(capsys.readouterr().out)["p"] == [0.3, 0.3, 0.0]
    assert main(["simulate", *road, "--p-by-velocity", "0.3,0.3", *run]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "p-by-velocity" in err


@pytest.mark.parametrize("command", ["simulate", "exact"])
def test_ring_only_options_are_options_of_the_parser_with_its_defaults(command, capsys):
    """The open road's check reads each ring-only option's default from its declaration, so a
    changed default cannot turn into a false refusal; an option left at its default, or given
    as its default, is accepted on an open road."""
    from nasch.cli import build_parser
    from nasch.cli._open import RING_ONLY

    # Nothing ring-only given: every one of them holds its declared default.
    args = vars(build_parser().parse_args([command, "--vmax", "1", "--p", "0.5", "--length", "5"]))
    assert set(RING_ONLY[command]) <= set(args)  # a renamed option fails here
    assert args["ring_only_defaults"] == {d: args[d] for d in RING_ONLY[command]}
    base = SIM if command == "simulate" else ["exact", *ROAD]
    assert main([*base, "--ordering", "R1234", "--update", "parallel", "--json"]) == 0
    capsys.readouterr()


def test_simulate_random_sequential_json_is_the_library(capsys):
    args = [*SIM, "--update", "random-sequential", "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    i = SIM.index
    ref = simulate_open_road(
        2, 0.25, alpha=0.6, beta=0.4, length=6, steps=int(SIM[i("--steps") + 1]),
        warmup=int(SIM[i("--warmup") + 1]), replicas=int(SIM[i("--replicas") + 1]),
        seed=int(SIM[i("--seed") + 1]), update="random-sequential",
    )  # fmt: skip
    assert data["update"] == "random-sequential"
    assert data["current"] == ref.current.to_json() and data["time_headway"] is None


@pytest.mark.parametrize("command", ["simulate", "exact"])
def test_boundary_help_reads_the_table(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for name, summary in BOUNDARIES.items():
        assert f"{name}" in out and " ".join(summary.split()) in out
    assert "ring (default)" in out
