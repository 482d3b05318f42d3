"""The one validated parameter object of the model, and the checks every entry point shares.

Every public function validates its input once, here, and raises :class:`ParameterError`
with a one-line message that names the parameter, the value given and the allowed range.
The command line turns that exception into a message on stderr and exit code 2.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ORDERINGS",
    "Braking",
    "BrakingLaw",
    "ParameterError",
    "Params",
    "check_bool",
    "check_braking",
    "check_density",
    "check_int",
    "check_int_array",
    "check_ordering",
    "check_p",
    "check_vmax",
]

#: Observation orderings of the paper (Sec. 3.2). ``"R1234"``: the state after the move, so
#: velocities 0..vmax and a car's velocity is the distance it just moved. ``"R2341"``: the state
#: after acceleration, no car at rest.
ORDERINGS = ("R1234", "R2341")

_ORDERING_ALIASES = {
    "r1234": "R1234",
    "r1-r2-r3-r4": "R1234",
    "after_move": "R1234",
    "r2341": "R2341",
    "r2-r3-r4-r1": "R2341",
    "after_acceleration": "R2341",
}


class ParameterError(ValueError):
    """An input outside its allowed range; the message names the parameter."""


def check_int(name: str, value: object, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as ``int`` if it is an integer in ``[low, high]``, else raise.

    Parameters
    ----------
    name : str
        The parameter, named in the message.
    value : object
        The value given; an integral float (``3.0``) counts as an integer, a bool does not.
    low, high : int, optional
        The bounds, inclusive; ``None``: unbounded on that side.

    Returns
    -------
    int
        ``value`` as a plain ``int``.

    Raises
    ------
    ParameterError
        If ``value`` is not an integer or lies outside ``[low, high]``.
    """
    rng = f" {_range_text(low, high)}".rstrip()
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(f"{name} must be an integer{rng}, got {value!r}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        raise ParameterError(f"{name} must be an integer{rng}, got {value}")
    return value


def check_bool(name: str, value: object) -> bool:
    """Return ``value`` as a bool if it is ``True`` or ``False``, else raise.

    NumPy booleans count; 0, 1 and "no" do not.

    Parameters
    ----------
    name : str
        The parameter, named in the message.
    value : object
        The value given.

    Returns
    -------
    bool
        ``value`` as a plain ``bool``.

    Raises
    ------
    ParameterError
        If ``value`` is not a (NumPy) boolean.
    """
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_int_array(name: str, values: object) -> np.ndarray:
    """Return ``values`` as a 1-d int64 array, or raise a ParameterError naming ``name``.

    Parameters
    ----------
    name : str
        The parameter, named in the message.
    values : array_like of int
        The values given; an empty sequence is an empty array whatever its dtype.

    Returns
    -------
    ndarray of int64, shape (n,)
        The values (not copied if they already are one).

    Raises
    ------
    ParameterError
        If ``values`` is not a 1-d array of integers.
    """
    arr = np.asarray(values)
    if arr.ndim == 1 and arr.size == 0:
        return np.zeros(0, dtype=np.int64)  # [] is float64 for NumPy; no car is no car
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer):
        raise ParameterError(
            f"{name} must be a 1-d array of integers, got {arr.dtype} of shape {arr.shape}"
        )
    return arr.astype(np.int64, copy=False)


def check_vmax(vmax: object) -> int:
    """Check that ``vmax`` is a positive integer.

    Parameters
    ----------
    vmax : object
        The maximum velocity given.

    Returns
    -------
    int
        ``vmax`` as a plain ``int``.

    Raises
    ------
    ParameterError
        If ``vmax`` is not an integer ``>= 1``.
    """
    return check_int("vmax", vmax, low=1)


def _check_unit(name: str, value: object) -> float:
    """Return ``value`` as a float in [0, 1], or raise a ParameterError naming ``name``.

    NaN is rejected.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} must be a number in [0, 1], got {value!r}")
    value = float(value)
    if math.isnan(value) or not 0.0 <= value <= 1.0:
        raise ParameterError(f"{name} must be a number in [0, 1], got {value}")
    return value


#: A braking law as :class:`Params` holds it: one number (NaSch: every velocity brakes with
#: it) or a tuple of ``vmax + 1`` numbers ``p_v`` that are not all equal.
Braking = float | tuple[float, ...]


def _is_law(p: object) -> bool:
    """Whether ``p`` is given as a sequence of numbers (a braking law) rather than one number."""
    if isinstance(p, np.ndarray):
        return p.ndim > 0
    return isinstance(p, Sequence) and not isinstance(p, str | bytes)


def check_braking(p: object, vmax: int | None = None) -> Braking:
    """Check a braking law: ``p`` as one number, or ``p_v`` for ``v = 0..vmax`` as a sequence.

    ``p_v`` is the probability that a car brakes in R3 when its velocity at the start of the
    step (before R1) is ``v``. A sequence must have ``vmax + 1`` entries (any length when
    ``vmax`` is None), each in [0, 1]. A constant sequence is the NaSch model and is returned
    as its one number, so it runs exactly as that number does.

    Parameters
    ----------
    p : float or sequence of float
        The braking probability, or the law ``p_0..p_vmax``.
    vmax : int, optional
        Maximum velocity, which fixes the law's length; ``None``: any length ``>= 1``.

    Returns
    -------
    Braking
        A float for one number or a constant law, a tuple of ``vmax + 1`` floats otherwise.

    Raises
    ------
    ParameterError
        If a number is not in [0, 1] (NaN included), or the law is empty or does not have
        ``vmax + 1`` entries.

    Examples
    --------
    >>> check_braking([0.5, 0.1, 0.1], vmax=2)
    (0.5, 0.1, 0.1)
    >>> check_braking((0.25, 0.25), vmax=1)
    0.25
    """
    if not _is_law(p):
        return _check_unit("p", p)
    values = list(p)  # type: ignore[arg-type]
    if vmax is not None and len(values) != vmax + 1:
        raise ParameterError(
            f"p must be one number or a braking law of vmax + 1 = {vmax + 1} numbers "
            f"p_0..p_{vmax}, got {len(values)}"
        )
    if not values:
        raise ParameterError("p must be one number or a braking law of vmax + 1 numbers, got []")
    law = tuple(_check_unit(f"p[{v}]", x) for v, x in enumerate(values))
    return law[0] if all(x == law[0] for x in law) else law


def check_p(p: object, *, vmax: int | None = None, what: str | None = None) -> float:
    """Check that ``p`` is a real number in [0, 1] (NaN is rejected).

    A braking law given as a constant sequence (the NaSch model) is its one number. A law
    that depends on the velocity is refused: ``what`` has only the constant one.

    Parameters
    ----------
    p : float or sequence of float
        The braking probability, or a constant braking law.
    vmax : int, optional
        Where known, checks the law's length.
    what : str, optional
        The method, for the message; ``None``: "this method".

    Returns
    -------
    float
        The braking probability.

    Raises
    ------
    ParameterError
        If ``p`` is not in [0, 1], is a law of the wrong length, or depends on the velocity.
    """
    law = check_braking(p, vmax)
    if isinstance(law, tuple):
        raise ParameterError(
            f"p: {what or 'this method'} is not yet implemented for a velocity-dependent "
            f"braking law, got p={list(law)}; give one number"
        )
    return law


def check_density(density: object, *, name: str = "density") -> float:
    """Check that a density is a real number in [0, 1].

    Parameters
    ----------
    density : object
        The density given.
    name : str
        The parameter, named in the message.

    Returns
    -------
    float
        The density as a float.

    Raises
    ------
    ParameterError
        If it is not a real number in [0, 1] (NaN included).
    """
    return _check_unit(name, density)


def check_ordering(ordering: object) -> str:
    """Normalise an observation ordering to ``"R1234"`` or ``"R2341"``.

    Parameters
    ----------
    ordering : object
        ``"R1234"``, ``"R2341"`` or an alias (``"R1-R2-R3-R4"``, ``"after_move"``,
        ``"R2-R3-R4-R1"``, ``"after_acceleration"``), in any case.

    Returns
    -------
    str
        One of :data:`ORDERINGS`.

    Raises
    ------
    ParameterError
        If ``ordering`` is none of these.
    """
    key = str(ordering).strip().lower()
    if key not in _ORDERING_ALIASES:
        raise ParameterError(
            f"ordering must be one of {', '.join(ORDERINGS)} (or R1-R2-R3-R4, R2-R3-R4-R1), "
            f"got {ordering!r}"
        )
    return _ORDERING_ALIASES[key]


def _range_text(low: int | None, high: int | None) -> str:
    if low is not None and high is not None:
        return f"in [{low}, {high}]"
    if low is not None:
        return f">= {low}"
    if high is not None:
        return f"<= {high}"
    return ""


class BrakingLaw:
    """The braking law's two views, shared by every parameter object that holds ``vmax``, ``p``.

    A ring (:class:`Params`) and an open road (:class:`nasch.road.RoadParams`) hold the law
    the same way (:func:`check_braking`), so the kernels' rule is made from either.
    """

    vmax: int
    p: Braking

    @property
    def braking(self) -> tuple[float, ...]:
        """The braking law ``p_v``, ``v = 0..vmax`` (``vmax + 1`` equal entries for NaSch)."""
        if isinstance(self.p, tuple):
            return self.p
        return (self.p,) * (self.vmax + 1)

    @property
    def velocity_dependent(self) -> bool:
        """Whether the braking law depends on the velocity (then :attr:`p` is a tuple)."""
        return isinstance(self.p, tuple)


@dataclass(frozen=True)
class Params(BrakingLaw):
    """Parameters of one Nagel-Schreckenberg ring; frozen and validated on construction.

    Parameters
    ----------
    vmax : int
        Maximum velocity, cells per step, ``>= 1``.
    p : float or sequence of float
        Braking (randomisation) probability of rule R3, in [0, 1]; or a braking law: the
        probabilities ``p_v``, ``v = 0..vmax``, with which a car whose velocity at the start
        of the step (before R1) is ``v`` brakes. Held as one float for a constant law (NaSch,
        also when given as a constant sequence) and as a tuple of ``vmax + 1`` floats
        otherwise; :attr:`braking` is always the tuple.
    length : int
        Number of cells of the ring, ``>= 1``.
    cars : int
        Number of cars, ``0 <= cars <= length``.

    Examples
    --------
    >>> Params(vmax=2, p=0.5, length=100, cars=20).density
    0.2
    >>> Params.from_density(vmax=1, p=0.25, length=1000, density=0.3337).cars
    334
    >>> Params(vmax=2, p=[0.5, 0.1, 0.1], length=10, cars=3).p  # slow-to-start (VDR)
    (0.5, 0.1, 0.1)
    """

    vmax: int
    p: Braking
    length: int
    cars: int

    def __post_init__(self) -> None:
        """Validate the fields and normalise them to plain Python types.

        Raises
        ------
        ParameterError
            A bad ``vmax``, braking law, ``length`` or number of ``cars``.
        """
        # Normalise numpy scalars and integral floats to plain Python types once.
        object.__setattr__(self, "vmax", check_vmax(self.vmax))
        object.__setattr__(self, "p", check_braking(self.p, self.vmax))
        object.__setattr__(self, "length", check_int("length", self.length, low=1))
        object.__setattr__(self, "cars", check_int("cars", self.cars, low=0, high=self.length))

    @classmethod
    def from_density(
        cls, *, vmax: int, p: Braking | Sequence[float], length: int, density: float
    ) -> Params:
        """Make the parameters of a ring of the given density.

        ``density * length`` is rounded to the nearest whole number of cars.

        Parameters
        ----------
        vmax : int
            Maximum velocity, ``>= 1``.
        p : float or sequence of float
            Braking probability or braking law, as for :class:`Params`.
        length : int
            Number of cells of the ring, ``>= 1``.
        density : float
            Car density in [0, 1].

        Returns
        -------
        Params
            The ring with ``round(density * length)`` cars.

        Raises
        ------
        ParameterError
            A bad ``vmax``, ``p``, ``length`` or ``density``.
        """
        length = check_int("length", length, low=1)
        density = check_density(density)
        return cls(vmax=vmax, p=p, length=length, cars=round(density * length))

    @property
    def density(self) -> float:
        """Global density ``cars / length`` actually used."""
        return self.cars / self.length

    def to_dict(self) -> dict[str, float | int | list[float]]:
        """Return the parameters as plain JSON-ready values (the names the CLI and JSON use).

        Returns
        -------
        dict
            ``vmax``, ``p``, ``length``, ``cars`` and ``density``; ``p`` is a number for a
            constant law and the list ``p_0..p_vmax`` otherwise.
        """
        return {
            "vmax": self.vmax,
            "p": list(self.p) if isinstance(self.p, tuple) else self.p,
            "length": self.length,
            "cars": self.cars,
            "density": self.density,
        }
