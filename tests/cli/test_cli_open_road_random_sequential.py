"""``nasch exact --boundary open --update random-sequential`` through ``main([...])``."""

from __future__ import annotations

import json

from nasch.cli import main
from nasch.exact.open_road import open_road_exact

RS = "random-sequential"


def test_cli_random_sequential_open_road(capsys):
    road = ["--boundary", "open", "--update", RS, "--vmax", "1", "--p", "0.25", "--alpha", "0.5",
            "--beta", "0.5", "--length", "8"]  # fmt: skip
    assert main(["exact", *road, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = open_road_exact(1, 0.25, alpha=0.5, beta=0.5, length=8, update=RS)
    assert data["update"] == RS and data["current"] == ref.current
    assert data["density_profile"] == ref.density_profile.tolist()
    assert data["states"] == 3**8


def test_simulate_matches_exact_within_four_standard_errors(capsys):
    # The two commands a user would compare, vmax = 2: every estimate of the Monte Carlo
    # within 4 of its standard errors of the enumeration of the same chain.
    road = ["--boundary", "open", "--update", RS, "--vmax", "2", "--p", "0.25", "--alpha", "0.7",
            "--beta", "0.5", "--length", "6"]  # fmt: skip
    assert main(["exact", *road, "--json"]) == 0
    exact = json.loads(capsys.readouterr().out)
    sim = ["simulate", *road, "--steps", "40000", "--warmup", "2000", "--replicas", "8",
           "--seed", "17", "--sample-every", "1", "--json"]  # fmt: skip
    assert main(sim) == 0
    mc = json.loads(capsys.readouterr().out)
    for key in ("current", "entry_current", "bulk_density"):
        assert abs(mc[key]["value"] - exact["current" if key == "entry_current" else key]) < (
            4 * mc[key]["stderr"]
        ), key
    for m, e in zip(mc["density_profile"], exact["density_profile"], strict=True):
        assert abs(m["value"] - e) < 4 * m["stderr"]
    assert mc["current"]["stderr"] < 2e-3  # the comparison has power
