"""The command line's JSON, recorded before the engine restructuring, must not change.

Monte Carlo outputs must be bit-identical for the same seed (the same random numbers drive
the same updates, whatever the code layout); theory outputs are compared to 1e-11, since a
different continuation path may end a converged solve at another last digit. One recorded
difference is intended: every theory now cuts its geometric tails by one rule
(``nasch.theory._markov.geometric_tail``), where the methods used different off-by-one rules,
so a theory's distribution may be longer or shorter than recorded by terms below
:data:`TAIL_TERM`; those terms are checked, not ignored.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cases import CASES, OUTPUTS, run_case, spacetime_rows

RECORDED = json.loads(OUTPUTS.read_text())
#: Fields that are not results: a measured wall time, and the solver's iteration count (COMF
#: used to count only its second, polishing call; the one density walk counts the whole solve).
WALL_TIME = {"seconds", "iterations"}
#: Largest term a theory distribution may gain or lose at its tail (the unified cut-off).
TAIL_TERM = 1e-16


def _close(a, b, path="", tails=False) -> None:
    """Same structure; numbers equal to 1e-11 (absolute and relative).

    ``tails``: lists of numbers may differ in length by trailing terms below ``TAIL_TERM``.
    """
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), path
        for key in set(a) - WALL_TIME:
            _close(a[key], b[key], f"{path}.{key}", tails)
    elif isinstance(a, list):
        assert isinstance(b, list), path
        if tails and a and b and all(isinstance(x, float) for x in a + b):
            n = min(len(a), len(b))
            assert all(abs(x) < TAIL_TERM for x in a[n:] + b[n:]), (path, len(a), len(b))
            a, b = a[:n], b[:n]
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]", tails)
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
    _close(RECORDED[name], run_case(CASES[name]), tails=True)


def test_spacetime_is_bit_identical():
    assert spacetime_rows() == RECORDED["spacetime"]
