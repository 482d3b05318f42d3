"""The vmax = 1 open road in the limit of a long road: phases, current and bulk density.

The parallel-update NaSch model with ``vmax = 1`` on an open road (entrance ``alpha``, exit
``beta``, hop probability ``q = 1 - p``) is solved exactly by de Gier and Nienhuis and by
Evans, Rajewsky and Speer. With ``alpha_c = 1 - sqrt(p)``:

===============  =========================================  ===============================
phase            where                                      current ``J``
===============  =========================================  ===============================
low density      ``alpha < beta``, ``alpha < alpha_c``       ``a (q - a) / (q - a**2)``, a=alpha
high density     ``beta < alpha``, ``beta < alpha_c``        ``b (q - b) / (q - b**2)``, b=beta
maximal current  ``alpha >= alpha_c``, ``beta >= alpha_c``   ``(1 - sqrt(p)) / 2``
===============  =========================================  ===============================

The line ``alpha = beta < alpha_c`` is the coexistence line (a delocalised domain wall
between the two densities; the mean bulk density is 1/2 there). The bulk is the ring's
stationary state at the density that carries ``J``: the ring's current
``J(c) = (1 - sqrt(1 - 4 q c (1 - c))) / 2`` inverts to
``c (1 - c) = J (1 - J) / q``, the low root in the low-density phase and the high one in
the high-density phase. On the boundary ``alpha = alpha_c`` the low-density current equals
the maximal current, and the maximal current is the ring's maximum, at ``c = 1/2``.

Every formula here is checked against the enumeration of finite roads
(:func:`nasch.exact.open_road.open_road_exact`), whose currents converge to it as the road
grows (``docs/exact.md``, "Open roads"; ``tests/exact/test_exact_open_road.py``).

References
----------
J. de Gier and B. Nienhuis, Phys. Rev. E 59, 4899 (1999); M. R. Evans, N. Rajewsky and
E. R. Speer, J. Stat. Phys. 95, 45 (1999).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..params import check_density, check_p

__all__ = ["PHASES", "OpenLimit", "critical_rate", "open_vmax1_limit"]

#: Phase names, as :attr:`OpenLimit.phase` gives them.
PHASES = ("low-density", "high-density", "maximal-current", "coexistence")


@dataclass(frozen=True)
class OpenLimit:
    """Current and bulk density of a long vmax = 1 open road.

    Attributes
    ----------
    phase : str
        One of :data:`PHASES`.
    current : float
        Cars passing a bond per step.
    bulk_density : float
        Cars per cell far from both ends (0.5 in the maximal-current phase at ``p < 1`` and
        on the coexistence line).
    critical_rate : float
        ``alpha_c = beta_c = 1 - sqrt(p)``: the boundary of the maximal-current phase.
    """

    phase: str
    current: float
    bulk_density: float
    critical_rate: float


def critical_rate(p: float) -> float:
    """Return ``1 - sqrt(p)``: entrance (and exit) probability above which the current is maximal.

    Parameters
    ----------
    p : float
        Braking probability in [0, 1].

    Returns
    -------
    float
        ``alpha_c = beta_c = 1 - sqrt(p)``.

    Raises
    ------
    ParameterError
        If ``p`` is not a number in [0, 1].
    """
    return 1.0 - math.sqrt(check_p(p))


def _boundary_current(rate: float, q: float) -> float:
    return rate * (q - rate) / (q - rate * rate)


def _low_density(current: float, q: float) -> float:
    """Return the low root of ``c (1 - c) = J (1 - J) / q``."""
    disc = max(1.0 - 4.0 * current * (1.0 - current) / q, 0.0)
    return (1.0 - math.sqrt(disc)) / 2.0


def open_vmax1_limit(p: float, alpha: float, beta: float) -> OpenLimit:
    """Return the phase, current and bulk density of the exact vmax = 1 solution, long road.

    Parameters
    ----------
    p : float
        Braking probability in [0, 1] (hop probability ``q = 1 - p``).
    alpha, beta : float
        Entrance and exit probabilities in [0, 1].

    Returns
    -------
    OpenLimit
        The phase of ``(alpha, beta)`` and its current and bulk density.

    Raises
    ------
    ParameterError
        If ``p``, ``alpha`` or ``beta`` is not a number in [0, 1].

    Notes
    -----
    At ``p = 1`` no car ever moves: the current is 0, and the road holds the one car that
    entered cell 0 (bulk density 0 when ``alpha > 0``; the phase is reported as maximal
    current, whose region covers the whole square there).

    Examples
    --------
    >>> open_vmax1_limit(0.25, 0.8, 0.9).current
    0.25
    >>> open_vmax1_limit(0.25, 0.3, 0.6).phase
    'low-density'
    """
    p = check_p(p)
    alpha = check_density(alpha, name="alpha")
    beta = check_density(beta, name="beta")
    q = 1.0 - p
    ac = critical_rate(p)
    if q == 0.0:
        return OpenLimit("maximal-current", 0.0, 0.0, ac)
    if alpha >= ac and beta >= ac:
        return OpenLimit("maximal-current", (1.0 - math.sqrt(p)) / 2.0, 0.5, ac)
    if alpha < beta:
        j = _boundary_current(alpha, q)
        return OpenLimit("low-density", j, _low_density(j, q), ac)
    if beta < alpha:
        j = _boundary_current(beta, q)
        return OpenLimit("high-density", j, 1.0 - _low_density(j, q), ac)
    return OpenLimit("coexistence", _boundary_current(alpha, q), 0.5, ac)
