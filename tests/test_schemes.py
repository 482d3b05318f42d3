"""The table of update schemes, and everything that reads it."""

from __future__ import annotations

import pytest

from nasch import ParameterError
from nasch._schemes import UPDATE_SCHEMES, UPDATES, check_update, update_help
from nasch.cli import build_parser
from nasch.engine.update import SCHEMES as KERNELS


def test_every_scheme_has_a_kernel_and_every_kernel_a_scheme():
    assert set(UPDATE_SCHEMES) == set(KERNELS)
    assert UPDATES[0] == "parallel"  # the default of every run and command


@pytest.mark.parametrize("update", UPDATES)
def test_each_scheme_passes_with_r1234(update):
    assert check_update(update) == update


def test_r2341_needs_a_common_acceleration():
    assert check_update("parallel", "R2341") == "parallel"
    with pytest.raises(ParameterError, match=r"ordering='R2341' needs update='parallel'"):
        check_update("random-sequential", "R2341")


@pytest.mark.parametrize("bad", ["serial", "", None, 1])
def test_an_unknown_scheme_names_every_scheme(bad):
    with pytest.raises(ParameterError, match=r"update must be one of parallel, random-sequential"):
        check_update(bad)


@pytest.mark.parametrize("command", ["simulate", "exact", "spacetime"])
def test_the_command_line_offers_every_scheme_with_the_table_default(command):
    args = build_parser().parse_args([command, "--vmax", "1", "--p", "0.5", "--length", "5"])
    assert args.update == UPDATES[0]
    for name in UPDATES:
        assert name in update_help()


@pytest.mark.parametrize("where", ["simulate", "exact"])
def test_the_runs_and_the_enumeration_refuse_alike(where):
    from nasch.exact import exact_stationary
    from nasch.simulate import simulate

    with pytest.raises(ParameterError) as got:
        if where == "simulate":
            simulate(1, 0.5, length=10, cars=3, steps=10, update="random-sequential",
                     ordering="R2341")  # fmt: skip
        else:
            exact_stationary(1, 0.5, length=6, cars=3, update="random-sequential",
                             ordering="R2341")  # fmt: skip
    with pytest.raises(ParameterError) as want:
        check_update("random-sequential", "R2341")
    assert str(got.value) == str(want.value)
