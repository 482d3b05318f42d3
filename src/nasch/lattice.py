"""Configurations of a ring: the paper's strings (``"..1..1.."``) and initial conditions.

A configuration is held as two integer arrays sorted by position: ``positions`` (cell
indices, strictly increasing, in ``[0, length)``) and ``velocities`` (``0..vmax``). Cars move
to the right, so the car ahead of car ``i`` is car ``i + 1`` (cyclically).
"""

from __future__ import annotations

import numpy as np

from .params import ParameterError, Params

__all__ = [
    "INITS",
    "format_configuration",
    "gaps",
    "initial_configuration",
    "parse_configuration",
]

#: Named initial conditions accepted by :func:`initial_configuration`.
INITS = ("random", "random-velocities", "homogeneous", "megajam")


def parse_configuration(text: str, *, vmax: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Parse a configuration string as the paper writes it.

    Parameters
    ----------
    text : str
        One character per cell: ``.`` an empty cell, a digit the velocity of the car in it.
    vmax : int, optional
        If given, a velocity above ``vmax`` is an error.

    Returns
    -------
    positions, velocities : ndarray of int64, shape (cars,)
        The ring length is ``len(text)``.

    Examples
    --------
    >>> pos, vel = parse_configuration("..1..0")
    >>> pos.tolist(), vel.tolist()
    ([2, 5], [1, 0])
    """
    if not isinstance(text, str) or len(text) == 0:
        raise ParameterError(
            f"configuration must be a non-empty string of '.' and digits, got {text!r}"
        )
    positions, velocities = [], []
    for i, ch in enumerate(text):
        if ch == ".":
            continue
        if not ("0" <= ch <= "9"):
            raise ParameterError(
                f"configuration has bad character {ch!r} at position {i}; "
                "allowed are '.' (empty cell) and digits 0-9 (a car's velocity)"
            )
        v = int(ch)
        if vmax is not None and v > vmax:
            raise ParameterError(
                f"configuration has velocity {v} at position {i}, above vmax={vmax}"
            )
        positions.append(i)
        velocities.append(v)
    return np.array(positions, dtype=np.int64), np.array(velocities, dtype=np.int64)


def format_configuration(positions: np.ndarray, velocities: np.ndarray, length: int) -> str:
    """Inverse of :func:`parse_configuration` (velocities above 9 are written as ``*``)."""
    cells = ["."] * int(length)
    for x, v in zip(np.asarray(positions).tolist(), np.asarray(velocities).tolist(), strict=True):
        cells[x] = str(v) if v <= 9 else "*"
    return "".join(cells)


def gaps(positions: np.ndarray, length: int) -> np.ndarray:
    """Number of empty cells in front of each car (the headway ``d_j`` of rule R2)."""
    positions = np.asarray(positions, dtype=np.int64)
    if positions.size == 0:
        return positions.copy()
    # With one car, the car ahead is itself: gap length - 1.
    return (np.roll(positions, -1) - positions - 1) % length


def initial_configuration(
    params: Params, init: str, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Place ``params.cars`` cars on the ring.

    Parameters
    ----------
    params : Params
    init : {"random", "random-velocities", "homogeneous", "megajam"}
        ``random``: uniformly random distinct cells, velocities 0. ``random-velocities``: the
        same with velocities uniform in ``0..vmax``. ``homogeneous``: cars as evenly spaced as
        possible (gaps differ by at most one), velocities 0. ``megajam``: all cars in one
        compact block, velocities 0.
    rng : numpy.random.Generator

    Returns
    -------
    positions, velocities : ndarray of int64, shape (cars,)
    """
    n, length = params.cars, params.length
    if init == "random":
        pos = np.sort(rng.choice(length, size=n, replace=False)).astype(np.int64)
        return pos, np.zeros(n, dtype=np.int64)
    if init == "random-velocities":
        pos = np.sort(rng.choice(length, size=n, replace=False)).astype(np.int64)
        return pos, rng.integers(0, params.vmax + 1, size=n).astype(np.int64)
    if init == "homogeneous":
        pos = (np.arange(n, dtype=np.int64) * length) // max(n, 1)
        return pos, np.zeros(n, dtype=np.int64)
    if init == "megajam":
        return np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    raise ParameterError(
        f"init must be one of {', '.join(INITS)} or a configuration string, got {init!r}"
    )
