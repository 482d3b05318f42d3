"""The point kind ``p1-exhaustive``: the stationary flows at p = 1 from every start of a ring.

At p = 1 the dynamics is deterministic, so a small ring's stationary flows are found by
exhaustion: every configuration of ``cars`` cars (every cell set, every velocity
``0..vmax``) is run ``length`` steps (enough: the flow only falls) and its flow measured
over the next ``length`` steps (the paper's Sec. 5.2: no metastable states at vmax = 1, a
second branch at vmax = 2). A point is one ring: ``vmax``, ``p = 1``, the option ``length``
and ``density = cars / length`` (the table has ``length`` as the option's column); its row
holds ``cars``, ``configurations``, the distinct flows (rounded to 1e-12, ``;``-separated,
as text) and the largest.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ..lattice import format_configuration
from ..params import ParameterError
from ._points import Point

__all__ = ["evaluate_p1_exhaustive"]


def evaluate_p1_exhaustive(point: Point) -> dict[str, Any]:
    """Compute the row of one ``p1-exhaustive`` point (module docstring).

    Parameters
    ----------
    point : Point
        The ring: ``vmax``, ``p`` (1), ``density`` and the option ``length``.

    Returns
    -------
    dict
        ``cars``, ``configurations``, ``flows`` and ``max_flow``.

    Raises
    ------
    ParameterError
        ``p`` other than 1, or a ``density`` that is no whole number of cars on the ring.
    """
    # The engine with the first point that needs it, as for the other simulation kinds.
    from ..simulate import spacetime

    if point.p != 1.0:
        raise ParameterError(f"p1-exhaustive needs p = 1, got {point.p}")
    length = int(point.option("length"))
    cars = round(point.density * length)
    if abs(cars - point.density * length) > 1e-9:
        raise ParameterError(
            f"density must be a whole number of cars on length={length}, got {point.density}"
        )
    flows = []
    for cells in itertools.combinations(range(length), cars):
        for vel in itertools.product(range(point.vmax + 1), repeat=cars):
            cfg = format_configuration(np.array(cells), np.array(vel), length)
            grid = np.asarray(
                spacetime(point.vmax, 1.0, init=cfg, steps=length, warmup=length, seed=0)
            )
            flows.append(np.where(grid > 0, grid, 0).sum() / grid.size)
    flows = np.asarray(flows)
    distinct = np.unique(np.round(flows, 12))
    return {
        "cars": cars,
        "configurations": int(flows.size),
        "flows": ";".join(f"{f:g}" for f in distinct),
        "max_flow": float(flows.max()),
    }
