"""``nasch theory`` through ``main([...])``: JSON keys, lists and ranges, errors."""

import json

import numpy as np
import pytest

from nasch.cli import main
from nasch.theory import cluster, comf, exact_vmax1, mean_field, paradisical_mean_field

KEYS = {"flow", "g", "velocity_distribution", "residual", "iterations", "seconds"}


def _run(capsys, *argv):
    assert main(["theory", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(
    ("method", "func", "vmax"),
    [("mf", mean_field, 2), ("pmf", paradisical_mean_field, 2), ("comf", comf, 2),
     ("exact", exact_vmax1, 1)],
)  # fmt: skip
def test_json_record_matches_the_library(capsys, method, func, vmax):
    data = _run(capsys, method, "--vmax", str(vmax), "--p", "0.5", "--density", "0.2")
    assert KEYS <= set(data) and len(data["g"]) == vmax + 1
    lib = func(vmax, 0.5, 0.2)
    assert data["flow"] == pytest.approx(lib.flow, abs=1e-12)
    assert np.allclose(data["g"], lib.g, atol=1e-12, rtol=0)
    assert data["residual"] <= 1e-10
    assert set(data["cluster3_occupation"]) == {f"{i:03b}" for i in range(8)}


def test_cluster_dispatches_n_and_ordering(capsys):
    data = _run(capsys, "cluster", "--vmax", "2", "--p", "0.5", "--density", "0.3", "--n", "3")
    assert data["flow"] == pytest.approx(cluster(2, 0.5, 0.3, n=3).flow, abs=1e-12)
    assert set(data["cluster3_occupation"]) == {f"{i:03b}" for i in range(8)}
    data = _run(
        capsys, "mf", "--vmax", "2", "--p", "0.5", "--density", "0.3", "--ordering", "R2341"
    )
    assert data["ordering"] == "R2341" and data["velocity_distribution"][0] == 0.0


def test_lists_and_ranges_give_one_record_per_density(capsys):
    data = _run(capsys, "mf", "--vmax", "2", "--p", "0.5", "--density", "0.1,0.2,0.3")
    assert [r["density"] for r in data] == [0.1, 0.2, 0.3]
    data = _run(capsys, "comf", "--vmax", "1", "--p", "0.5", "--density", "0.05:0.95:0.05")
    assert len(data) == 19
    exact = exact_vmax1(1, 0.5, [r["density"] for r in data])
    assert max(abs(r["flow"] - e.flow) for r, e in zip(data, exact, strict=True)) < 1e-10
    data = _run(capsys, "mf", "--vmax", "1", "--p", "0.5", "--density", "0.3,")
    assert isinstance(data, list) and len(data) == 1


def test_table_output(capsys):
    assert main(["theory", "mf", "--vmax", "2", "--p", "0.5", "--density", "0.2,0.4"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].split()[:5] == ["density", "flow", "g0", "g1", "g2"]
    assert len(out) == 4 and out[2].split()[0] == "0.2000"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["exact", "--vmax", "2", "--p", "0.5", "--density", "0.2"], "vmax must be 1"),
        (["mf", "--vmax", "2", "--p", "0.5", "--density", "0.2", "--n", "3"], "only to method"),
        (["mf", "--vmax", "2", "--p", "1.5", "--density", "0.2"], "p must"),
        (["mf", "--vmax", "2", "--p", "0.5", "--density", "x"], "density must"),
        (["comf", "--vmax", "2", "--p", "0.0", "--density", "0.2"], "p must be in"),
        (["mf", "--vmax", "2", "--p", "0.5", "--density", "1.5"], "density must"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(capsys, argv, message):
    assert main(["theory", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_solver_that_does_not_converge_is_one_line_and_exit_1(monkeypatch, capsys):
    from nasch.theory import _mean_field
    from nasch.theory._solve import ConvergenceError, SolveReport

    def fail(*args, **kwargs):
        report = SolveReport(residual=1.0, iterations=50, seconds=0.0, converged=False)
        raise ConvergenceError("residual 1 after 50 iterations", report)

    monkeypatch.setattr(_mean_field, "mean_field", fail)
    code = main(["theory", "mf", "--vmax", "2", "--p", "0.5", "--density", "0.3"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "Traceback" not in err
    assert "did not converge" in err
