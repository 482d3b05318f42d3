"""The deterministic limits p = 0 and p = 1 (Sec. 5.1 and 5.2 of the paper).

p = 0: a car's velocity is set by its headway alone, and the flow is
``f = min(vmax c, 1 - c)``: free flow while every headway can be ``>= vmax``
(``c <= 1/(vmax + 1)``), else each car moves its average headway ``(1 - c)/c``.

p = 1: R1 and R3 cancel for a car with headway ``>= v + 1``, so velocities are frozen:
``v -> max(min(v + 1, vmax, d) - 1, 0)`` equals ``v`` iff ``d >= v + 1`` (or ``v = 0``), and
the top speed is ``vmax - 1``. A stopped car never restarts, and a car catching up with a
slower one slows down, so on a ring the stationary states are (i) all cars at one velocity
``u in 1..vmax-1`` with every headway ``>= u + 1``, possible iff ``c <= 1/(u + 2)``, with
flow ``u c``; and (ii) states of zero flow. The states (i) are metastable: stopping one car
makes every car stop in the end. From random initial conditions a standing car (or a pair
closer than ``u + 1``) occurs with probability tending to 1 as the ring grows, so the flow
reached from random starts vanishes in the thermodynamic limit. For vmax = 1 only (ii)
exists. (For vmax = 2 this is the paper's ``..1..1..1..`` at c = 1/3.)
"""

from __future__ import annotations

import numpy as np

from ..params import ParameterError, check_density, check_int, check_p, check_vmax

__all__ = ["deterministic_flow", "p1_stationary_flow"]


def _densities(density) -> tuple[np.ndarray, bool]:
    scalar = np.ndim(density) == 0
    values = np.array([check_density(c) for c in np.atleast_1d(density)])
    return values, scalar


def p1_stationary_flow(vmax: int, density, *, velocity: int | None = None):
    """Return the flow of the metastable stationary states at p = 1.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    density : float or array of float
        Car density ``c`` in [0, 1], or an array of them.
    velocity : int, optional
        ``u in 1..vmax-1``: the state with every car at ``u`` (flow ``u c`` for
        ``c <= 1/(u + 2)``, NaN where no such state exists). Default: the largest stationary
        flow at each density, ``u* c`` with ``u* = min(vmax - 1, floor(1/c) - 2)`` (0 where
        ``u* < 1``: only zero-flow states).

    Returns
    -------
    float or ndarray
        Cars per cell and step, the shape of ``density``.

    Raises
    ------
    ParameterError
        Invalid ``vmax`` or ``density``, ``velocity`` outside ``1..vmax-1``, or a
        ``velocity`` at vmax = 1 (no moving stationary state at p = 1).

    References
    ----------
    Sec. 5.2.

    Examples
    --------
    >>> float(p1_stationary_flow(2, 1 / 3))   # ..1..1..1..
    0.3333333333333333
    """
    vmax = check_vmax(vmax)
    c, scalar = _densities(density)
    with np.errstate(divide="ignore"):
        room = np.where(c > 0, np.floor(1.0 / c + 1e-12) - 2, np.inf)  # largest u with c <= 1/(u+2)
    if velocity is None:
        u = np.minimum(vmax - 1, room)
        flow = np.where(u >= 1, u * c, 0.0)
    else:
        u = check_int("velocity", velocity, low=1, high=vmax - 1) if vmax > 1 else None
        if u is None:
            raise ParameterError("velocity: no moving stationary state at p=1 for vmax=1")
        flow = np.where(room >= u, u * c, np.nan)
    return float(flow[0]) if scalar else flow


def deterministic_flow(vmax: int, p: float, density, *, start: str = "random"):
    """Return the stationary flow of the deterministic limits.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : {0, 1}
        Braking probability: one of the two deterministic limits.
    density : float or array of float
        Car density ``c`` in [0, 1], or an array of them.
    start : {"random", "metastable"}
        p = 1 only: the flow reached from random initial conditions in the thermodynamic
        limit (0), or the largest metastable flow (:func:`p1_stationary_flow`).

    Returns
    -------
    float or ndarray
        Cars per cell and step, the shape of ``density``.

    Raises
    ------
    ParameterError
        Invalid ``vmax`` or ``density``, ``p`` not 0 or 1, or an unknown ``start``.

    References
    ----------
    Sec. 5.1 (p = 0, ``f = min(vmax c, 1 - c)``) and Sec. 5.2 (p = 1).

    Examples
    --------
    >>> float(deterministic_flow(2, 0.0, 0.25))
    0.5
    """
    vmax = check_vmax(vmax)
    p = check_p(p, vmax=vmax, what="the deterministic limit")
    if p not in (0.0, 1.0):
        raise ParameterError(f"p must be 0 or 1 for the deterministic limits, got {p}")
    if start not in ("random", "metastable"):
        raise ParameterError(f"start must be 'random' or 'metastable', got {start!r}")
    c, scalar = _densities(density)
    if p == 0.0:
        flow = np.minimum(vmax * c, 1.0 - c)
    elif start == "metastable":
        flow = np.atleast_1d(p1_stationary_flow(vmax, c))
    else:
        flow = np.zeros_like(c)
    return float(flow[0]) if scalar else flow
