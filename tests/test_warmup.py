"""``nasch.warmup`` and ``nasch warmup``: compile ahead, then load from the cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from nasch import ParameterError, warmup
from nasch._warmup import KERNELS, kernels_for_point
from nasch.cli import main

VDR = [0.5, 0.1, 0.1]


@pytest.mark.parametrize(
    ("kind", "p", "options", "want"),
    [
        ("simulate", 0.25, {}, ("simulate",)),
        ("simulate", 0.25, {"braking": tuple(VDR)}, ("simulate-law",)),
        ("simulate", 0.25, {"braking": (0.3, 0.3, 0.3)}, ("simulate",)),  # constant: NaSch
        ("simulate", 0.25, {"update": "random-sequential"}, ("simulate-random-sequential",)),
        ("simulate", 0.25, {"observables": ("flow", "clusters")}, ("simulate-cells",)),
        (
            "simulate",
            0.25,
            {"braking": tuple(VDR), "observables": ("correlation",)},
            ("simulate-law-cells",),
        ),
        ("lifetime", 0.25, {"braking": tuple(VDR)}, ("lifetime-law",)),
        ("open", 0.25, {"alpha": 0.5, "beta": 0.5}, ("open-road",)),
        ("open", tuple(VDR), {"alpha": 0.5, "beta": 0.5}, ("open-road-law",)),
        (
            "open",
            0.25,
            {"alpha": 0.5, "beta": 0.5, "update": "random-sequential"},
            ("open-road-random-sequential",),
        ),
        ("cluster", 0.25, {"n": 3}, ("cluster",)),
        ("mf", 0.25, {}, ()),
        ("simulate", 0.25, {"braking": (2.0, 0.1, 0.1)}, ()),  # a bad law: the point says so
    ],
)
def test_each_point_kind_names_the_kernels_it_runs(kind, p, options, want):
    assert tuple(kernels_for_point(kind, 2, p, options)) == want
    assert all(name in KERNELS for name in want)


def test_bad_names_and_jobs_are_refused_in_one_line():
    with pytest.raises(ParameterError, match=r"kernels must be among simulate, .*got bogus"):
        warmup(["simulate", "bogus"])
    with pytest.raises(ParameterError, match=r"jobs must be an integer in 1\.\.64, got 0"):
        warmup(jobs=0)


def test_the_command_reports_every_group_and_a_summary(capsys):
    assert main(["warmup", "--kernels", "spacetime,lifetime", "--jobs", "1"]) == 0
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("nasch warmup: [1/2] spacetime: ")
    assert lines[1].startswith("nasch warmup: [2/2] lifetime: ")
    assert out.startswith("2 kernel groups ready (")
    assert main(["warmup", "--kernels", "spacetime", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["warmup", "--kernels", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "kernels must be among" in err


def test_worker_processes_fill_the_cache_that_a_later_run_loads(tmp_path):
    """Two groups compiled side by side in two processes on a fresh numba cache; a second
    warm-up finds both there, and a simulation then compiles nothing."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NASCH_COMPILE_NOTICE="1")
    script = (
        "import json, nasch; "
        "r = nasch.warmup(['spacetime', 'lifetime'], jobs=2); "
        "print(json.dumps([[x.name, x.compiled] for x in r]))"
    )

    def run(code):
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)  # fmt: skip
        return out

    first = run(script)
    assert json.loads(first.stdout) == [["spacetime", True], ["lifetime", True]]
    assert first.stderr == ""  # the workers' own notices are off; the caller reports
    assert json.loads(run(script).stdout) == [["spacetime", False], ["lifetime", False]]
    later = run("from nasch.simulate import spacetime; spacetime(2, 0.3, length=9, cars=3)")
    assert "compiling" not in later.stderr
