"""Every public function of ``nasch.exact`` rejects a bad argument with a ParameterError
whose message names the argument (and the allowed range)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from nasch import ParameterError
from nasch.exact import (
    estimate_states,
    exact_stationary,
    finite_size_deviation,
    flow_infinite,
    forbidden_patterns,
    goe_counts,
    pattern_counts,
    ring_vmax1,
    stationary_weight,
)
from nasch.exact._space import pack, symbol_dtype
from nasch.exact.goe_analysis import all_configurations

RING = dict(length=6, cars=2)

CASES = [
    (lambda: exact_stationary(0, 0.5, **RING), r"^vmax must be an integer >= 1, got 0"),
    (lambda: exact_stationary(1, -0.1, **RING), r"^p must be a number in \[0, 1\]"),
    (lambda: exact_stationary(1, 0.5, length=6, cars=7), r"^cars must be an integer in \[0, 6\]"),
    (lambda: exact_stationary(1, 0.5, length=6, cars=0), r"^cars must be an integer >= 1"),
    (lambda: exact_stationary(1, 0.5, length=6.5, cars=2), r"^length must be an integer"),
    (lambda: exact_stationary(1, 0.5, **RING, ordering="x"), r"^ordering must be one of"),
    (lambda: exact_stationary(1, 0.5, **RING, max_states=0), r"^max_states must be .* >= 1"),
    (lambda: exact_stationary(1, 0.5, **RING, max_transitions="9"), r"^max_transitions must"),
    (lambda: exact_stationary(1, 0.5, **RING, return_distribution=1), r"^return_distribution"),
    (lambda: exact_stationary(1, 0.5, **RING, include_garden_of_eden=None), r"^include_garden"),
    (lambda: exact_stationary(1, 0.5, **RING, initial=3), r"^initial must be a configuration"),
    (lambda: exact_stationary(1, 0.5, **RING, initial="1.1"), r"^initial must have length=6"),
    (lambda: exact_stationary(1, 0.5, **RING, initial="1....."), r"^initial must have cars=2"),
    (lambda: exact_stationary(1, 0.5, **RING, initial="2....0"), r"velocity 2 .* above vmax=1"),
    (lambda: exact_stationary(1, 1.0, **RING, initial=([3, 0], [0, 0])), r"^positions must be"),
    (lambda: exact_stationary(1, 1.0, **RING, initial=([0, 3], [0, 5])), r"^velocities must be"),
    (lambda: estimate_states(1, 0.5, length=0, cars=0), r"^length must be an integer >= 1"),
    (lambda: estimate_states(1, 0.5, **RING, include_garden_of_eden="y"), r"^include_garden"),
    (lambda: ring_vmax1(0.0, **RING), r"^p must be in \(0, 1\)"),
    (lambda: ring_vmax1("0.5", **RING), r"^p must be a number in \(0, 1\)"),
    (lambda: ring_vmax1(0.5, length=6, cars=0), r"^cars must be an integer >= 1"),
    (lambda: ring_vmax1(0.5, **RING, fraction="yes"), r"^fraction must be True or False"),
    (lambda: ring_vmax1(0.5, **RING, ordering="R9"), r"^ordering must be one of"),
    (lambda: stationary_weight([1], [0, 1], 0.5), r"^gaps and velocities must have the same"),
    (lambda: stationary_weight([-1], [0], 0.5), r"^gaps must be >= 0 and velocities in \[0, 1"),
    (lambda: stationary_weight([1], [2], 0.5), r"^gaps must be >= 0 and velocities in \[0, 1"),
    (lambda: stationary_weight([1], [1], 1.5), r"^p must be a number in \[0, 1\]"),
    (lambda: stationary_weight([1], [1], Fraction(3, 2)), r"^p must be a number in \[0, 1\]"),
    (lambda: stationary_weight([1.0], [1], 0.5), r"^gaps must be a 1-d array of integers"),
    (lambda: flow_infinite(1.5, 0.5), r"^p must be a number in \[0, 1\]"),
    (lambda: flow_infinite(0.5, -0.5), r"^density must be a number in \[0, 1\]"),
    (lambda: finite_size_deviation(0.5, 2.0, [10]), r"^density must be a number in \[0, 1\]"),
    (lambda: finite_size_deviation(0.5, 0.5, 10), r"^lengths must be a sequence of integers"),
    (lambda: finite_size_deviation(0.5, 0.5, [10, 0]), r"^lengths must be an integer >= 1"),
    (lambda: goe_counts(0, max_length=3), r"^vmax must be an integer >= 1"),
    (lambda: goe_counts(1, 7, max_length=3), r"^p must be a number in \[0, 1\]"),
    (lambda: goe_counts(1, max_length=13), r"^max_length must be an integer in \[1, 12\]"),
    (lambda: forbidden_patterns(1, max_window=0), r"^max_window must be an integer >= 1"),
    (lambda: forbidden_patterns(1, extra=9), r"^extra must be an integer in \[0, 8\]"),
    (lambda: forbidden_patterns(1.5), r"^vmax must be an integer >= 1"),
    (lambda: pattern_counts(["01"], 1, max_length=0), r"^max_length must be an integer in"),
    (lambda: pattern_counts("01", 1, max_length=3), r"^patterns must be a list of non-empty"),
    (lambda: pattern_counts(["0x"], 1, max_length=3), r"^patterns must be .* digits 0-1"),
    (lambda: pattern_counts([""], 1, max_length=3), r"^patterns must be a list of non-empty"),
    (lambda: all_configurations(0, 1), r"^length must be an integer in \[1, 12\]"),
    (lambda: all_configurations(3, 0), r"^vmax must be an integer >= 1"),
    # 1002^12 rows: refused on memory, before np.arange (which overflowed: OverflowError).
    (lambda: all_configurations(12, 1000), r"^the 1002\^12 configurations .* memory"),
    # The longest ring first: not after the shorter ones (1002^3 rows one by one).
    (lambda: goe_counts(1000, max_length=12), r"^the 1002\^12 configurations .* memory"),
    (lambda: pattern_counts([], 1000, max_length=12), r"^the 1002\^12 configurations"),
    # A window is one character per cell: "10" was read as two cars (a silent wrong answer).
    (lambda: forbidden_patterns(10, max_window=1, extra=0), r"^vmax must be .* \[1, 9\]"),
    # A start at 2^62 cells/step: its symbols need more than 63 bits (they wrapped at 16).
    (lambda: exact_stationary(2**62, 0.5, length=10, cars=3,
                              initial=([0, 3, 6], [2**62, 0, 0])), r"symbols up to .* 63 bits"),
]  # fmt: skip


@pytest.mark.parametrize(("call", "message"), CASES)
def test_bad_argument_is_a_parameter_error_naming_it(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_symbols_never_wrap():
    """A symbol outside its type is an error, not a wrapped value (the type is chosen per
    ring by symbol_dtype; pack checks it anyway)."""
    assert symbol_dtype(10, 3, 7).itemsize == 2 and symbol_dtype(20000, 1, 5).itemsize == 4
    assert symbol_dtype(10, 3, 2**40).itemsize == 8
    with pytest.raises(RuntimeError, match="does not fit"):
        pack(np.array([70000]), np.array([0]), 0, symbol_dtype(10, 3, 7))
    with pytest.raises(ParameterError, match="63 bits"):
        symbol_dtype(10, 3, 2**62)


def test_exact_memory_is_checked_before_the_enumeration(monkeypatch):
    """An enumeration beyond the machine's memory (here set to 1 MiB) is refused in one line
    naming its counts, before anything is enumerated."""
    import nasch.exact.enumerate as enum

    def never(*args, **kwargs):
        raise AssertionError("the enumeration started before its memory was checked")

    monkeypatch.setattr("nasch._limits.machine_memory", lambda: 2**20)
    monkeypatch.setattr(enum, "enumerate_necklaces", never)
    message = r"^the exact enumeration of vmax=2, length=14, cars=7 \(8737 states, 202627 "
    with pytest.raises(ParameterError, match=message + r"transitions\) needs about .* memory"):
        exact_stationary(2, 0.5, length=14, cars=7)


def test_a_long_enumeration_says_so_first(monkeypatch, caplog):
    import nasch.exact.enumerate as enum

    monkeypatch.setattr(enum, "TRANSITIONS_PER_SECOND", 10.0)
    with caplog.at_level("WARNING", logger="nasch.exact"):
        r = exact_stationary(2, 0.5, length=10, cars=3)
    (notice,) = [rec.getMessage() for rec in caplog.records]
    assert notice.startswith("long run: about 144 states and 942 transitions for vmax=2")
    assert r.states == 144 and "length and cars change them" in notice


def test_good_edge_values_still_work():
    assert pattern_counts([], 1, max_length=2) == {(1, 0): 1, (1, 1): 2, (2, 0): 1, (2, 1): 4,
                                                    (2, 2): 4}  # fmt: skip
    assert all_configurations(2, 1).shape == (9, 2)
    assert stationary_weight(np.array([], np.int64), [], 0.5) == 1.0
    r = exact_stationary(1, 0.0, **RING, initial=(np.array([0, 3]), np.array([1, 1])))
    assert r.flow == pytest.approx(2 / 6)
