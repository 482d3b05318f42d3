"""One vocabulary of results: the names every result type gives the quantities it shares.

A Monte Carlo run (:class:`~nasch.observables.result.SimulationResult`, numbers are
:class:`~nasch.estimates.Estimate`), an analytical method
(:class:`~nasch.theory.TheoryResult`, plain numbers) and an exact enumeration
(:class:`~nasch.exact.ExactResult`, plain numbers) call the same stationary quantity by the
same attribute and JSON key, listed once in :data:`QUANTITIES`. All three derive from
:class:`StationaryResult`, so sweeps and figures read any of them by these names, without a
renaming table in between.

This module imports nothing of nasch: the theories depend only on the parameters and their
solver, and may use it as well as the observables and the exact enumeration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

__all__ = [
    "CLUSTER3_KEYS",
    "DIAGNOSTICS",
    "QUANTITIES",
    "Quantity",
    "StationaryResult",
    "column",
    "plain_list",
]

#: Keys of the occupation 3-clusters ``P(n_j, n_{j+1}, n_{j+2})``, ``"000"`` .. ``"111"``
#: (occupation numbers of three consecutive cells, in binary order).
CLUSTER3_KEYS: tuple[str, ...] = tuple(f"{a}{b}{c}" for a in "01" for b in "01" for c in "01")


@dataclass(frozen=True)
class Quantity:
    """A stationary quantity that several result types carry under one name.

    Attributes
    ----------
    name : str
        Attribute of the result and key of its JSON.
    kind : {"scalar", "array", "cluster3"}
        A number, a distribution indexed from ``first``, or a dict keyed by
        :data:`CLUSTER3_KEYS`.
    column : str
        Stem of the sweep-table columns (``headway_3``, ``cluster3_011``); part of the
        table format of ``nasch sweep`` and of cached sweep points, so it stays as it is.
    first : int
        Index of entry 0 of an array (jam sizes start at ``n = 1``).
    doc : str
        What the quantity is.
    """

    name: str
    kind: Literal["scalar", "array", "cluster3"]
    column: str
    first: int
    doc: str


#: Every quantity that more than one result type carries, in the order of the tables.
QUANTITIES: tuple[Quantity, ...] = (
    Quantity("flow", "scalar", "flow", 0, "Cars passing a bond per step."),
    Quantity("mean_velocity", "scalar", "mean_velocity", 0, "Cells per step and car."),
    Quantity("correlation_length", "scalar", "correlation_length", 0, "Decay length of C(r)."),
    Quantity(
        "mean_time_headway",
        "scalar",
        "mean_time_headway",
        0,
        "Mean number of steps between consecutive cars passing a fixed bond.",
    ),
    Quantity("g", "array", "g", 0, "g[alpha]: probability that a car moves alpha cells."),
    Quantity(
        "velocity_distribution",
        "array",
        "velocity",
        0,
        "Probability of velocity v in the result's ordering (R2341: entry 0 is 0).",
    ),
    Quantity(
        "headway_distribution",
        "array",
        "headway",
        0,
        "P_n: probability that a car has n empty cells in front.",
    ),
    Quantity(
        "jam_sizes",
        "array",
        "jam_size",
        1,
        "C_n: fraction of jams (runs of occupied cells) of n cars, at index n - 1.",
    ),
    Quantity(
        "jam_distances",
        "array",
        "jam_distance",
        1,
        "Distance d (cells) from a stopped car to the next stopped car ahead, at index d - 1.",
    ),
    Quantity(
        "jam_spacing",
        "array",
        "jam_spacing",
        2,
        "Distance d >= 2 (cells) from the front car of a jam (maximal run of adjacent stopped "
        "cars) to the rear car of the next jam ahead, at index d - 2.",
    ),
    Quantity(
        "time_headway",
        "array",
        "time_headway",
        1,
        "Steps t between consecutive cars passing a fixed bond, at index t - 1.",
    ),
    Quantity(
        "cluster3_occupation",
        "cluster3",
        "cluster3",
        0,
        "P(n_j, n_{j+1}, n_{j+2}) keyed by CLUSTER3_KEYS.",
    ),
)

#: How a solved result converged: max-norm residual and solver iterations.
DIAGNOSTICS: tuple[str, ...] = ("residual", "iterations")

_BY_NAME = {q.name: q for q in QUANTITIES}
_NAMES = frozenset(_BY_NAME)


def column(name: str) -> str:
    """Return the sweep-table column stem of the shared quantity ``name``.

    Parameters
    ----------
    name : str
        A name of :data:`QUANTITIES`.

    Returns
    -------
    str
        The stem: ``"headway"`` for ``"headway_distribution"`` (columns ``headway_0``,
        ``headway_1``, ...).

    Raises
    ------
    KeyError
        ``name`` is not in :data:`QUANTITIES`.
    """
    if name not in _BY_NAME:
        raise KeyError(f"{name!r} is not a shared quantity; known: {sorted(_NAMES)}")
    return _BY_NAME[name].column


class StationaryResult:
    """Base of every result type: the shared quantities of :data:`QUANTITIES` by name.

    A result type need not carry every quantity (a theory has no correlation length, a
    simulation without the observable ``headway`` no headway distribution); the ones it
    lacks read as ``None``. The base holds no fields, so each result type keeps its own
    dataclass layout and constructor.
    """

    __slots__ = ()

    def quantity(self, name: str) -> Any:
        """Return the value of the shared quantity ``name``, or ``None`` if this result lacks it.

        Parameters
        ----------
        name : str
            A name of :data:`QUANTITIES`.

        Returns
        -------
        object or None
            The attribute ``name`` of this result, ``None`` when it lacks it.

        Raises
        ------
        KeyError
            ``name`` is not in :data:`QUANTITIES`.
        """
        column(name)  # a name outside the vocabulary is an error, not a missing value
        return getattr(self, name, None)

    def quantities(self) -> dict[str, Any]:
        """Return every shared quantity this result carries, in the order of :data:`QUANTITIES`.

        Returns
        -------
        dict of str to object
            Name -> value, for the quantities whose value is not ``None``.
        """
        out = {q.name: getattr(self, q.name, None) for q in QUANTITIES}
        return {k: v for k, v in out.items() if v is not None}


def plain_list(values: Any) -> list[float]:
    """Return a distribution as a JSON list of floats.

    Parameters
    ----------
    values : iterable of number
        The distribution (an array, a list).

    Returns
    -------
    list of float
        The values as Python floats.
    """
    return [float(x) for x in values]
