"""One density or a whole fundamental diagram: the two density loops of the theories.

Closed forms evaluate each density on its own (:func:`map_densities`). Iterative methods
share one continuation (:func:`continuation`, :class:`Ladder`): Newton solves along a fixed
ladder of densities (the *rungs* of the method's :class:`Walk`), started cold at one rung and
walked outward from it, each rung from the one before (or from the extrapolation of the two
before), with intermediate densities inserted where a solve fails. Each requested density is
then solved from the interpolation of the two rungs around it (where the walk has one), else
from the last rung before it on the way from the start. So the result at a density is a
function of that density and the method's parameters alone: the other densities of the call
never seed its solve, and one density asked alone, in a list, or again after a resumed sweep
gives the same result, bit for bit. The rungs a call needs are solved once, and their
solutions kept for the next call of the same method and parameters (``key``). A method
supplies three small functions and a few numbers (its :class:`Walk`):

* ``solve(c, x0) -> (result, x)``: the solve at density ``c`` from the guess ``x0``, raising
  :class:`~._solve.ConvergenceError` where it fails (``x`` is the solution in the method's
  unknowns, handed to the next solve);
* ``cold(c) -> (result, x)``: the solve at ``c`` from the method's own starting point
  (either may hand back a function without arguments that makes the result: a rung's is
  never made);
* ``limit(c) -> result | None`` (optional): the closed form at ``c`` where there is one
  (``c = 0``, ``c = 1``), taken without a solve and not used as a starting point.

A scalar density gives one :class:`TheoryResult`, a sequence a list in the caller's order,
whatever order the walk solved them in. Each result's ``seconds`` is the wall time of the
walk to its density (the rungs it needed first included).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Hashable, Sequence
from typing import Any

import numpy as np

from .._limits import MAX_DENSITIES, check_count
from ..params import ParameterError, check_density
from ._result import TheoryResult
from ._solve import ConvergenceError

__all__ = [
    "Ladder",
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
    """Return the validated densities as a list, and whether ``density`` was a scalar.

    Parameters
    ----------
    density : float or sequence of float
        One density or a 1-d sequence of them, each in [0, 1].

    Returns
    -------
    values : list of float
        The densities, in the given order.
    scalar : bool
        Whether ``density`` was a single number.

    Raises
    ------
    ParameterError
        A density outside [0, 1] or not a number, an array of more than one dimension, or
        more densities than :data:`nasch._limits.MAX_DENSITIES` (one result object per value).
    """
    if np.ndim(density) == 0:
        return [check_density(density)], True
    if np.ndim(density) != 1:
        raise ParameterError(
            f"density must be a number or a 1-d list, got shape {np.shape(density)}"
        )
    check_count("density", len(density), MAX_DENSITIES)  # one result object per value
    return [check_density(c) for c in density], False


def map_densities(density: Densities, point: Point) -> TheoryResult | list[TheoryResult]:
    """Validate ``density`` and evaluate ``point`` at each value in the given order.

    This is the density loop of the closed forms.

    Parameters
    ----------
    density : float or sequence of float
        One density or a 1-d sequence of them, each in [0, 1].
    point : callable
        ``point(c, state) -> (result, state)``; ``state`` is ``None`` first, then what the
        previous call handed back.

    Returns
    -------
    TheoryResult or list of TheoryResult
        One result for a scalar ``density``, else a list in the order of ``density``.

    Raises
    ------
    ParameterError
        An invalid ``density`` (see :func:`check_densities`).
    """
    values, scalar = check_densities(density)
    results: list[TheoryResult] = []
    state: Any = None
    for c in values:
        result, state = point(c, state)
        results.append(result)
    return results[0] if scalar else results


def linear_extrapolation(c: float, c0: float, x0: np.ndarray, c1: float, x1: np.ndarray):
    """Return the secant predictor through ``(c0, x0)`` and ``(c1, x1)`` at ``c``.

    Parameters
    ----------
    c : float
        The density to predict at.
    c0, c1 : float
        The densities of the two known solutions, ``c0 != c1``.
    x0, x1 : numpy.ndarray
        The solutions at ``c0`` and ``c1``, of one shape.

    Returns
    -------
    numpy.ndarray
        The linear extrapolation (or interpolation) of ``x`` at ``c``.
    """
    return x1 + (x1 - x0) * ((c - c1) / (c1 - c0))


def geometric_extrapolation(c: float, c0: float, x0: np.ndarray, c1: float, x1: np.ndarray):
    """Return the secant predictor for positive unknowns spanning decades (probabilities).

    The predictor is linear in ``log x``, so small components stay positive; a zero component
    keeps ``x1``.

    Parameters
    ----------
    c : float
        The density to predict at.
    c0, c1 : float
        The densities of the two known solutions, ``c0 != c1``.
    x0, x1 : numpy.ndarray
        The solutions at ``c0`` and ``c1``, of one shape, ``>= 0``.

    Returns
    -------
    numpy.ndarray
        The geometric extrapolation (or interpolation) of ``x`` at ``c``.
    """
    ratio = np.divide(x1, x0, out=np.ones_like(x1), where=(x0 > 0) & (x1 > 0))
    return x1 * ratio ** ((c - c1) / (c1 - c0))


@dataclasses.dataclass(frozen=True)
class Walk:
    """How a method continues in density.

    The rungs are the densities ``c_k`` whose logits ``ln(c / (1 - c))`` are
    ``ln(start / (1 - start)) + k * rung_step`` (every integer ``k``): a density step
    proportional to ``c`` at low density, to ``1 - c`` near the jam, where the solutions
    change fastest.

    Attributes
    ----------
    start : float
        The rung where the walk starts cold, in ``cold_range``.
    rung_step : float
        The logit step between neighbouring rungs (0.2: 0.05 in density at c = 1/2).
    cold_range : (float, float)
        Densities where ``cold`` is trusted: a rung or a density whose warm solve fails is
        solved cold there.
    anchor : float, optional
        Where to start cold when the cold solve at ``start`` fails (then walk from there to
        ``start``); ``None``: raise.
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
    interpolate : callable, optional
        ``(c, c0, x0, c1, x1) -> guess`` at a density ``c`` between two rungs from their
        solutions, tried first (the next rung out is then solved too); ``None``: a density
        starts from the rung before it only.

    Raises
    ------
    ValueError
        If ``start`` is not in (0, 1) or not in ``cold_range``, or ``rung_step <= 0``.
    """

    start: float = 0.5
    rung_step: float = 0.2
    cold_range: tuple[float, float] = (0.0, 1.0)
    anchor: float | None = None
    geometric: bool = False
    max_depth: int = 12
    extrapolate: Callable | None = None
    max_extrapolation: float | None = None
    interpolate: Callable | None = None

    def __post_init__(self) -> None:
        lo, hi = self.cold_range
        if not (0.0 < self.start < 1.0 and lo <= self.start <= hi and self.rung_step > 0.0):
            raise ValueError(f"a walk needs a start in (0, 1) and its cold range: {self}")


@functools.lru_cache(maxsize=16)
def _kept_rungs(key: Hashable) -> dict:
    """Return the rung solutions kept between calls for ``key``.

    ``key`` names a method, its parameters and its walk (see :func:`continuation`): a sweep's
    theory points, asked one at a time, reuse them. The 16 keys used last are kept.
    """
    return {}


def _result_of(made: Any) -> TheoryResult:
    """Return a method's result, made now if the method handed over how to make it."""
    return made() if callable(made) else made


class Ladder:
    """The solutions of one method on the rungs of its :class:`Walk`, solved on demand.

    :meth:`result` gives the result at any density; it depends on that density alone (see
    the module docstring). A rung keeps only its solution ``x`` (read-only), never a result,
    and a rung that could not be reached is remembered as such; ``key`` (hashable, naming
    the method and every parameter of ``solve`` and ``cold``) shares them between ladders.

    ``solve`` and ``cold`` may return, in place of the result, a function without arguments
    that makes it: a rung's result is never asked for, so it costs only its solve.

    Parameters
    ----------
    solve : callable
        ``solve(c, x0) -> (result, x)``, the solve at ``c`` from the guess ``x0`` (see the
        module docstring).
    cold : callable
        ``cold(c) -> (result, x)``, the solve at ``c`` from the method's own starting point.
    walk : Walk
        The rungs, step limits and cold starts.
    limit : callable, optional
        ``limit(c) -> result | None``, the closed form at ``c`` where there is one.
    key : hashable, optional
        Names the method and every parameter of ``solve`` and ``cold``; ladders of the same
        ``key`` and ``walk`` share their rungs. ``None``: the rungs are this ladder's own.
    """

    def __init__(self, solve: Solve, cold, walk: Walk, limit=None, key: Hashable = None) -> None:
        self.solve, self.cold, self.walk, self.limit = solve, cold, walk, limit
        self._logit = float(np.log(walk.start / (1.0 - walk.start)))
        # Rung index -> its solution x, or the error that stopped the walk there.
        self._solved: dict[int, np.ndarray | ConvergenceError] = {}
        if key is not None:
            self._solved = _kept_rungs((key, walk))

    # -- the rungs ----------------------------------------------------------------------------
    def rung(self, j: int) -> float:
        """Return the density of rung ``j`` (rung 0 is the start).

        Parameters
        ----------
        j : int
            The rung index, any integer (negative: below the start).

        Returns
        -------
        float
            The density whose logit is ``ln(start / (1 - start)) + j * rung_step``.
        """
        if j == 0:
            return self.walk.start
        t = self._logit + j * self.walk.rung_step
        # The logistic function, written so that neither side overflows.
        return float(1.0 / (1.0 + np.exp(-t)) if t >= 0 else np.exp(t) / (1.0 + np.exp(t)))

    def _inner(self, j: int) -> int | None:
        """Return the rung that rung ``j`` is reached from (``None`` for the start)."""
        if j == 0:
            return None
        return j - 1 if j > 0 else j + 1

    def _outer(self, j: int, c: float) -> int | None:
        """Return the rung after rung ``j`` on the way out to ``c``.

        ``None`` where it rounds to a density of 0 or 1.
        """
        k = j + 1 if c > self.rung(j) else j - 1
        return k if 0.0 < self.rung(k) < 1.0 else None

    def _base(self, c: float) -> int | None:
        """Return the last rung strictly before ``c`` (in (0, 1)) on the way out from the start.

        ``None``: ``c`` is the start itself.
        """
        if c == self.walk.start:
            return None
        j = 0
        if c > self.walk.start:
            while self.rung(j + 1) < c:
                j += 1
        else:
            while self.rung(j - 1) > c:
                j -= 1
        return j

    def _trail(self, j: int) -> list[tuple[float, np.ndarray]]:
        """Return the solutions of rung ``j`` and of the rung before it (the predictor's base)."""
        inner = self._inner(j)
        trail = [] if inner is None else [(self.rung(inner), self._solved[inner])]
        return [*trail, (self.rung(j), self._solved[j])]

    def _solve_rungs(self, j: int) -> np.ndarray | ConvergenceError:
        """Return the solution of rung ``j``, solving the rungs on the way to it first."""
        todo = []
        k = j
        while k is not None and k not in self._solved:
            todo.append(k)
            k = self._inner(k)
        for k in reversed(todo):
            try:
                x = self._solve(self.rung(k), self._inner(k))[1]
            except ConvergenceError as err:
                x = err
            else:
                x = np.array(x, dtype=float)
                x.flags.writeable = False  # shared by every later solve from this rung
            self._solved[k] = x
        return self._solved[j]

    def _solve(self, c: float, base: int | None, guess=None) -> tuple[Any, np.ndarray]:
        """Return ``(result, x)`` at ``c``, reached from rung ``base`` or the start.

        Rung ``base`` is solved already; ``guess`` is tried first.
        """
        if base is None:
            return self._cold_start(c)
        stopped = self._solved[base]
        if isinstance(stopped, ConvergenceError):
            # The walk out stopped before ``c``: cold where that is trusted. (A new error
            # each time: raising the kept one again would grow its traceback.)
            if not self._cold_ok(c):
                raise ConvergenceError(str(stopped), stopped.report) from None
            return self.cold(c)
        path = self._trail(base)
        result = _step(c, path, self.solve, self.cold, self.walk, 0, guess)
        return result, path[-1][1]

    def _between(self, c: float, base: int) -> np.ndarray | None:
        """Return the walk's interpolation at ``c`` between rung ``base`` and the next one out."""
        interpolate = self.walk.interpolate
        outer = self._outer(base, c)
        if interpolate is None or outer is None:
            return None
        x_out, x_in = self._solve_rungs(outer), self._solved[base]
        if isinstance(x_out, ConvergenceError) or isinstance(x_in, ConvergenceError):
            return None
        return interpolate(c, self.rung(outer), x_out, self.rung(base), x_in)

    def _cold_ok(self, c: float) -> bool:
        lo, hi = self.walk.cold_range
        return lo <= c <= hi

    def _cold_start(self, c: float) -> tuple[Any, np.ndarray]:
        try:
            return self.cold(c)
        except ConvergenceError:
            anchor = self.walk.anchor
            if anchor is None or anchor == c:
                raise
        path = [(anchor, self.cold(anchor)[1])]
        return _step(c, path, self.solve, self.cold, self.walk, 0), path[-1][1]

    # -- the densities asked for ----------------------------------------------------------------
    def result(self, c: float) -> TheoryResult:
        """Return the result at density ``c``, a function of ``c`` alone.

        Parameters
        ----------
        c : float
            The density, in [0, 1] (validated by the caller).

        Returns
        -------
        TheoryResult
            The method's result at ``c``; its ``seconds`` is the wall time of this call (the
            rungs it needed first included).

        Raises
        ------
        ConvergenceError
            Where no path reaches ``c``.
        """
        start = time.perf_counter()
        result = self.limit(c) if self.limit is not None else None
        if result is None:
            if not 0.0 < c < 1.0:  # no rung lies beyond: only a cold solve can give it
                result = self.cold(c)[0]
            else:
                base = self._base(c)
                guess = None
                if base is not None:
                    self._solve_rungs(base)
                    guess = self._between(c, base)
                result = self._solve(c, base, guess)[0]
        return dataclasses.replace(_result_of(result), seconds=time.perf_counter() - start)


def continuation(
    density: Densities,
    solve: Solve,
    cold: Callable[[float], tuple[TheoryResult, np.ndarray]],
    *,
    limit: Callable[[float], TheoryResult | None] | None = None,
    walk: Walk | None = None,
    key: Hashable = None,
) -> TheoryResult | list[TheoryResult]:
    """Solve at every density of ``density`` by continuation (see the module docstring).

    Parameters
    ----------
    density : float or sequence of float
        Densities in [0, 1].
    solve, cold, limit : callable
        The method's solves (see the module docstring and :class:`Ladder`).
    walk : Walk, optional
        Its rungs, step limits and cold starts (default: ``Walk()``).
    key : hashable, optional
        Names the method and all the parameters of its solves: the rungs solved are kept
        for the next call with the same ``key`` (a few keys are kept).

    Returns
    -------
    TheoryResult or list of TheoryResult
        One result per density, in the order of ``density``; each the same, bit for bit,
        as ``continuation`` gives for that density alone.

    Raises
    ------
    ParameterError
        A density outside [0, 1] or not a number.
    ConvergenceError
        Where no path reaches a density.
    """
    values, scalar = check_densities(density)
    ladder = Ladder(solve, cold, Walk() if walk is None else walk, limit, key)
    results: list[TheoryResult | None] = [None] * len(values)
    # In increasing density: each rung is solved when the first density needs it.
    for i in sorted(range(len(values)), key=values.__getitem__):
        results[i] = ladder.result(values[i])
    return results[0] if scalar else results


def _step(c, path, solve, cold, walk: Walk, depth: int, first=None) -> TheoryResult:
    """Solve at ``c`` from the end of ``path``, bisecting the step where that fails.

    ``first``, a guess, is tried before.
    """
    c1, x1 = path[-1]
    guesses = [x1]
    near = walk.max_extrapolation is None or abs(c - c1) <= walk.max_extrapolation
    if walk.extrapolate is not None and near and len(path) >= 2 and path[-2][0] != c1:
        c0, x0 = path[-2]
        guesses.insert(0, walk.extrapolate(c, c0, x0, c1, x1))
    if first is not None:
        guesses.insert(0, first)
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
