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


def test_braking_law_is_held_as_a_tuple_and_a_constant_law_as_its_number():
    vdr = Params(vmax=2, p=np.array([0.5, 0.1, 0.1]), length=10, cars=3)
    assert vdr.p == (0.5, 0.1, 0.1) and vdr.braking == vdr.p and vdr.velocity_dependent
    assert all(type(x) is float for x in vdr.p)
    assert vdr.to_dict()["p"] == [0.5, 0.1, 0.1]
    nasch = Params(vmax=2, p=[0.25, 0.25, 0.25], length=10, cars=3)
    assert nasch.p == 0.25 and type(nasch.p) is float and not nasch.velocity_dependent
    assert nasch.braking == (0.25, 0.25, 0.25)
    assert nasch == Params(vmax=2, p=0.25, length=10, cars=3)
    assert hash(vdr) != hash(nasch)  # frozen and hashable with a law too


@pytest.mark.parametrize(
    ("p", "message"),
    [
        ([0.5, 0.1], r"^p must be one number or a braking law of vmax \+ 1 = 3 numbers"),
        ([0.5, 0.1, 0.1, 0.1], r"^p must be one number or a braking law of vmax \+ 1 = 3"),
        ([], r"^p must be one number or a braking law"),
        ([0.5, 1.5, 0.1], r"^p\[1\] must be a number in \[0, 1\], got 1.5"),
        ([0.5, 0.1, math.nan], r"^p\[2\] must be a number in \[0, 1\], got nan"),
        ([0.5, "x", 0.1], r"^p\[1\] must be a number in \[0, 1\], got 'x'"),
        ("0.5", r"^p must be a number in \[0, 1\], got '0.5'"),
    ],
)
def test_bad_laws_name_the_parameter(p, message):
    with pytest.raises(ParameterError, match=message):
        Params(vmax=2, p=p, length=10, cars=3)


def test_check_p_refuses_a_velocity_dependent_law_and_says_why():
    assert check_p([0.3, 0.3]) == 0.3  # constant: the NaSch number
    with pytest.raises(ParameterError, match=r"^p: mean field is not yet implemented for a "):
        check_p([0.5, 0.1, 0.1], vmax=2, what="mean field")
    with pytest.raises(ParameterError, match=r"vmax \+ 1 = 2 numbers"):
        check_p([0.3, 0.3, 0.3], vmax=1)
