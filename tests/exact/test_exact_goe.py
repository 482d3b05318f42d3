"""Garden-of-Eden counts and minimal forbidden patterns of small rings."""

from math import comb

import numpy as np
import pytest

from nasch.exact._chain import successors
from nasch.exact._space import enumerate_necklaces, row_keys
from nasch.exact.enumerate import _orbit_sizes
from nasch.exact.goe_analysis import forbidden_patterns, goe_counts, pattern_counts


def _image_size(length, cars, vmax, p):
    """Configurations reached in one update from some configuration (the update's image)."""
    if cars == 0:
        return 1
    rows = enumerate_necklaces(length, cars, vmax, image=False)
    _, targets, _ = successors(rows, vmax, p)
    _, first = np.unique(row_keys(targets), return_index=True)
    return int(_orbit_sizes(targets[first], length).sum())


@pytest.mark.parametrize(("vmax", "max_length"), [(1, 7), (2, 6), (3, 5)])
@pytest.mark.parametrize("p", [0.5, 0.0, 1.0])
def test_counts_equal_the_image_of_the_update(vmax, max_length, p):
    counts = goe_counts(vmax, p, max_length=max_length)
    assert len(counts) == sum(n + 1 for n in range(1, max_length + 1))
    for c in counts:
        assert c.configurations == comb(c.length, c.cars) * (vmax + 1) ** c.cars
        assert c.configurations - c.garden_of_eden == _image_size(c.length, c.cars, vmax, p)
    assert sum(c.garden_of_eden for c in counts) > 0


def _closed_description(vmax, p):
    """Minimal forbidden windows written down from the rules in nasch.goe's docstring."""

    def violates(a, d, b):
        if p == 0.0:
            return b > d or (a == 0 and d != b)
        if p == 1.0:
            return (a == vmax or b > d - 1) if a > 0 else b > d
        return b > d

    cand = {
        f"{a}{'.' * d}{b}"
        for a in range(vmax + 1)
        for b in range(vmax + 1)
        for d in range(vmax + 1)
        if violates(a, d, b)
    }
    if p == 1.0:
        cand.add(str(vmax))
    if p == 0.0:
        cand.add("0" + "." * (vmax + 1))
    return sorted(
        (w for w in cand if not any(o != w and o in w for o in cand)),
        key=lambda w: (len(w), w),
    )


def _order(patterns):
    return sorted(patterns, key=lambda w: (len(w), w))


@pytest.mark.parametrize(
    ("vmax", "p"),
    [
        (1, 0.5),
        (1, 0.0),
        (1, 1.0),
        (2, 0.5),
        (2, 0.0),
        (2, 1.0),
        (3, 0.5),
        (3, 0.0),
        (3, 1.0),
    ],
)
def test_minimal_patterns_are_the_closed_description_and_reproduce_the_counts(vmax, p):
    found = forbidden_patterns(vmax, p)
    assert _order(found) == _closed_description(vmax, p)
    max_length = {1: 7, 2: 6, 3: 5}[vmax]
    avoiding = pattern_counts(found, vmax, max_length=max_length)
    for c in goe_counts(vmax, p, max_length=max_length):
        assert avoiding[(c.length, c.cars)] == c.configurations - c.garden_of_eden


def test_paper_patterns():
    # Sec. 3.4: for vmax=1 the cell behind a car with velocity 1 must be empty.
    assert forbidden_patterns(1, 0.5) == ["01", "11"]
    # Fig. 5: "0.2" for vmax=2, and the car directly behind a moving car.
    found = forbidden_patterns(2, 0.5)
    assert "0.2" in found and "02" in found and "0..2" not in found


def test_long_patterns_are_matched_without_packing_the_window():
    """A window of 19 cells at vmax = 9 is a base-11 number above 2^63: packed into int64 it
    wrapped and never matched ("999" counted as free of "9" * 19, read cyclically)."""
    counts = pattern_counts(["9" * 19], 9, max_length=3)
    assert counts[(3, 3)] == 10**3 - 1  # every full ring of 3 cars but "999"
    assert counts[(2, 2)] == 10**2 - 1 and counts[(3, 2)] == 3 * 10**2
    assert pattern_counts(["9" * 18], 9, max_length=3) == counts
