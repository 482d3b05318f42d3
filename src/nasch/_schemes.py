"""The update schemes: one table, read by the runs, the exact enumeration and the CLI.

Adding a scheme touches this table, its kernel in :mod:`nasch.engine.update` (whose kernel
table is keyed by the same names: ``tests/test_schemes.py`` checks that), its chain in
:mod:`nasch.exact.enumerate` where one exists, and its tests.
"""

from __future__ import annotations

import dataclasses

from .params import ParameterError

__all__ = ["UPDATES", "UPDATE_SCHEMES", "UpdateScheme", "check_update", "update_help"]


@dataclasses.dataclass(frozen=True)
class UpdateScheme:
    """One way of applying R1-R4 to the cars of a time step.

    Attributes
    ----------
    name : str
        The name the API and the command line take (``update=...``, ``--update``).
    summary : str
        What one time step is, for help texts.
    common_acceleration : bool
        Whether a moment exists at which every car has accelerated and none has moved yet:
        only then can the ordering R2341 observe the cars.
    """

    name: str
    summary: str
    common_acceleration: bool


UPDATE_SCHEMES: dict[str, UpdateScheme] = {
    s.name: s
    for s in (
        UpdateScheme("parallel", "R1-R4 for all cars at once (the NaSch model)", True),
        UpdateScheme(
            "random-sequential", "N single-car updates per step, of cars drawn at random", False
        ),
    )
}
#: The scheme names, the default first.
UPDATES = tuple(UPDATE_SCHEMES)


def check_update(update: object, ordering: str = "R1234") -> str:
    """Validate an update scheme and its combination with the observation ordering.

    Parameters
    ----------
    update : str
        One of :data:`UPDATES`.
    ordering : str
        The run's observation ordering, already normalised (``"R1234"`` or ``"R2341"``).

    Returns
    -------
    str
        ``update``.

    Raises
    ------
    ParameterError
        If ``update`` is not one of :data:`UPDATES`, or ``ordering`` is ``"R2341"`` and the
        scheme has no common acceleration.
    """
    if not isinstance(update, str) or update not in UPDATE_SCHEMES:
        raise ParameterError(f"update must be one of {', '.join(UPDATES)}, got {update!r}")
    if ordering != "R1234" and not UPDATE_SCHEMES[update].common_acceleration:
        raise ParameterError(
            f"ordering={ordering!r} needs update='parallel' (under {update} update no moment "
            "follows a common acceleration); use ordering='R1234'"
        )
    return update


def update_help() -> str:
    """Return the help text of an ``--update`` option: every scheme, the default first.

    Returns
    -------
    str
        ``"NAME (default): SUMMARY; NAME: SUMMARY"``.
    """
    names = [
        f"{s.name} (default)" if i == 0 else s.name for i, s in enumerate(UPDATE_SCHEMES.values())
    ]
    return "; ".join(
        f"{n}: {s.summary}" for n, s in zip(names, UPDATE_SCHEMES.values(), strict=True)
    )
