"""The open-road sweeps of the report: phase diagrams over (alpha, beta) and a long profile.

Grids of ``n x n`` entrance and exit probabilities at the cell centres ``(k + 1/2) / n``:
with ``n`` even, 1/2 (the vmax = 1 critical rate at p = 1/4) is a cell edge, never a point,
so no point sits on a phase boundary of the vmax = 1 diagram. The diagonal ``alpha = beta``
is the coexistence line there; the claims leave those points out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sweeps import Point

__all__ = [
    "OPEN_PROFILE",
    "OPEN_P_VMAX1",
    "OPEN_P_VMAX5",
    "OPEN_RUNS",
    "OPEN_SWEEPS",
    "OpenRun",
    "open_exact_points",
    "open_grid_points",
    "open_profile_points",
    "open_rates",
]

#: Braking probability of the vmax = 1 diagram (critical rate 1 - sqrt(p) = 1/2).
OPEN_P_VMAX1 = 0.25
#: Braking probabilities of the vmax = 5 diagrams.
OPEN_P_VMAX5 = (0.25, 0.5)
#: The maximal-current profile: vmax = 5, p = 1/2, alpha = beta = 1 (the vmax = 5 diagram at
#: p = 1/2 puts this corner in its plateau of the current; at p = 1/4 the entrance, at most
#: one car every second step, limits the current below the ring's maximum).
OPEN_PROFILE = dict(vmax=5, p=0.5, alpha=1.0, beta=1.0)
#: Sweep names: the vmax = 1 diagram (with its enumeration and limit), vmax = 5, the profile.
OPEN_SWEEPS = ("open_vmax1", "open_vmax5", "open_profile")
#: Road lengths of the enumeration that gives the finite-road correction of the maximal
#: current (fit ``J + b/L + c/L^2``, ``docs/exact.md``, section 4).
EXACT_LENGTHS = (8, 10, 12)


@dataclass(frozen=True)
class OpenRun:
    """Effort of the open-road sweeps at one report size.

    ``n`` rates per axis, roads of ``length`` cells, ``steps`` measured steps after
    ``warmup``, ``replicas`` roads per point (many: the error bars of the claims come from
    them, and with few replicas their ratios to the errors have heavy tails); the profile:
    ``copies`` independent points (the jackknife samples of the exponent) of
    ``profile_replicas`` roads of ``profile_length`` cells, ``profile_steps`` after
    ``profile_warmup`` (the maximal-current phase relaxes in a time growing as ``length**1.5``).
    """

    n: int
    length: int
    steps: int
    warmup: int
    replicas: int
    profile_length: int
    copies: int
    profile_replicas: int
    profile_steps: int
    profile_warmup: int


OPEN_RUNS = {
    "tiny": OpenRun(4, 100, 1000, 1000, 8, 200, 4, 2, 2000, 4000),
    "quick": OpenRun(8, 300, 6000, 6000, 16, 1000, 8, 4, 20000, 40000),
    "full": OpenRun(16, 600, 20000, 20000, 32, 4000, 16, 4, 40000, 200000),
}


def open_rates(n: int) -> list[float]:
    """Return the rates ``(k + 1/2) / n`` for ``k = 0 .. n-1``.

    Parameters
    ----------
    n : int
        Rates per axis.

    Returns
    -------
    list of float
        The rates, rounded to 10 decimals.
    """
    return [round((k + 0.5) / n, 10) for k in range(n)]


def _run(name: str) -> OpenRun:
    return OPEN_RUNS.get(name, OPEN_RUNS["quick"])


def open_grid_points(name: str, vmax: int, p: float) -> list[Point]:
    """Return the Monte Carlo points over the (alpha, beta) grid of size ``name``.

    Parameters
    ----------
    name : str
        Report size name (its :class:`OpenRun`; that of ``"quick"`` for a name not listed).
    vmax : int
        Maximum velocity.
    p : float
        Braking probability.

    Returns
    -------
    list of Point
        Points of kind ``"open"``, one per (alpha, beta).
    """
    run = _run(name)
    rates = open_rates(run.n)
    opts = dict(length=run.length, steps=run.steps, warmup=run.warmup, replicas=run.replicas)
    return [
        Point("open", vmax, p, 0.0, dict(alpha=a, beta=b, **opts)) for a in rates for b in rates
    ]


def open_exact_points(name: str, p: float) -> list[Point]:
    """Return the exact vmax = 1 points: the long-road limit and the short-road enumerations.

    The long-road limit (kind ``"open-limit"``) is at every grid point, the enumeration of
    short roads (kind ``"open-exact"``, L in ``EXACT_LENGTHS``) at the points of the
    maximal-current phase, ``alpha, beta >= 1 - sqrt(p)`` (their finite-road correction).

    Parameters
    ----------
    name : str
        Report size name (its :class:`OpenRun`; that of ``"quick"`` for a name not listed).
    p : float
        Braking probability.

    Returns
    -------
    list of Point
        The limit points, then the enumeration points.
    """
    rates = open_rates(_run(name).n)
    ac = 1.0 - np.sqrt(p)
    out = [Point("open-limit", 1, p, 0.0, dict(alpha=a, beta=b)) for a in rates for b in rates]
    out += [
        Point("open-exact", 1, p, 0.0, dict(alpha=a, beta=b, length=n))
        for a in rates
        for b in rates
        if a >= ac and b >= ac
        for n in EXACT_LENGTHS
    ]
    return out


def open_profile_points(name: str) -> list[Point]:
    """Return ``copies`` independent runs of the maximal-current road (:data:`OPEN_PROFILE`).

    Parameters
    ----------
    name : str
        Report size name (its :class:`OpenRun`; that of ``"quick"`` for a name not listed).

    Returns
    -------
    list of Point
        Points of kind ``"open"``, told apart by the option ``copy``.
    """
    run = _run(name)
    opts = dict(
        alpha=OPEN_PROFILE["alpha"],
        beta=OPEN_PROFILE["beta"],
        length=run.profile_length,
        steps=run.profile_steps,
        warmup=run.profile_warmup,
        replicas=run.profile_replicas,
    )
    vmax, p = OPEN_PROFILE["vmax"], OPEN_PROFILE["p"]
    return [Point("open", vmax, p, 0.0, dict(copy=k, **opts)) for k in range(run.copies)]
