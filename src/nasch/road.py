"""The validated parameters of an open road: vmax, p, length, entrance and exit probabilities.

An open road has cells ``0 .. length - 1``, an entrance before cell 0 (probability
``alpha`` per step that a car enters an empty cell 0) and an exit after cell
``length - 1`` (probability ``beta`` that the front car leaves when it can reach beyond the
road). The update rule is in :mod:`nasch.engine.open_road` and ``docs/simulation.md``
("Open roads").
"""

from __future__ import annotations

from dataclasses import dataclass

from .params import (
    Braking,
    BrakingLaw,
    ParameterError,
    check_braking,
    check_density,
    check_int,
    check_vmax,
)

__all__ = ["BOUNDARIES", "RoadParams", "boundary_help", "bulk_slice"]

#: Geometries of the simulation, by name, the default first: the one table that ``--boundary``
#: (its help text too) and its check read.
BOUNDARIES: dict[str, str] = {
    "ring": "the paper's ring, one lane joined to itself",
    "open": "a road with an entrance (--alpha) and an exit (--beta)",
}


def boundary_help() -> str:
    """Return the help text of a ``--boundary`` option: every geometry, the default first.

    Returns
    -------
    str
        ``"NAME (default): SUMMARY; NAME: SUMMARY"``.
    """
    return "; ".join(
        f"{name}{' (default)' if i == 0 else ''}: {summary}"
        for i, (name, summary) in enumerate(BOUNDARIES.items())
    )


@dataclass(frozen=True)
class RoadParams(BrakingLaw):
    """Parameters of one open road; frozen and validated on construction.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or tuple of float
        Braking probability, in [0, 1], or a braking law ``p_0..p_vmax`` (a sequence of
        ``vmax + 1`` numbers, :func:`nasch.params.check_braking`: a constant one is held as
        its one number, one that depends on the velocity as a tuple).
    length : int
        Cells of the road, ``>= vmax + 1`` (a car entering cell 0 must be able to drive
        ``vmax`` cells on the road).
    alpha, beta : float
        Entrance and exit probabilities, in [0, 1].

    Examples
    --------
    >>> RoadParams(vmax=1, p=0.25, length=10, alpha=0.5, beta=0.5).to_dict()["boundary"]
    'open'
    """

    vmax: int
    p: Braking
    length: int
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        """Validate the fields and normalise them to plain Python types.

        Raises
        ------
        ParameterError
            A bad ``vmax``, braking law, ``alpha`` or ``beta``, or a ``length`` below
            ``vmax + 1`` or not below ``2**31 - 64``.
        """
        object.__setattr__(self, "vmax", check_vmax(self.vmax))
        object.__setattr__(self, "p", check_braking(self.p, self.vmax))
        object.__setattr__(self, "alpha", check_density(self.alpha, name="alpha"))
        object.__setattr__(self, "beta", check_density(self.beta, name="beta"))
        length = check_int("length", self.length, low=1)
        if length < self.vmax + 1:
            raise ParameterError(
                f"length must be >= vmax + 1 = {self.vmax + 1} on an open road, got {length}"
            )
        if length >= 2**31 - 64:
            raise ParameterError(f"length must be < {2**31 - 64}, got {length}")
        object.__setattr__(self, "length", length)

    def to_dict(self) -> dict[str, float | int | str | list[float]]:
        """Return the parameters as plain JSON-ready values (the names of the CLI and the JSON).

        Returns
        -------
        dict
            ``boundary`` (``"open"``), ``vmax``, ``p``, ``length``, ``alpha`` and ``beta``;
            ``p`` is a number for a constant law and the list ``p_0..p_vmax`` otherwise.
        """
        return {
            "boundary": "open",
            "vmax": self.vmax,
            "p": list(self.p) if isinstance(self.p, tuple) else self.p,
            "length": self.length,
            "alpha": self.alpha,
            "beta": self.beta,
        }


def bulk_slice(length: int) -> slice:
    """Return the cells of the bulk density: the middle half of the road.

    Away from both boundary layers (whose width does not grow with the road outside the
    maximal-current phase); at least the middle cell or two of a short road.

    Parameters
    ----------
    length : int
        Cells of the road.

    Returns
    -------
    slice
        ``[length // 4, length - length // 4)``.
    """
    return slice(length // 4, length - length // 4)
