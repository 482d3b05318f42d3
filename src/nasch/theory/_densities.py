"""One density or a whole fundamental diagram: the two density loops of the theories.

Closed forms evaluate each density on its own (:func:`map_densities`). Iterative methods
share one continuation walk (:func:`continuation`): the densities are solved in increasing
order (those below the range where the method's cold start is trusted first, decreasing),
each Newton solve starting from the nearest solution so far (or from the extrapolation of
the two before), with intermediate densities inserted where a solve fails.
A method supplies three small functions and a few numbers (its :class:`Walk`):

* ``solve(c, x0) -> (result, x)``: the solve at density ``c`` from the guess ``x0``, raising
  :class:`~._solve.ConvergenceError` where it fails (``x`` is the solution in the method's
  unknowns, handed to the next solve);
* ``cold(c) -> (result, x)``: the solve at ``c`` from the method's own starting point;
* ``limit(c) -> result | None`` (optional): the closed form at ``c`` where there is one
  (``c = 0``, ``c = 1``), taken without a solve and not used as a starting point.

A scalar density gives one :class:`TheoryResult`, a sequence a list in the caller's order,
whatever order the walk solved them in. Each result's ``seconds`` is the wall time of the
walk to its density (intermediate solves included).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._limits import MAX_DENSITIES, check_count
from ..params import ParameterError, check_density
from ._result import TheoryResult
from ._solve import ConvergenceError

__all__ = [
    "Walk",
    "check_densities",
    "continuation",
    "geometric_extrapolation",
    "linear_extrapolation",
    "map_densities",
]

Densities = float | Sequence[float] | np.ndarray
Point = Callable[[float, Any], tuple[TheoryResult, Any]]
Solve = Callable[[float, np.ndarray], tuple[TheoryResult, np.ndarray]]


def check_densities(density: Densities) -> tuple[list[float], bool]:
    """The validated densities as a list, and whether ``density`` was a scalar."""
    if np.ndim(density) == 0:
        return [check_density(density)], True
    if np.ndim(density) != 1:
        raise ParameterError(
            f"density must be a number or a 1-d list, got shape {np.shape(density)}"
        )
    check_count("density", len(density), MAX_DENSITIES)  # one result object per value
    return [check_density(c) for c in density], False


def map_densities(density: Densities, point: Point) -> TheoryResult | list[TheoryResult]:
    """Validate ``density`` and evaluate ``point(c, state) -> (result, state)`` at each value
    in the given order (closed forms; ``state`` is ``None`` first)."""
    values, scalar = check_densities(density)
    results: list[TheoryResult] = []
    state: Any = None
    for c in values:
        result, state = point(c, state)
        results.append(result)
    return results[0] if scalar else results


def linear_extrapolation(c: float, c0: float, x0: np.ndarray, c1: float, x1: np.ndarray):
    """Secant predictor through ``(c0, x0)`` and ``(c1, x1)`` at ``c``."""
    return x1 + (x1 - x0) * ((c - c1) / (c1 - c0))


def geometric_extrapolation(c: float, c0: float, x0: np.ndarray, c1: float, x1: np.ndarray):
    """Secant predictor for positive unknowns spanning decades (probabilities): linear in
    ``log x``, so small components stay positive; a zero component keeps ``x1``."""
    ratio = np.divide(x1, x0, out=np.ones_like(x1), where=(x0 > 0) & (x1 > 0))
    return x1 * ratio ** ((c - c1) / (c1 - c0))


@dataclasses.dataclass(frozen=True)
class Walk:
    """How a method continues in density.

    Attributes
    ----------
    cold_range : (float, float)
        Densities where ``cold`` is trusted; a first density outside is reached from the
        nearest end of the range.
    anchor : float, optional
        Where to start cold when the cold solve at the first density fails (then walk from
        there); ``None``: raise.
    max_ratio : float, optional
        Largest density ratio of one step; longer steps are cut into equal geometric hops.
    geometric : bool
        Bisect a failing step at the geometric (else arithmetic) mean of its ends.
    max_depth : int
        Bisection depth at which a failing step gives up (then ``cold`` at the target if the
        target lies in ``cold_range``, else the error is raised).
    extrapolate : callable, optional
        ``(c, c0, x0, c1, x1) -> guess`` from the last two solutions, tried before the last
        solution itself; ``None``: warm starts only.
    max_extrapolation : float, optional
        Longest density step over which ``extrapolate`` is tried. A secant over a long step
        guesses worse than the last solution itself, and a Newton solve that fails from it
        costs its full iteration limit; ``None``: no limit.
    """

    cold_range: tuple[float, float] = (0.0, 1.0)
    anchor: float | None = None
    max_ratio: float | None = None
    geometric: bool = False
    max_depth: int = 12
    extrapolate: Callable | None = None
    max_extrapolation: float | None = None


def continuation(
    density: Densities,
    solve: Solve,
    cold: Callable[[float], tuple[TheoryResult, np.ndarray]],
    *,
    limit: Callable[[float], TheoryResult | None] | None = None,
    walk: Walk | None = None,
) -> TheoryResult | list[TheoryResult]:
    """Solve at every density of ``density`` by continuation (see the module docstring).

    Parameters
    ----------
    density : float or sequence of float
        Densities in [0, 1].
    solve, cold, limit : callable
        The method's solves (see the module docstring).
    walk : Walk, optional
        Its step limits and cold starts (default: ``Walk()``).

    Returns
    -------
    TheoryResult or list of TheoryResult
        One result per density, in the order of ``density``.

    Raises
    ------
    ParameterError
        A density outside [0, 1] or not a number.
    ConvergenceError
        Where no path reaches a density.
    """
    values, scalar = check_densities(density)
    walk = Walk() if walk is None else walk
    path: list[tuple[float, np.ndarray]] = []  # every solution so far, in walk order
    results: list[TheoryResult | None] = [None] * len(values)
    for i in _walk_order(values, walk):
        start = time.perf_counter()
        c = values[i]
        result = limit(c) if limit is not None else None
        if result is None:
            result = _reach(c, path, solve, cold, walk)
        results[i] = dataclasses.replace(result, seconds=time.perf_counter() - start)
    return results[0] if scalar else results


def _walk_order(values: list[float], walk: Walk) -> list[int]:
    """The indices of ``values`` in walk order: away from where the cold starts are trusted.

    Densities below ``walk.cold_range`` come first, in decreasing order (each is reached from
    the denser solution before it, the direction in which these methods continue well: a
    long step up from a sparse solution fails and is bisected), then the others increasing.
    """
    order = sorted(range(len(values)), key=values.__getitem__)
    lo = walk.cold_range[0]
    return [i for i in reversed(order) if values[i] < lo] + [i for i in order if values[i] >= lo]


def _reach(c, path, solve, cold, walk: Walk) -> TheoryResult:
    """The result at ``c``, walking from the nearest density of ``path`` (appended to) or
    cold."""
    if not path:
        lo, hi = walk.cold_range
        first = min(max(c, lo), hi)
        try:
            result, x = cold(first)
        except ConvergenceError:
            if walk.anchor is None or walk.anchor == first:
                raise
            first = walk.anchor
            result, x = cold(first)
        path.append((first, x))
        if first == c:
            return result
    near = min(range(len(path)), key=lambda k: (abs(path[k][0] - c), -k))
    if near != len(path) - 1:
        # Walking back from the end of the path can cost more than a cold start (the walk to
        # the densities below the cold range ends far from the ones above it): restart from
        # the nearest solution, after the one it was reached from (the predictor's base; the
        # first solution repeated has none).
        path += [path[near - 1] if near else path[near], path[near]]
    c_from = path[-1][0]
    hops = 1
    if walk.max_ratio is not None:
        hops = max(1, int(np.ceil(abs(np.log(c / c_from)) / np.log(walk.max_ratio))))
    for k in range(1, hops):
        _step(c_from * (c / c_from) ** (k / hops), path, solve, cold, walk, 0)
    return _step(c, path, solve, cold, walk, 0)


def _step(c, path, solve, cold, walk: Walk, depth: int) -> TheoryResult:
    """Solve at ``c`` from the end of ``path``, bisecting the step where that fails."""
    c1, x1 = path[-1]
    guesses = [x1]
    near = walk.max_extrapolation is None or abs(c - c1) <= walk.max_extrapolation
    if walk.extrapolate is not None and near and len(path) >= 2 and path[-2][0] != c1:
        c0, x0 = path[-2]
        guesses.insert(0, walk.extrapolate(c, c0, x0, c1, x1))
    error = None
    for guess in guesses:
        if not np.all(np.isfinite(guess)):
            continue  # an extrapolation that overflowed
        try:
            result, x = solve(c, guess)
        except ConvergenceError as err:
            error = err
            continue
        path.append((c, x))
        return result
    if depth < walk.max_depth and c != c1:
        mid = float(np.sqrt(c1 * c)) if walk.geometric else 0.5 * (c1 + c)
        try:
            _step(mid, path, solve, cold, walk, depth + 1)
            return _step(c, path, solve, cold, walk, depth + 1)
        except ConvergenceError as err:
            error = err
    if depth > 0 or not walk.cold_range[0] <= c <= walk.cold_range[1]:
        raise error
    result, x = cold(c)
    path.append((c, x))
    return result
