"""Hypothesis invariants of configuration strings and of the Garden-of-Eden test.

The one-step images come from the literal reference update of ``tests/reference.py``, not from
the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from nasch import ParameterError, format_configuration, has_predecessor, parse_configuration
from nasch.lattice import gaps
from reference import reference_step


@st.composite
def configurations(draw, *, max_length=40, max_vmax=20):
    """``(positions, velocities, length, vmax)``: any ring, velocities in ``0..vmax``."""
    length = draw(st.integers(1, max_length))
    vmax = draw(st.integers(1, max_vmax))
    cells = draw(st.lists(st.booleans(), min_size=length, max_size=length))
    pos = np.flatnonzero(cells).astype(np.int64)
    vel = np.array(
        draw(st.lists(st.integers(0, vmax), min_size=pos.size, max_size=pos.size)), np.int64
    )
    return pos, vel, length, vmax


@given(configurations())
def test_configuration_string_round_trip(config):
    pos, vel, length, vmax = config
    text = format_configuration(pos, vel, length)
    assert len(text) == length and text.count(".") == length - pos.size
    if pos.size == 0 or vel.max() <= 9:
        got_pos, got_vel = parse_configuration(text, vmax=vmax)
        assert got_pos.tolist() == pos.tolist() and got_vel.tolist() == vel.tolist()
    else:
        # One character per cell: a velocity above 9 is written '*', which does not parse back.
        assert [i for i, ch in enumerate(text) if ch == "*"] == pos[vel > 9].tolist()
        with pytest.raises(ParameterError, match=r"bad character '\*'"):
            parse_configuration(text)


@given(st.text(alphabet=".0123456789", min_size=1, max_size=60))
def test_every_string_of_dots_and_digits_round_trips(text):
    pos, vel = parse_configuration(text)
    assert format_configuration(pos, vel, len(text)) == text
    assert int(gaps(pos, len(text)).sum()) == (len(text) - pos.size if pos.size else 0)


def _one_step(pos, vel, length, vmax, brake):
    cells = np.full(length, -1, dtype=np.int64)
    cells[pos] = vel
    new, _ = reference_step(cells, vmax, np.asarray(brake, dtype=bool))
    after = np.flatnonzero(new >= 0)
    return after, new[after]


@given(configurations(max_length=30, max_vmax=5), st.data())
def test_an_image_of_one_update_always_has_a_predecessor(config, data):
    pos, vel, length, vmax = config
    brake = data.draw(st.lists(st.booleans(), min_size=pos.size, max_size=pos.size))
    for p, decisions in ((0.5, brake), (0.0, [False] * pos.size), (1.0, [True] * pos.size)):
        after = _one_step(pos, vel, length, vmax, decisions)
        assert has_predecessor(after, vmax=vmax, p=p, length=length), (p, after)
        text = format_configuration(*after, length)
        assert has_predecessor(text, vmax=vmax, p=p)


@given(configurations(max_length=14, max_vmax=4))
def test_deterministic_images_are_random_images_and_windows_inherit(config):
    pos, vel, length, vmax = config
    text = format_configuration(pos, vel, length)
    random = has_predecessor(text, vmax=vmax, p=0.5)
    # p=0 and p=1 each realise one of the braking patterns that 0 < p < 1 allows.
    for p in (0.0, 1.0):
        assert not has_predecessor(text, vmax=vmax, p=p) or random
    if random:
        # Every window of a ring with a predecessor occurs in a configuration with one.
        for i in range(length):
            for j in range(i + 1, length + 1):
                assert has_predecessor(text[i:j], vmax=vmax, p=0.5, ring=False), text[i:j]
