"""The pieces every sweep of the report is made of.

They are a run size, a sweep, the simulation points of a size and the densities of the
theory curves. :mod:`nasch.report._plan` (the paper's sweeps) and
:mod:`nasch.report._plan_beyond` (those of "Beyond the paper") build their sweeps from these.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..sweeps import Point, grid

__all__ = ["CURVE_DENSITIES", "OBSERVABLES", "Size", "SweepSpec", "curve_only"]


@dataclass(frozen=True)
class Size:
    """Monte Carlo effort of one report size.

    ``length`` cells per ring, ``warmup`` discarded steps, ``steps`` measured steps,
    ``replicas`` independent rings per point (the error bars come from them); ``slow_warmup``
    replaces ``warmup`` at p <= 0.01 and at p = 0, where relaxation is slow. ``step`` is the
    density spacing of the fundamental diagrams; ``xi_p`` the braking probabilities of the
    correlation-length simulation.
    """

    name: str
    length: int
    warmup: int
    steps: int
    replicas: int
    slow_warmup: int
    step: float
    xi_p: tuple[float, ...]
    clusters: tuple[int, ...] = (1, 2, 3, 4, 5)
    spacetime: tuple[int, int] = (100, 150)  # cells, steps shown
    note: str = field(default="", compare=False)

    def densities(self) -> list[float]:
        """Return the fundamental-diagram densities ``step, 2 step, ..., 1 - step``.

        0.2 and 0.5 are always included: the jam-size and correlation-length figures use them.

        Returns
        -------
        list of float
            The densities, sorted, rounded to 10 decimals.
        """
        n = round(1 / self.step)
        values = {round(k / n, 10) for k in range(1, n)} | {0.2, 0.5}
        return sorted(values)

    def to_dict(self) -> dict:
        """Return the fields as a dict (:func:`dataclasses.asdict`), for the page's header.

        Returns
        -------
        dict
            Field name -> value, ``note`` included.
        """
        return asdict(self)


@dataclass(frozen=True)
class SweepSpec:
    """One sweep of the report: its name, what it is for, and its points."""

    name: str
    purpose: str
    points: list[Point]
    #: Densities whose theory rows only draw the figures' curves (:data:`CURVE_DENSITIES`
    #: off the simulation grid); the claims compare at the simulation densities and never
    #: read them.
    curves: tuple[float, ...] = ()


#: The observables the figures and claims read (the density correlation only where needed:
#: its exponential fit is meaningless at p = 0 and p = 1).
OBSERVABLES = ("flow", "detector", "headway", "jams", "clusters")


def _sim(size: Size, vmax, p, densities, **extra) -> list[Point]:
    """Return simulation points with ``size``'s effort, measuring :data:`OBSERVABLES`.

    The warm-up is the size's slow one where every p <= 0.01; ``extra`` options replace or
    add to these.
    """
    slow = np.all(np.asarray(p, float) <= 0.01)
    opts = dict(
        length=size.length,
        warmup=size.slow_warmup if slow else size.warmup,
        steps=size.steps,
        replicas=size.replicas,
        observables=OBSERVABLES,
    )
    opts.update(extra)
    return grid("simulate", vmax, p, densities, **opts)


#: Densities of every theory curve drawn against density: c = k/120, k = 1..119, whatever
#: the simulation grid, so that a curve shows its shape (a peak between simulation
#: densities is not cut to a kink). The grid holds 1/(vmax+1) for vmax = 1, 2, 3, 5 (the
#: kinks of the p = 0 and p = 1 limits), and none of its points is one of the sweep
#: ``update``'s theory densities (multiples of 0.005 that are not multiples of 0.025): k/120
#: is a multiple of 0.005 only when it is one of 0.025. Each theory is solved on these and
#: on the simulation densities (where the claims compare), as one warm-started curve.
CURVE_DENSITIES = tuple(round(k / 120, 10) for k in range(1, 120))


def curve_only(densities) -> tuple[float, ...]:
    """Return the densities of :data:`CURVE_DENSITIES` that are not among ``densities``.

    Parameters
    ----------
    densities : iterable of float
        The simulation densities (equal within 1e-9).

    Returns
    -------
    tuple of float
        The curve-only densities, in increasing order.
    """
    dens = np.asarray([float(c) for c in densities])
    return tuple(c for c in CURVE_DENSITIES if not np.any(np.abs(dens - c) < 1e-9))


def _curve(densities) -> list[float]:
    """Return the simulation ``densities`` (as given) and :func:`curve_only` of them, sorted."""
    return sorted([float(c) for c in densities] + list(curve_only(densities)))
