"""``nasch exact`` through ``main([...])``."""

import json

from nasch.cli import main
from nasch.exact import exact_stationary
from nasch.exact.ring_vmax1 import ring_vmax1


def test_exact_json_matches_the_library(capsys):
    assert (
        main(["exact", "--vmax", "2", "--p", "0.5", "--length", "10", "--cars", "3", "--json"]) == 0
    )
    data = json.loads(capsys.readouterr().out)
    ref = exact_stationary(2, 0.5, length=10, cars=3)
    assert data["flow"] == ref.flow and data["g"] == ref.g.tolist()
    for key in (
        "mean_velocity",
        "velocity_distribution",
        "headway_distribution",
        "headway_by_velocity",
        "cluster3_occupation",
        "jam_sizes",
        "residual",
    ):
        assert key in data
    assert data["residual"] <= 1e-12 and data["ordering"] == "R1234"
    assert set(data["cluster3_occupation"]) == {f"{i:03b}" for i in range(8)}


def test_closed_form_fraction_and_ordering(capsys):
    argv = ["exact", "--vmax", "1", "--p", "1/3", "--length", "8", "--cars", "3"]
    assert main([*argv, "--closed-form", "--fraction", "--ordering", "R2341", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    from fractions import Fraction

    ref = ring_vmax1(Fraction(1, 3), length=8, cars=3, fraction=True)
    assert data["flow"] == str(ref.flow) and data["velocity_distribution"] == ["0", "1"]
    # The closed form and the enumeration agree on the same ring.
    assert main([*argv, "--json"]) == 0
    enum = json.loads(capsys.readouterr().out)
    assert abs(enum["flow"] - float(ref.flow)) < 1e-12


def test_errors_are_one_line_with_exit_code_2(capsys):
    argv = ["exact", "--vmax", "3", "--p", "0.5", "--length", "40", "--cars", "20"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "state space too large: at least" in err and "limit is max_states=" in err
    assert err.count("\n") == 1
    assert main(["exact", "--vmax", "2", "--p", "1", "--length", "9", "--cars", "3"]) == 2
    assert "depends on the start" in capsys.readouterr().err
    ok = ["exact", "--vmax", "2", "--p", "1", "--length", "9", "--cars", "3"]
    assert main([*ok, "--initial", "..1..1..1"]) == 0
    assert "0.333333" in capsys.readouterr().out
    assert (
        main(["exact", "--vmax", "2", "--p", "0.5", "--length", "9", "--cars", "3", "--fraction"])
        == 2
    )
    assert "--fraction needs --closed-form" in capsys.readouterr().err
    assert main(["exact", "--vmax", "2", "--p", "x", "--length", "9", "--cars", "3"]) == 2
    assert "p must be a number" in capsys.readouterr().err
