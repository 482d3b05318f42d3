"""The predecessor search iterated (``has_predecessor(..., steps=k)``) against brute force.

The brute force runs the update forwards: the k-step image of a ring is every configuration
that k parallel updates (both R3 outcomes for every car) can produce from any configuration.
"""

import functools
import itertools

import numpy as np
import pytest

from nasch import ParameterError, has_predecessor
from nasch.exact import forbidden_patterns
from nasch.goe import _k_step_exists, _predecessor_exists, forbidden_pairs, recurrent_pairs
from nasch.lattice import format_configuration, parse_configuration


def _step_images(config: str, vmax: int) -> set[str]:
    """Every configuration one update of ``config`` can give (a literal R1-R4)."""
    length = len(config)
    pos, vel = parse_configuration(config, vmax=vmax)
    n = pos.size
    if n == 0:
        return {config}
    m = [min(int(vel[i]) + 1, vmax, int((pos[(i + 1) % n] - pos[i] - 1) % length) if n > 1
             else length - 1) for i in range(n)]  # fmt: skip
    out = set()
    for brakes in itertools.product((0, 1), repeat=n):
        v = [max(a - b, 0) for a, b in zip(m, brakes, strict=True)]
        moved = sorted(((int(pos[i]) + v[i]) % length, v[i]) for i in range(n))
        out.add(format_configuration(np.array([x for x, _ in moved]),
                                     np.array([u for _, u in moved]), length))  # fmt: skip
    return out


@functools.cache
def _k_images(length: int, vmax: int, k: int) -> list[set[str]]:
    """``[I_1, ..., I_k]``: the configurations of a ring with a j-step predecessor."""
    alphabet = "." + "".join(str(v) for v in range(vmax + 1))
    current = {"".join(c) for c in itertools.product(alphabet, repeat=length)}
    images = []
    for _ in range(k):
        current = set().union(*(_step_images(c, vmax) for c in current))
        images.append(current)
    return images


def _all(length: int, vmax: int) -> list[str]:
    alphabet = "." + "".join(str(v) for v in range(vmax + 1))
    return ["".join(c) for c in itertools.product(alphabet, repeat=length)]


def _cyclic_contains(text: str, pattern: str) -> bool:
    return len(pattern) <= len(text) and pattern in text + text[: len(pattern) - 1]


@pytest.mark.parametrize("vmax", [1, 2, 3])
@pytest.mark.parametrize("p", [0.0, 0.5, 1.0])
def test_one_step_history_search_is_the_one_step_rule(vmax, p):
    # steps=1 of the history search against the closed rule, on rings and on windows.
    for length in range(1, 6 if vmax < 3 else 5):
        for text in _all(length, vmax):
            pos, vel = parse_configuration(text, vmax=vmax)
            for ring in (True, False):
                assert _k_step_exists(pos, vel, length, vmax, p, ring, 1) == (
                    _predecessor_exists(pos, vel, length, vmax, p, ring)
                ), (text, ring)


@pytest.mark.parametrize(("vmax", "max_length", "k"), [(1, 6, 3), (2, 6, 3)])
def test_k_step_search_is_the_k_step_image(vmax, max_length, k):
    # Exactly the configurations that k updates produce, on every ring up to max_length.
    for length in range(1, max_length + 1):
        images = _k_images(length, vmax, k)
        for steps, image in enumerate(images, start=1):
            found = {t for t in _all(length, vmax) if has_predecessor(t, vmax=vmax, steps=steps)}
            assert found == image, (length, steps, sorted(found ^ image)[:5])


@pytest.mark.parametrize(("vmax", "max_length"), [(1, 6), (2, 6)])
def test_k_step_patterns_are_absent_from_the_k_step_image(vmax, max_length):
    patterns = {k: forbidden_patterns(vmax, steps=k, max_window=6) for k in (2, 3)}
    for length in range(1, max_length + 1):
        images = _k_images(length, vmax, 3)
        for k, pats in patterns.items():
            for text in images[k - 1]:
                assert not any(_cyclic_contains(text, pat) for pat in pats), (text, k)
    # Every pattern is minimal: each of its two sub-windows occurs after k steps.
    for k, pats in patterns.items():
        for pat in pats:
            for part in (pat[1:], pat[:-1]):
                assert has_predecessor(part, vmax=vmax, ring=False, steps=k), (pat, part)


def test_vmax1_iterating_adds_no_pattern():
    # pMF is exact for vmax=1: the one-step set is already every state that cannot recur.
    one = forbidden_patterns(1, max_window=7)
    assert one == ["01", "11"]
    for k in (2, 3, 4):
        assert forbidden_patterns(1, steps=k, max_window=7) == one
    bad, steps = recurrent_pairs(1)
    assert steps == 2 and (bad == forbidden_pairs(1)[:, : bad.shape[1]]).all()


def test_vmax2_iterating_adds_only_0__2():
    one = forbidden_patterns(2, max_window=6)
    assert forbidden_patterns(2, steps=2, max_window=7) == [*one, "0..2"]
    assert forbidden_patterns(2, steps=3, max_window=7) == [*one, "0..2"]
    bad, steps = recurrent_pairs(2)
    assert steps == 3
    new = [tuple(int(i) for i in x) for x in zip(*np.nonzero(bad & ~forbidden_pairs(2)[:, :3]),
                                                 strict=True)]  # fmt: skip
    assert new == [(0, 2, 2)]


def test_has_predecessor_steps_validation():
    with pytest.raises(ParameterError, match="steps"):
        has_predecessor("..1", vmax=2, steps=0)
    with pytest.raises(ParameterError, match="steps"):
        has_predecessor("..1", vmax=2, steps=1.5)
    with pytest.raises(ParameterError, match="steps"):
        forbidden_patterns(2, steps=0)


def test_history_tables_are_checked_before_they_are_allocated():
    """vmax = 50 over 2 steps: 51^6 * 151 entries (about 29 TiB), refused in one line; it
    used to be allocated (a MemoryError at best). A table that fits is unchanged."""
    from nasch.goe import _pair_table

    _pair_table.cache_clear()
    message = r"^the predecessor tables of vmax=50, steps=2 needs about .* memory"
    with pytest.raises(ParameterError, match=message):
        has_predecessor("0..2", vmax=50, ring=False, steps=2)
    assert [has_predecessor("0..2", vmax=2, ring=False, steps=k) for k in (1, 2)] == [True, False]
