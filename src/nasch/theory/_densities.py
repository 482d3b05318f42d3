"""One density or a whole fundamental diagram: the loop every theory shares.

A method solves one density point with ``point(c, warm) -> (result, state)``; ``warm`` is the
``state`` returned for the previous density (``None`` first), so an iterative method starts
from the neighbouring solution. A scalar density gives one :class:`TheoryResult`, a sequence
gives a list in the same order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..params import ParameterError, check_density
from ._result import TheoryResult

__all__ = ["map_densities"]

Point = Callable[[float, Any], tuple[TheoryResult, Any]]


def map_densities(
    density: float | Sequence[float] | np.ndarray, point: Point
) -> TheoryResult | list[TheoryResult]:
    """Validate ``density`` and evaluate ``point`` at each value, warm-starting in order."""
    if np.ndim(density) == 0:
        return point(check_density(density), None)[0]
    if np.ndim(density) != 1:
        raise ParameterError(
            f"density must be a number or a 1-d list, got shape {np.shape(density)}"
        )
    values = [check_density(c) for c in density]
    results: list[TheoryResult] = []
    state: Any = None
    for c in values:
        result, state = point(c, state)
        results.append(result)
    return results
