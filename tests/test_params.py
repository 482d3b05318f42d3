"""The parameter object and the shared validators: every bad value names its parameter."""

import math

import numpy as np
import pytest

from nasch import ParameterError, Params
from nasch.params import check_ordering, check_p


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
