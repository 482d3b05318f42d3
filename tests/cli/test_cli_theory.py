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


def test_exact_correlations_only_when_asked(capsys):
    argv = ("exact", "--vmax", "1", "--p", "0.5", "--density", "0.2")
    data = _run(capsys, *argv)
    assert "correlation" not in data and "correlation_length" not in data
    plain = set(data)
    data = _run(capsys, *argv, "--correlation-range", "6")
    assert set(data) - plain == {"correlation", "correlation_length"}


@pytest.mark.parametrize(("p", "c"), [(0.5, 0.2), (0.25, 0.5), (0.75, 0.7), (0.1, 0.4)])
def test_exact_correlations_against_the_closed_form(capsys, p, c):
    # Closed form of the Markov measure: C(r) = c d mu^r with mu = 1 - y/(c d), y = P(1,0)
    # from q y^2 - y + c d = 0, and xi = -1/ln|mu|; computed here from the quadratic.
    q, d = 1 - p, 1 - c
    y = (1 - np.sqrt(1 - 4 * q * c * d)) / (2 * q)
    mu = 1 - y / (c * d)
    data = _run(
        capsys, "exact", "--vmax", "1", "--p", str(p), "--density", str(c),
        "--correlation-range", "12",
    )  # fmt: skip
    assert len(data["correlation"]) == 13
    assert np.max(np.abs(np.array(data["correlation"]) - c * d * mu ** np.arange(13))) < 1e-13
    assert data["correlation_length"] == pytest.approx(-1 / np.log(abs(mu)), rel=1e-12)


def test_exact_correlations_lists_range_zero_and_the_infinite_length(capsys):
    data = _run(
        capsys, "exact", "--vmax", "1", "--p", "0.5", "--density", "0.2,0.5",
        "--correlation-range", "0",
    )  # fmt: skip
    assert [len(r["correlation"]) for r in data] == [1, 1]
    assert [r["correlation"][0] for r in data] == pytest.approx([0.16, 0.25], abs=1e-15)
    # p = 0, c = 1/2: cars and gaps alternate, C(r) = (-1)^r / 4 and xi is infinite (null).
    data = _run(
        capsys, "exact", "--vmax", "1", "--p", "0", "--density", "0.5",
        "--correlation-range", "3",
    )  # fmt: skip
    assert data["correlation_length"] is None
    assert data["correlation"] == pytest.approx([0.25, -0.25, 0.25, -0.25], abs=1e-15)
    assert main(["theory", "exact", "--vmax", "1", "--p", "0.5", "--density", "0.2,0.5",
                 "--correlation-range", "2"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "xi=0.426953" in out and "xi=0.567296" in out


def test_correlation_range_is_for_exact_only(capsys):
    argv = ["theory", "mf", "--vmax", "1", "--p", "0.5", "--density", "0.2"]
    assert main([*argv, "--correlation-range", "3"]) == 2
    assert "only to method exact" in capsys.readouterr().err


def test_pmf_goe_option(capsys):
    out = _run(capsys, "pmf", "--vmax", "2", "--p", "0.5", "--density", "0.5", "--goe", "n-step")
    assert out["flow"] == paradisical_mean_field(2, 0.5, 0.5, goe="n-step").flow
    assert out["flow"] != paradisical_mean_field(2, 0.5, 0.5).flow
    plain = _run(capsys, "pmf", "--vmax", "2", "--p", "0.5", "--density", "0.5")
    assert plain == {**plain, "flow": paradisical_mean_field(2, 0.5, 0.5).flow}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["pmf", "--goe", "two-step"], "goe must be one of one-step, n-step"),
        (["mf", "--goe", "n-step"], "goe applies only to method pmf"),
    ],
)
def test_pmf_goe_errors(capsys, argv, message):
    assert main(["theory", *argv, "--vmax", "2", "--p", "0.5", "--density", "0.3"]) == 2
    assert message in capsys.readouterr().err
