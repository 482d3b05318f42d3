"""Configuration strings, initial conditions, and the Garden-of-Eden test against brute force."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError, Params, format_configuration, has_predecessor, parse_configuration
from nasch.lattice import gaps, initial_configuration


def test_roundtrip():
    text = "..2..2....2...2..."
    pos, vel = parse_configuration(text, vmax=2)
    assert pos.tolist() == [2, 5, 10, 14]
    assert format_configuration(pos, vel, len(text)) == text
    assert gaps(pos, len(text)).tolist() == [2, 4, 3, 5]


def test_bad_character_and_velocity_are_named():
    with pytest.raises(ParameterError, match=r"bad character 'x' at position 3"):
        parse_configuration("..1x")
    with pytest.raises(ParameterError, match=r"velocity 3 at position 1, above vmax=2"):
        parse_configuration(".3", vmax=2)


@pytest.mark.parametrize("init", ["random", "random-velocities", "homogeneous", "megajam"])
def test_initial_conditions_are_valid(init):
    params = Params(vmax=3, p=0.5, length=50, cars=17)
    pos, vel = initial_configuration(params, init, np.random.default_rng(1))
    assert pos.size == 17 and np.all(np.diff(pos) > 0) and pos[0] >= 0 and pos[-1] < 50
    assert np.all((vel >= 0) & (vel <= 3))
    if init == "homogeneous":
        assert np.ptp(gaps(pos, 50)) <= 1
    if init == "megajam":
        assert np.all(gaps(pos, 50)[:-1] == 0)


def _one_step(pos, vel, length, vmax, brakes):
    """Literal R1-R4 for one choice of the random decisions."""
    n = len(pos)
    new_v = []
    for i in range(n):
        d = (pos[(i + 1) % n] - pos[i] - 1) % length
        v = min(vel[i] + 1, vmax, d)
        new_v.append(max(v - 1, 0) if brakes[i] else v)
    moved = sorted(((pos[i] + new_v[i]) % length, new_v[i]) for i in range(n))
    return tuple(x for x, _ in moved), tuple(v for _, v in moved)


@pytest.mark.parametrize("vmax", [1, 2, 3])
@pytest.mark.parametrize(("p", "decisions"), [(0.5, (0, 1)), (0.0, (0,)), (1.0, (1,))])
def test_predecessor_test_equals_exhaustive_image(vmax, p, decisions):
    for length in range(1, 7):
        for n in range(length + 1):
            configs = [
                (pos, vel)
                for pos in itertools.combinations(range(length), n)
                for vel in itertools.product(range(vmax + 1), repeat=n)
            ]
            image = {
                _one_step(pos, vel, length, vmax, br)
                for pos, vel in configs
                for br in itertools.product(decisions, repeat=n)
            }
            for pos, vel in configs:
                arrays = (np.array(pos, dtype=np.int64), np.array(vel, dtype=np.int64))
                got = has_predecessor(arrays, vmax=vmax, p=p, length=length)
                assert got == ((pos, vel) in image), (vmax, p, length, pos, vel)


def test_paper_examples():
    assert not has_predecessor("01.", vmax=1)  # the cell behind a v=1 car must be empty
    assert not has_predecessor("0.2", vmax=2, ring=False)  # Fig. 5
    assert has_predecessor("..1..1..1..", vmax=2, p=1.0)  # the p=1 metastable state


@pytest.mark.parametrize("vmax", [1, 2])
@pytest.mark.parametrize("p", [0.5, 0.0, 1.0])
def test_window_test_equals_search_over_closing_rings(vmax, p):
    """A window has a predecessor iff some ring that contains it has one (brute force)."""
    alphabet = "." + "".join(str(v) for v in range(vmax + 1))
    extra = vmax + 2
    for m in range(1, 6 - vmax):
        for window in map("".join, itertools.product(alphabet, repeat=m)):
            found = any(
                has_predecessor(window + "".join(fill), vmax=vmax, p=p)
                for k in range(extra + 1)
                for fill in itertools.product(alphabet, repeat=k)
            )
            assert has_predecessor(window, vmax=vmax, p=p, ring=False) == found, window


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: parse_configuration(""), r"^configuration must be a non-empty string"),
        (lambda: parse_configuration(["0", "."]), r"^configuration must be a non-empty string"),
        (lambda: parse_configuration("..1", vmax=0), r"^vmax must be an integer >= 1, got 0"),
        (lambda: format_configuration([0, 2], [1], 5), r"^positions and velocities must have"),
        (lambda: format_configuration([3, 1], [0, 0], 5), r"^positions must be strictly incr"),
        (lambda: format_configuration([1, 1], [0, 0], 5), r"^positions must be strictly incr"),
        (lambda: format_configuration([-1], [0], 5), r"^positions must be .* in \[0, 4\]"),
        (lambda: format_configuration([5], [0], 5), r"^positions must be .* in \[0, 4\]"),
        (lambda: format_configuration([0], [-1], 5), r"^velocities must be >= 0, got \[-1\]"),
        (lambda: format_configuration([0.5], [0], 5), r"^positions must be a 1-d array of int"),
        (lambda: format_configuration([0], [0], 0), r"^length must be an integer >= 1, got 0"),
        (lambda: gaps([0, 3], 3), r"^positions must be .* in \[0, 2\]"),
        (lambda: gaps([[0, 1]], 3), r"^positions must be a 1-d array"),
        (lambda: has_predecessor("0.2", vmax=0), r"^vmax must be"),
        (lambda: has_predecessor("0.2", vmax=2, p=2), r"^p must be a number in \[0, 1\]"),
        (lambda: has_predecessor("0.2", vmax=2, ring="no"), r"^ring must be True or False"),
        (lambda: has_predecessor("0.3", vmax=2), r"velocity 3 at position 2, above vmax=2"),
        (lambda: has_predecessor("0.2", vmax=2, length=4), r"^length=4 contradicts the conf"),
        (lambda: has_predecessor(([0], [0]), vmax=2), r"^length is required when positions"),
        (lambda: has_predecessor(([0], [0]), vmax=1, length=3, ring=False), r"ring=False needs"),
        (lambda: has_predecessor(([0], [2]), vmax=1, length=3), r"^velocities must be in \[0, 1\]"),
        (lambda: has_predecessor(([0], [0]), vmax=1, length=0), r"^length must be an integer"),
        (lambda: has_predecessor(5, vmax=1), r"^configuration must be a string .* got int"),
    ],
)
def test_bad_arguments_raise_parameter_error_naming_them(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_initial_configuration_checks_its_arguments():
    params = Params(vmax=2, p=0.5, length=10, cars=3)
    rng = np.random.default_rng(0)
    with pytest.raises(ParameterError, match=r"^init must be one of random, "):
        initial_configuration(params, "jammed", rng)
    with pytest.raises(ParameterError, match=r"^params must be a Params, got dict"):
        initial_configuration({"vmax": 2}, "random", rng)
    with pytest.raises(ParameterError, match=r"^rng must be a numpy.random.Generator, got int"):
        initial_configuration(params, "random", 0)


def test_arrays_and_lists_are_accepted_alike():
    assert format_configuration([], [], 3) == "..."
    assert format_configuration(np.array([1], np.int32), [12], 3) == ".*."
    assert has_predecessor([[0, 2], [0, 0]], vmax=1, length=4)
    assert gaps(np.array([], dtype=np.int64), 4).tolist() == []
