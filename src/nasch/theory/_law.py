"""A braking law as the theories see it: by velocity, or by the state after acceleration.

A car brakes (R3) with probability ``p_v[v]``, ``v`` its velocity at the start of the step
(the cells it moved in the previous step). A method whose state holds the velocity after the
move (ordering R1234) sees ``v`` itself, so it can take any law. A method whose state is the
velocity after acceleration (ordering R2341) sees only ``tau = min(v + 1, vmax)``: ``tau``
determines ``v`` except at ``tau = vmax``, which both ``v = vmax - 1`` and ``v = vmax`` reach.
Such a method can take a law exactly when ``p_v[vmax - 1] == p_v[vmax]`` (for ``vmax = 1``
only the constant law); VDR (``p_v[0] = p0``, the others ``p``) at ``vmax >= 2`` is one,
cruise control (``p_v[vmax] = 0``) and VDR at ``vmax = 1`` are not. Refusing those is the
only honest answer: the state cannot say with which probability the car brakes.
"""

from __future__ import annotations

import numpy as np

from ..params import Braking, ParameterError

__all__ = ["LAW_DOC", "after_acceleration_law", "by_velocity", "distinct"]

#: The ``p`` entry of the docstrings of the methods that take a braking law.
LAW_DOC = (
    "p : float or sequence of float\n"
    "    Braking probability in [0, 1], or a braking law ``p_v``, ``v = 0..vmax`` (a car\n"
    "    brakes with ``p_v[v]``, ``v`` its velocity before R1), as in ``simulate``."
)


def by_velocity(p: Braking, vmax: int) -> np.ndarray:
    """Return the law ``p_v`` for ``v = 0..vmax``; a number is the constant law.

    Parameters
    ----------
    p : float or tuple of float
        Braking probability, or a braking law ``p_0..p_vmax`` (already checked).
    vmax : int
        Maximum velocity, ``>= 1``.

    Returns
    -------
    numpy.ndarray
        ``p_v`` by the velocity ``v`` before R1, shape (vmax + 1,).
    """
    if isinstance(p, tuple):
        return np.array(p, dtype=float)
    return np.full(vmax + 1, float(p))


def after_acceleration_law(p: Braking, vmax: int, what: str) -> np.ndarray:
    """Return the braking probability by ``tau = min(v + 1, vmax)``, index ``tau = 0..vmax``.

    Entry 0 (no car after acceleration has velocity 0) is ``p_0`` and unused.

    Parameters
    ----------
    p : float or tuple of float
        Braking probability, or a braking law ``p_0..p_vmax`` (already checked).
    vmax : int
        Maximum velocity, ``>= 1``.
    what : str
        The method asking, named in the error message.

    Returns
    -------
    numpy.ndarray
        The braking probability by the velocity ``tau`` after acceleration, shape (vmax + 1,).

    Raises
    ------
    ParameterError
        If ``p_v[vmax - 1] != p_v[vmax]``: the state ``tau = vmax`` does not tell which of
        the two the car has, so no R2341 method represents the law.
    """
    law = by_velocity(p, vmax)
    if law[vmax - 1] != law[vmax]:
        raise ParameterError(
            f"p: {what} in ordering R2341 sees a car's velocity only as min(v + 1, vmax), "
            f"which is vmax for v = vmax - 1 and v = vmax, so it needs p_{vmax - 1} = "
            f"p_{vmax}, got p={list(p) if isinstance(p, tuple) else p}; use ordering R1234"
        )
    out = np.empty(vmax + 1)
    out[0] = law[0]
    out[1:] = law[:vmax]  # tau = v + 1 for v < vmax; tau = vmax also holds v = vmax (equal)
    return out


def distinct(values: np.ndarray) -> list[float]:
    """Return the distinct values of a law, in order of first appearance (one kernel each).

    Parameters
    ----------
    values : numpy.ndarray
        The law's probabilities.

    Returns
    -------
    list of float
        Each distinct value once, in order of first appearance.
    """
    out: list[float] = []
    for x in values:
        if float(x) not in out:
            out.append(float(x))
    return out
