"""Observables of the Monte Carlo engine: names, and estimates with standard errors.

The counting happens in the compiled engine (:mod:`nasch.engine.measure`); this package turns
the counts into :class:`~nasch.estimates.Estimate` objects (:mod:`.estimators`).
"""

from __future__ import annotations

from ..params import ParameterError
from . import estimators

# The estimators are re-exported under their own list (one list, kept in estimators.py).
from .estimators import *  # noqa: F403

__all__ = ["DEFAULT_OBSERVABLES", "OBSERVABLES", "check_observables", *estimators.__all__]

#: Observable groups :func:`nasch.simulate.simulate` can measure. ``flow`` (flow and mean
#: velocity every step; g_alpha and the velocity distribution every ``sample_every``-th
#: step) and ``detector`` (local flow, time headways; every step) are always measured.
#: The others are measured every ``sample_every``-th step: ``headway`` (P_n, P_n(v), the
#: occupation 3-clusters), ``jams`` (jam sizes, distances between jams), ``correlation``
#: (range ``correlation_range``) and ``clusters`` (cell-state clusters of ``cluster_size``
#: cells), the last two from the cell array. Two more add estimates from the same counts:
#: ``time_headway`` the mean time headway (from the unclipped sum of the detector's
#: headways) and ``jam_spacing`` the distances between jams, a jam being a maximal run of
#: stopped cars in adjacent cells (from the jams pass, which it switches on).
OBSERVABLES = (
    "flow",
    "detector",
    "headway",
    "jams",
    "correlation",
    "clusters",
    "time_headway",
    "jam_spacing",
)

#: What ``simulate`` measures by default: everything the CLI's JSON prints.
DEFAULT_OBSERVABLES = ("flow", "detector", "headway", "jams")


def check_observables(observables) -> frozenset[str]:
    """Validate a collection of observable names (``None``: the defaults).

    Parameters
    ----------
    observables : iterable of str, str or None
        Names among :data:`OBSERVABLES`; a string is split at commas and whitespace.
        ``None``: :data:`DEFAULT_OBSERVABLES`.

    Returns
    -------
    frozenset of str
        The names, with ``flow`` and ``detector`` (always measured), and ``jams`` where
        ``jam_spacing`` is chosen (it is counted by the jams pass).

    Raises
    ------
    ParameterError
        If a name is not among :data:`OBSERVABLES`.
    """
    if observables is None:
        return frozenset(DEFAULT_OBSERVABLES)
    if isinstance(observables, str):
        observables = [x for x in observables.replace(",", " ").split() if x]
    chosen = set()
    for name in observables:
        if name not in OBSERVABLES:
            raise ParameterError(
                f"observables must be among {', '.join(OBSERVABLES)}, got {name!r}"
            )
        chosen.add(name)
    if "jam_spacing" in chosen:
        chosen.add("jams")  # counted by the jams pass
    return frozenset(chosen | {"flow", "detector"})
