"""Every public theory function rejects every bad argument with a one-line ParameterError
that names the argument."""

from __future__ import annotations

import numpy as np
import pytest

from nasch import theory
from nasch.params import ParameterError
from nasch.theory._solve import solve

NAN = float("nan")
#: (function name, args, kwargs, the parameter the message must name)
BAD = [
    ("mean_field", (0, 0.5, 0.2), {}, "vmax"),
    ("mean_field", (2.5, 0.5, 0.2), {}, "vmax"),
    ("mean_field", (2, 1.5, 0.2), {}, "p"),
    ("mean_field", (2, NAN, 0.2), {}, "p"),
    ("mean_field", (2, 0.5, 1.2), {}, "density"),
    ("mean_field", (2, 0.5, [[0.1]]), {}, "density"),
    ("mean_field", (2, 0.5, 0.2), {"ordering": "R4321"}, "ordering"),
    ("paradisical_mean_field", (0, 0.5, 0.2), {}, "vmax"),
    ("paradisical_mean_field", (2, 0.0, 0.2), {}, "p"),
    ("paradisical_mean_field", (2, 0.5, -1), {}, "density"),
    ("paradisical_mean_field", (2, 0.5, 0.2), {"ordering": "x"}, "ordering"),
    ("cluster", (0, 0.5, 0.2), {}, "vmax"),
    ("cluster", (2, 2, 0.2), {}, "p"),
    ("cluster", (2, 0.5, 2), {}, "density"),
    ("cluster", (2, 0.5, 0.2), {"n": 0}, "n"),
    ("cluster", (2, 0.5, 0.2), {"ordering": "x"}, "ordering"),
    ("cluster", (2, 0.5, 0.2), {"tol": 0}, "tol"),
    ("cluster", (2, 0.5, 0.2), {"tol": "a"}, "tol"),
    ("cluster", (2, 0.5, 0.2), {"max_iter": 0}, "max_iter"),
    ("cluster", (2, 0.5, 0.2), {"max_iter": 1.5}, "max_iter"),
    ("comf", (0, 0.5, 0.2), {}, "vmax"),
    ("comf", (2, 1.0, 0.2), {}, "p"),
    ("comf", (2, 0.5, 2), {}, "density"),
    ("comf", (2, 0.5, 0.2), {"ordering": "x"}, "ordering"),
    ("comf", (2, 0.5, 0.2), {"tol": 1e-3}, "tol"),
    ("comf", (2, 0.5, 0.2), {"tol": NAN}, "tol"),
    ("comf", (2, 0.5, 0.2), {"tol": "a"}, "tol"),
    ("comf_finite", (0.5, 0.3), {"length": 3}, "length"),
    ("comf_finite", (0.5, 0.3), {"length": 10.5}, "length"),
    ("comf_finite", (0.5, 0.3), {"length": 10, "vmax": 2}, "vmax"),
    ("comf_finite", (1.0, 0.3), {"length": 10}, "p"),
    ("comf_finite", (0.5, 2), {"length": 10}, "density"),
    ("exact_vmax1", (2, 0.5, 0.2), {}, "vmax"),
    ("exact_vmax1", (1, 1.5, 0.2), {}, "p"),
    ("exact_vmax1", (1, 0.5, 2), {}, "density"),
    ("exact_vmax1", (1, 0.5, 0.2), {"ordering": "x"}, "ordering"),
    ("correlation_function", (1.5, 0.2, 1), {}, "p"),
    ("correlation_function", (0.5, 2, 1), {}, "density"),
    ("correlation_function", (0.5, 0.2, -1), {}, "distance"),
    ("correlation_function", (0.5, 0.2, 1.5), {}, "distance"),
    ("correlation_function", (0.5, 0.2, 3), {"length": 2}, "distance"),
    ("correlation_function", (0.5, 0.2, 1), {"length": 1}, "length"),
    ("correlation_length", (1.5, 0.2), {}, "p"),
    ("correlation_length", (0.5, 2), {}, "density"),
    ("pair_probabilities", (1.5, 0.2), {}, "p"),
    ("pair_probabilities", (0.5, 2), {}, "density"),
    ("goe_patterns", (0,), {}, "vmax"),
    ("goe_patterns", (1.5,), {}, "vmax"),
    ("deterministic_flow", (0, 0.0, 0.2), {}, "vmax"),
    ("deterministic_flow", (2, 0.5, 0.2), {}, "p"),
    ("deterministic_flow", (2, 0.0, 2), {}, "density"),
    ("deterministic_flow", (2, 1.0, 0.2), {"start": "x"}, "start"),
    ("p1_stationary_flow", (0, 0.2), {}, "vmax"),
    ("p1_stationary_flow", (2, 2), {}, "density"),
    ("p1_stationary_flow", (2, 0.2), {"velocity": 2}, "velocity"),
    ("p1_stationary_flow", (1, 0.2), {"velocity": 1}, "velocity"),
]


@pytest.mark.parametrize(("name", "args", "kwargs", "param"), BAD)
def test_bad_argument_raises_parameter_error_naming_it(name, args, kwargs, param):
    with pytest.raises(ParameterError, match=param) as err:
        getattr(theory, name)(*args, **kwargs)
    assert "\n" not in str(err.value)


def test_unknown_method_name():
    with pytest.raises(ParameterError, match="method must be one of"):
        theory.get_method("nope")


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"damping": 0.0}, "damping"),
        ({"damping": 1.5}, "damping"),
        ({"tol": 0.0}, "tol"),
        ({"tol": NAN}, "tol"),
        ({"switch_tol": -1.0}, "switch_tol"),
        ({"polish_tol": 0.0}, "polish_tol"),
        ({"max_iter": -1}, "max_iter"),
        ({"fixed_point_iter": -1}, "fixed_point_iter"),
    ],
)
def test_solver_options_are_checked(kwargs, param):
    with pytest.raises(ParameterError, match=param):
        solve(lambda x: x, np.array([1.0]), **kwargs)


def test_solver_start_is_checked():
    with pytest.raises(ParameterError, match="x0"):
        solve(lambda x: x, np.array([[1.0]]))
    with pytest.raises(ParameterError, match="x0"):
        solve(lambda x: x, np.array([np.inf]))
    with pytest.raises(ParameterError, match="x0"):
        solve(lambda x: x, ["a"])
    with pytest.raises(ParameterError, match="finite-difference Jacobian"):
        solve(lambda x: x, np.ones(3000))
    x, _ = solve(lambda x: x - 1.0, np.ones(3000), jacobian=lambda x: np.eye(3000), max_iter=0)
    assert np.all(x == 1.0)
