"""Theory curves: the points of one method at one (vmax, p, options), solved in one call.

A theory method given a list of densities solves them by continuation from fixed densities
(the rungs of :mod:`nasch.theory._densities`, solved once per call), which is faster and
more robust than solving every density cold. A sweep therefore runs the theory points of one
curve as one task (:func:`group_curves`); while the task runs (:func:`theory_curve`),
:func:`~nasch.sweeps.evaluate_point` takes each point's result from one call of the method
with all the task's densities. No density of the call seeds another, so each row is the one
the point gives alone, bit for bit; each point keeps its own key, seed and cache file, and a
resumed sweep, which solves only the densities still missing, gives the fresh table.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

from ..theory import METHODS, get_method
from ._points import Point

__all__ = ["curve_key", "curve_result", "group_curves", "theory_curve"]


def curve_key(point: Point) -> Hashable | None:
    """Return what the points of one theory curve share (``None`` for a point that is no theory).

    Theory points with the same method, ``vmax``, ``p`` and options, differing only in
    density, are one curve.

    Parameters
    ----------
    point : Point
        Any sweep point.

    Returns
    -------
    tuple or None
        ``(kind, vmax, p, options)`` for a point of a theory method, ``None`` for any other.
    """
    if point.kind not in METHODS:
        return None
    return (point.kind, point.vmax, point.p, point.options)


def group_curves(points: Iterable[Point]) -> list[tuple[Point, ...]]:
    """Group the points of a sweep into its tasks.

    The points of each theory curve (:func:`curve_key`) go together, every other point
    alone, in the order of first appearance.

    Parameters
    ----------
    points : iterable of Point
        The points to compute.

    Returns
    -------
    list of tuple of Point
        The tasks: the points of one curve, or one point.
    """
    tasks: dict[Hashable, list[Point]] = {}
    for i, pt in enumerate(points):
        key = curve_key(pt)
        tasks.setdefault(("point", i) if key is None else ("curve", key), []).append(pt)
    return [tuple(task) for task in tasks.values()]


class _Curve:
    """The points of one curve and, once asked for, their results from one method call."""

    def __init__(self, points: Sequence[Point]) -> None:
        self.points = {pt.key: pt for pt in points}
        self.results: dict[str, Any] | None = None

    def result(self, point: Point) -> Any:
        if point.key not in self.points:
            return None
        if self.results is None:
            self.results = self._solve()
        return self.results.get(point.key)

    def _solve(self) -> dict[str, Any]:
        pts = sorted(self.points.values(), key=lambda pt: pt.density)
        first = pts[0]
        method = get_method(first.kind)
        try:
            options = {k: v for k, v in first.options if k != "braking"}
            out = method(first.vmax, first.law, [pt.density for pt in pts], **options)
        except Exception:
            # One density the walk cannot reach fails the whole call: solve every point
            # alone instead, so that only the failing ones become error rows.
            return {}
        return {pt.key: result for pt, result in zip(pts, out, strict=True)}


_ACTIVE: ContextVar[_Curve | None] = ContextVar("nasch_sweep_curve", default=None)


@contextmanager
def theory_curve(points: Sequence[Point]) -> Iterator[None]:
    """Solve the theory points of ``points`` (one curve) together within this block.

    Only the points of a curve (:func:`group_curves`) with at least two densities make
    sense here; the method is called on first demand, so a point function that never asks
    (a custom one) costs nothing.

    Parameters
    ----------
    points : sequence of Point
        The points of one curve; with fewer than two, every point is solved alone.

    Yields
    ------
    None
        Inside the block, :func:`curve_result` gives the points' results.
    """
    token = _ACTIVE.set(_Curve(points) if len(points) > 1 else None)
    try:
        yield
    finally:
        _ACTIVE.reset(token)


def curve_result(point: Point) -> Any:
    """Return the result of ``point`` from the curve being solved, or ``None`` outside one.

    Parameters
    ----------
    point : Point
        A point of the task being computed.

    Returns
    -------
    object or None
        The method's result for the point's density; ``None`` outside a curve, for a point
        that is not one of the curve's, or when the curve's call failed: then the caller
        solves the point alone.
    """
    curve = _ACTIVE.get()
    return None if curve is None else curve.result(point)
