"""Garden-of-Eden analysis of small rings: counts, and minimal forbidden local patterns.

A configuration (ordering R1234) is a Garden-of-Eden (GoE) state if no configuration leads
to it in one update (:func:`nasch.goe.has_predecessor`). This module counts them on every
ring up to a given length and derives, from the configurations that do have a predecessor,
the minimal forbidden local patterns: the windows of consecutive cells that never occur in
such a configuration and contain no shorter forbidden window. :func:`pattern_counts` then
checks that "contains none of the patterns" reproduces the counts exactly, ring by ring.

Cells are written as in the paper: ``.`` empty, a digit the velocity of the car there.

References
----------
Sec. 3.4 of the paper (GoE states; the patterns ``(0,1)``, ``(1,1)`` for vmax = 1) and
Fig. 5 (``0.2`` for vmax = 2).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .._limits import check_memory
from ..goe import MAX_STEPS, _predecessor_exists, has_predecessor
from ..params import ParameterError, check_int, check_p, check_vmax

__all__ = ["GoECount", "all_configurations", "forbidden_patterns", "goe_counts", "pattern_counts"]

#: Longest ring enumerated configuration by configuration (``(vmax + 2) ** 12`` rows).
MAX_LENGTH = 12


@dataclass(frozen=True)
class GoECount:
    """Number of configurations and of Garden-of-Eden ones on one ring.

    Attributes
    ----------
    length : int
        Ring length ``L``.
    cars : int
        Number of cars ``N``.
    vmax : int
        Maximum velocity.
    configurations : int
        Configurations of ``N`` cars on the ring (ordering R1234).
    garden_of_eden : int
        Those of them without a predecessor.
    """

    length: int
    cars: int
    vmax: int
    configurations: int
    garden_of_eden: int


def all_configurations(length: int, vmax: int) -> np.ndarray:
    """Return every configuration of a ring as cell codes (0 empty, ``1 + v`` a car).

    Parameters
    ----------
    length : int
        Ring length, ``1 <= length <= 12`` (there are ``(vmax + 2) ** length`` rows).
    vmax : int
        Maximum velocity, ``>= 1``.

    Returns
    -------
    numpy.ndarray of int64, shape (n, L)
        One configuration per row, ``n = (vmax + 2) ** length``, in the order of the
        base-``(vmax + 2)`` number the cells spell (cell 0 most significant).

    Raises
    ------
    ParameterError
        Invalid ``length`` or ``vmax``, or rows that would not fit in memory.
    """
    length, vmax = check_int("length", length, low=1, high=MAX_LENGTH), check_vmax(vmax)
    _check_configurations(length, vmax)
    base = vmax + 2
    codes = np.arange(base**length, dtype=np.int64)
    cells = np.empty((codes.size, length), dtype=np.int64)
    for j in range(length - 1, -1, -1):
        cells[:, j] = codes % base
        codes //= base
    return cells


def _check_configurations(length: int, vmax: int) -> None:
    """Check the memory of :func:`all_configurations` and its callers' arrays over the rows.

    These are the codes, the int64 cells, masks and temporaries, checked before anything is
    allocated; the loops over ring lengths check their longest ring first.
    """
    base = vmax + 2
    check_memory(
        f"the {base}^{length} configurations of length={length}, vmax={vmax}",
        float(base) ** length * (24.0 * length + 16.0),
    )


def _has_predecessor_rows(cells: np.ndarray, vmax: int, p: float) -> np.ndarray:
    length = cells.shape[1]
    out = np.empty(len(cells), dtype=bool)
    for i, row in enumerate(cells):
        pos = np.flatnonzero(row)
        out[i] = _predecessor_exists(pos, row[pos] - 1, length, vmax, p, True)
    return out


def goe_counts(vmax: int, p: float = 0.5, *, max_length: int) -> list[GoECount]:
    """Count the GoE states of every ring ``1 <= L <= max_length`` and ``0 <= N <= L``.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float, default 0.5
        Only whether ``p`` is 0, 1 or in between matters.
    max_length : int
        ``(vmax + 2) ** max_length`` configurations are tested, one by one;
        ``1 <= max_length <= 12``.

    Returns
    -------
    list of GoECount
        One per ``(L, N)``, by increasing ``L``, then ``N``.

    Raises
    ------
    ParameterError
        Invalid ``vmax``, ``p`` or ``max_length``, or rows that would not fit in memory.
    """
    vmax, p = check_vmax(vmax), check_p(p)
    max_length = check_int("max_length", max_length, low=1, high=MAX_LENGTH)
    _check_configurations(max_length, vmax)
    out = []
    for length in range(1, max_length + 1):
        cells = all_configurations(length, vmax)
        ok = _has_predecessor_rows(cells, vmax, p)
        cars = (cells > 0).sum(axis=1)
        for n in range(length + 1):
            sel = cars == n
            out.append(GoECount(length, n, vmax, int(sel.sum()), int((~ok[sel]).sum())))
    return out


def _allowed(window: str, vmax: int, p: float, extra: int) -> bool:
    """Tell whether ``window`` occurs in a ring configuration that has a predecessor.

    The window is closed into rings of ``len(window) + k`` cells, ``k = 0..extra``, with
    every filling of the ``k`` extra cells, emptier fillings first (they succeed soonest).
    """
    # A car whose leader lies inside the window fails the same test in every ring that
    # contains the window, so the window test of nasch.goe rules a window out soundly and
    # at once; only windows it passes need the search for a closing.
    if not has_predecessor(window, vmax=vmax, p=p, ring=False):
        return False
    alphabet = "." + "".join(str(v) for v in range(vmax + 1))
    for k in range(extra + 1):
        fills = sorted(itertools.product(alphabet, repeat=k), key=lambda f: k - f.count("."))
        for fill in fills:
            if has_predecessor(window + "".join(fill), vmax=vmax, p=p):
                return True
    return False


def forbidden_patterns(
    vmax: int,
    p: float = 0.5,
    *,
    max_window: int | None = None,
    extra: int | None = None,
    steps: int = 1,
) -> list[str]:
    """Find the minimal forbidden windows by exhaustive search over ring configurations.

    A window of consecutive cells is forbidden if it occurs in no configuration with a
    predecessor on any ring of up to ``len(window) + extra`` cells; it is minimal if no
    shorter contiguous part of it is forbidden. Only windows all of whose parts are allowed
    are searched, shortest first; a window that already fails the window test of
    :func:`nasch.goe.has_predecessor` (``ring=False``, which checks exactly the cars whose
    leader is inside the window) needs no search.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``1 <= vmax <= 9`` (a window is a string of one character per
        cell: velocities are single digits).
    p : float, default 0.5
        Braking probability in [0, 1]; only whether it is 0, 1 or in between matters.
    max_window : int, default vmax + 2
        Longest window considered (a GoE condition of :mod:`nasch.goe` spans a car, at most
        ``vmax`` empty cells and the car ahead, ``vmax + 2`` cells).
    extra : int, default vmax + 2
        Cells added to close a window into a ring (enough room for the cars and gaps the
        window's cars need behind and ahead of them).
    steps : int, default 1
        Forbidden after this many updates: windows that occur in no configuration with a
        ``steps``-step predecessor. For ``steps > 1`` the window test of
        :func:`nasch.goe.has_predecessor` (``ring=False, steps=steps``, which extends the
        window into an infinite road) decides alone and ``extra`` is not used.

    Returns
    -------
    list of str
        Sorted by length, then in the order ``.``, ``0``, ``1``, ...

    Raises
    ------
    ParameterError
        Invalid ``vmax`` (also above 9), ``p``, ``max_window``, ``extra`` (``0..8``) or
        ``steps`` (``1..MAX_STEPS`` of :mod:`nasch.goe`).
    """
    vmax, p = check_vmax(vmax), check_p(p)
    if vmax > 9:
        # A window is a string of one character per cell: velocities are single digits.
        raise ParameterError(
            f"vmax must be an integer in [1, 9] for windows written as strings, got {vmax}"
        )
    steps = check_int("steps", steps, low=1, high=MAX_STEPS)
    max_window = vmax + 2 if max_window is None else check_int("max_window", max_window, low=1)
    extra = vmax + 2 if extra is None else check_int("extra", extra, low=0, high=8)
    alphabet = "." + "".join(str(v) for v in range(vmax + 1))
    forbidden: list[str] = []
    for width in range(1, max_window + 1):
        for chars in itertools.product(alphabet, repeat=width):
            text = "".join(chars)
            if any(f in text for f in forbidden):
                continue  # not minimal
            if steps > 1:
                allowed = has_predecessor(text, vmax=vmax, p=p, ring=False, steps=steps)
            else:
                allowed = _allowed(text, vmax, p, extra)
            if not allowed:
                forbidden.append(text)
    return forbidden


def _check_patterns(patterns: object, vmax: int) -> list[str]:
    top = min(vmax, 9)
    allowed = set("." + "".join(str(v) for v in range(top + 1)))
    ok = isinstance(patterns, list | tuple) and all(
        isinstance(pat, str) and pat and set(pat) <= allowed for pat in patterns
    )
    if not ok:
        raise ParameterError(
            f"patterns must be a list of non-empty strings of '.' and digits 0-{top}, "
            f"got {patterns!r}"
        )
    return list(patterns)


def pattern_counts(
    patterns: list[str], vmax: int, *, max_length: int
) -> dict[tuple[int, int], int]:
    """Count the configurations per ``(L, N)`` that contain none of ``patterns``.

    The patterns are read cyclically. Comparing with ``configurations - garden_of_eden`` of
    :func:`goe_counts` tells whether the patterns describe the GoE states of these rings
    completely.

    Parameters
    ----------
    patterns : list of str
        Windows of ``.`` and digits ``0..vmax``.
    vmax : int
        Maximum velocity, ``>= 1``.
    max_length : int
        Longest ring, ``1 <= max_length <= 12``.

    Returns
    -------
    dict of (int, int) to int
        The count for every ``(L, N)``, ``1 <= L <= max_length``, ``0 <= N <= L``.

    Raises
    ------
    ParameterError
        Invalid ``vmax`` or ``max_length``, ``patterns`` not a list of non-empty strings of
        ``.`` and digits, or rows that would not fit in memory.
    """
    vmax = check_vmax(vmax)
    max_length = check_int("max_length", max_length, low=1, high=MAX_LENGTH)
    patterns = _check_patterns(patterns, vmax)
    _check_configurations(max_length, vmax)
    out = {}
    for length in range(1, max_length + 1):
        cells = all_configurations(length, vmax)
        bad = np.zeros(len(cells), dtype=bool)
        for pat in patterns:
            # Cell by cell, not as one base-(vmax + 2) number of the window: that number
            # would wrap int64 for a long pattern (11^19 > 2^63 at vmax = 9).
            found = np.ones(cells.shape, dtype=bool)
            for k, ch in enumerate(pat):
                found &= np.roll(cells, -k, axis=1) == (0 if ch == "." else int(ch) + 1)
            bad |= np.any(found, axis=1)
        cars = (cells > 0).sum(axis=1)
        for n in range(length + 1):
            out[(length, n)] = int(((cars == n) & ~bad).sum())
    return out
