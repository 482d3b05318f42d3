"""The parameter object and the shared validators: every bad value names its parameter."""

import math

import numpy as np
import pytest

from nasch import ParameterError, Params
from nasch.params import (
    check_bool,
    check_density,
    check_int,
    check_int_array,
    check_ordering,
    check_p,
    check_vmax,
)


def test_from_density_rounds_and_reports():
    params = Params.from_density(vmax=2, p=0.5, length=1000, density=0.2004)
    assert params.cars == 200
    assert params.density == 0.2


def test_numpy_scalars_are_normalised():
    params = Params(vmax=np.int64(3), p=np.float64(0.25), length=np.int32(10), cars=4)
    assert type(params.vmax) is int and type(params.p) is float and type(params.length) is int


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vmax": 0, "p": 0.5, "length": 10, "cars": 1}, "vmax"),
        ({"vmax": 1.5, "p": 0.5, "length": 10, "cars": 1}, "vmax"),
        ({"vmax": 1, "p": 1.5, "length": 10, "cars": 1}, "p"),
        ({"vmax": 1, "p": math.nan, "length": 10, "cars": 1}, "p"),
        ({"vmax": 1, "p": 0.5, "length": 0, "cars": 0}, "length"),
        ({"vmax": 1, "p": 0.5, "length": 10, "cars": 11}, "cars"),
        ({"vmax": 1, "p": 0.5, "length": 10, "cars": -1}, "cars"),
    ],
)
def test_bad_values_name_the_parameter(kwargs, name):
    with pytest.raises(ParameterError, match=rf"^{name} must be"):
        Params(**kwargs)


def test_frozen():
    params = Params(vmax=1, p=0.5, length=10, cars=3)
    with pytest.raises(AttributeError):
        params.p = 0.1


def test_edge_cases_are_valid():
    assert Params(vmax=1, p=0.0, length=1, cars=0).density == 0.0
    assert Params(vmax=5, p=1.0, length=7, cars=7).density == 1.0


def test_orderings():
    assert check_ordering("R2-R3-R4-R1") == "R2341"
    assert check_ordering("r1234") == "R1234"
    with pytest.raises(ParameterError, match=r"^ordering must be"):
        check_ordering("R4321")
    with pytest.raises(ParameterError, match=r"^p must be a number in \[0, 1\]"):
        check_p("0.5")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: check_int("steps", "10"), r"^steps must be an integer, got '10'"),
        (lambda: check_int("steps", 2.5, low=1), r"^steps must be an integer >= 1, got 2.5"),
        (lambda: check_int("steps", True, low=1), r"^steps must be an integer >= 1, got True"),
        (lambda: check_int("n", 9, low=1, high=5), r"^n must be an integer in \[1, 5\], got 9"),
        (lambda: check_int("n", 6, high=5), r"^n must be an integer <= 5, got 6"),
        (lambda: check_density(1.01), r"^density must be a number in \[0, 1\], got 1.01"),
        (lambda: check_density("0.5"), r"^density must be a number in \[0, 1\]"),
        (lambda: check_vmax(0), r"^vmax must be an integer >= 1, got 0"),
        (lambda: check_bool("ring", 1), r"^ring must be True or False, got 1"),
        (lambda: check_int_array("gaps", [1.5]), r"^gaps must be a 1-d array of integers"),
        (lambda: check_int_array("gaps", [[1]]), r"^gaps must be a 1-d array of .* \(1, 1\)"),
        (lambda: Params.from_density(vmax=1, p=0.5, length=10, density=2.0), r"^density"),
        (lambda: Params.from_density(vmax=1, p=0.5, length=-1, density=0.5), r"^length"),
        (lambda: check_ordering(None), r"^ordering must be one of R1234, R2341"),
    ],
)
def test_validators_name_the_parameter_and_the_range(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_validators_normalise_what_they_accept():
    assert check_int("n", 3.0) == 3 and type(check_int("n", np.int8(3))) is int
    assert check_bool("ring", np.bool_(True)) is True
    assert check_int_array("x", []).dtype == np.int64
    assert check_int_array("x", np.array([1, 2], np.int32)).dtype == np.int64
    assert check_density(np.float32(0.5)) == 0.5
