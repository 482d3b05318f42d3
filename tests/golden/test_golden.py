"""The command line's JSON, recorded before the engine restructuring, must not change.

Monte Carlo outputs must be bit-identical for the same seed (the same random numbers drive
the same updates, whatever the code layout); theory outputs are compared to 1e-11, since a
different continuation path may end a converged solve at another last digit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cases import CASES, OUTPUTS, run_case, spacetime_rows

RECORDED = json.loads(OUTPUTS.read_text())
#: Fields that hold a measured wall time, not a result.
WALL_TIME = {"seconds"}


def _close(a, b, path="") -> None:
    """Same structure; numbers equal to 1e-11 (absolute and relative)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), path
        for key in set(a) - WALL_TIME:
            _close(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(b, str):
        assert np.isclose(a, b, rtol=1e-11, atol=1e-11), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.mark.parametrize("name", [n for n in CASES if not n.startswith("theory")])
def test_monte_carlo_and_exact_output_is_bit_identical(name):
    got = run_case(CASES[name])
    if name.startswith("sim"):
        assert got == RECORDED[name]
    else:
        _close(RECORDED[name], got)


@pytest.mark.parametrize("name", [n for n in CASES if n.startswith("theory")])
def test_theory_output_is_unchanged(name):
    _close(RECORDED[name], run_case(CASES[name]))


def test_spacetime_is_bit_identical():
    assert spacetime_rows() == RECORDED["spacetime"]
