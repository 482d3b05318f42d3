"""Configurations of a ring: the paper's strings (``"..1..1.."``) and initial conditions.

A configuration is held as two integer arrays sorted by position: ``positions`` (cell
indices, strictly increasing, in ``[0, length)``) and ``velocities`` (``0..vmax``). Cars move
to the right, so the car ahead of car ``i`` is car ``i + 1`` (cyclically).
"""

from __future__ import annotations

import numpy as np

from .params import ParameterError, Params, check_int, check_int_array, check_vmax

__all__ = [
    "INITS",
    "check_configuration",
    "format_configuration",
    "gaps",
    "initial_configuration",
    "parse_configuration",
]

#: Named initial conditions accepted by :func:`initial_configuration`.
INITS = ("random", "random-velocities", "homogeneous", "megajam", "free-flow")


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
    positions : ndarray of int64, shape (cars,)
        The cells of the cars, increasing; the ring length is ``len(text)``.
    velocities : ndarray of int64, shape (cars,)
        Their velocities.

    Raises
    ------
    ParameterError
        If ``text`` is not a non-empty string, holds a character other than ``.`` and the
        digits, or a velocity above ``vmax``, or ``vmax`` itself is bad.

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
    if vmax is not None:
        vmax = check_vmax(vmax)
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


def check_configuration(
    positions: object, velocities: object, length: object, *, vmax: int | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """Validate a configuration given as arrays.

    Parameters
    ----------
    positions : array_like of int, shape (cars,)
        Cells of the cars, strictly increasing, in ``[0, length)``.
    velocities : array_like of int, shape (cars,)
        Velocities ``>= 0`` (and ``<= vmax`` if ``vmax`` is given).
    length : int
        Ring length, ``>= 1``.
    vmax : int, optional
        If given, the largest velocity allowed.

    Returns
    -------
    positions, velocities : ndarray of int64, shape (cars,)
        The arrays as int64.
    length : int
        ``length`` as a plain int.

    Raises
    ------
    ParameterError
        Naming the first condition that fails.
    """
    length = check_int("length", length, low=1)
    pos, vel = check_int_array("positions", positions), check_int_array("velocities", velocities)
    if pos.shape != vel.shape:
        raise ParameterError(
            f"positions and velocities must have the same length, got {pos.size} and {vel.size}"
        )
    if pos.size and (pos[0] < 0 or pos[-1] >= length or np.any(np.diff(pos) <= 0)):
        raise ParameterError(
            f"positions must be strictly increasing cells in [0, {length - 1}], got {pos.tolist()}"
        )
    high = None if vmax is None else check_vmax(vmax)
    if vel.size and (vel.min() < 0 or (high is not None and vel.max() > high)):
        allowed = ">= 0" if high is None else f"in [0, {high}]"
        raise ParameterError(f"velocities must be {allowed}, got {vel.tolist()}")
    return pos, vel, length


def format_configuration(positions: np.ndarray, velocities: np.ndarray, length: int) -> str:
    """Write a configuration as a string: the inverse of :func:`parse_configuration`.

    Velocities above 9 are written as ``*``.

    Parameters
    ----------
    positions : array_like of int, shape (cars,)
        Cells of the cars, strictly increasing, in ``[0, length)``.
    velocities : array_like of int, shape (cars,)
        Velocities ``>= 0``.
    length : int
        Ring length, ``>= 1``.

    Returns
    -------
    str
        One character per cell: ``.`` an empty cell, a digit (or ``*``) the velocity of the
        car in it.

    Raises
    ------
    ParameterError
        If the arrays are not a configuration of a ring of ``length`` cells
        (:func:`check_configuration`).

    Examples
    --------
    >>> format_configuration([2, 5], [1, 0], 6)
    '..1..0'
    """
    pos, vel, length = check_configuration(positions, velocities, length)
    cells = ["."] * length
    for x, v in zip(pos.tolist(), vel.tolist(), strict=True):
        cells[x] = str(v) if v <= 9 else "*"
    return "".join(cells)


def gaps(positions: np.ndarray, length: int) -> np.ndarray:
    """Count the empty cells in front of each car (the headway ``d_j`` of rule R2).

    Parameters
    ----------
    positions : array_like of int, shape (cars,)
        Strictly increasing cells in ``[0, length)``.
    length : int
        Ring length, ``>= 1``.

    Returns
    -------
    ndarray of int64, shape (cars,)
        The gap of each car to the car ahead (cyclically; a single car's is ``length - 1``).

    Raises
    ------
    ParameterError
        If the positions are not those of a ring of ``length`` cells.

    Examples
    --------
    >>> gaps([0, 3], 5).tolist()
    [2, 1]
    """
    pos, _, length = check_configuration(positions, np.zeros(np.size(positions), int), length)
    return _gaps_unchecked(pos, length)


def _gaps_unchecked(positions: np.ndarray, length: int) -> np.ndarray:
    """:func:`gaps` without the checks, for callers that validated the configuration."""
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
        The ring: ``cars``, ``length`` and ``vmax``.
    init : {"random", "random-velocities", "homogeneous", "megajam", "free-flow"}
        ``random``: uniformly random distinct cells, velocities 0. ``random-velocities``: the
        same with velocities uniform in ``0..vmax``. ``homogeneous``: cars as evenly spaced as
        possible (gaps differ by at most one), velocities 0. ``megajam``: all cars in one
        compact block, velocities 0. ``free-flow``: the cars of ``homogeneous``, each at
        velocity ``min(vmax, gap)`` (the upper, metastable branch of models with a
        slow-to-start rule: evenly spaced cars at rest would start at random times and jam).
    rng : numpy.random.Generator
        Draws the random placements and velocities.

    Returns
    -------
    positions : ndarray of int64, shape (cars,)
        The cells of the cars, sorted.
    velocities : ndarray of int64, shape (cars,)
        Their velocities.

    Raises
    ------
    ParameterError
        If ``params`` is not a :class:`Params`, ``rng`` not a generator, or ``init`` not
        one of :data:`INITS`.
    """
    if not isinstance(params, Params):
        raise ParameterError(f"params must be a Params, got {type(params).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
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
    if init == "free-flow":
        pos = (np.arange(n, dtype=np.int64) * length) // max(n, 1)
        return pos, np.minimum(_gaps_unchecked(pos, length), params.vmax)
    if init == "megajam":
        return np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    raise ParameterError(
        f"init must be one of {', '.join(INITS)} or a configuration string, got {init!r}"
    )
