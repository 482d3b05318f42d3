"""``--update random-sequential`` through ``main([...])``: simulate, spacetime and exact."""

from __future__ import annotations

import json

from nasch.cli import main


def test_simulate_passes_the_exact_vmax1_check(capsys):
    # vmax = 1, L = 20, N = 7, p = 0.5: f = (1 - p) N (L - N) / (L (L - 1)); K = 4, seed 3.
    args = ["simulate", "--vmax", "1", "--p", "0.5", "--length", "20", "--cars", "7",
            "--steps", "20000", "--warmup", "500", "--replicas", "16", "--seed", "3",
            "--update", "random-sequential", "--json"]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["update"] == "random-sequential" and data["time_headway"] is None
    exact = 0.5 * 7 * 13 / (20 * 19)
    assert abs(data["flow"]["value"] - exact) < 4 * data["flow"]["stderr"]


def test_spacetime_and_exact(capsys):
    args = ["spacetime", "--vmax", "2", "--p", "0.5", "--length", "12", "--cars", "4",
            "--steps", "5", "--seed", "1", "--update", "random-sequential"]  # fmt: skip
    assert main(args) == 0
    rows = capsys.readouterr().out.split()
    assert len(rows) == 5 and all(sum(ch != "." for ch in r) == 4 for r in rows)
    args = ["exact", "--vmax", "1", "--p", "1/2", "--length", "6", "--cars", "3", "--json",
            "--update", "random-sequential"]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["update"] == "random-sequential"
    assert abs(data["flow"] - 0.5 * 3 * 3 / 30) < 1e-12


def test_bad_update_is_one_line_with_exit_code_2(capsys):
    args = ["simulate", "--vmax", "1", "--p", "0.5", "--length", "20", "--cars", "7",
            "--update", "sequential"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "update must be one of parallel, random-sequential" in err
