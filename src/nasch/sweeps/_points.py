"""Sweep points: what one computation is, its stable key and its seed."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._limits import MAX_POINTS, check_count
from ..params import ParameterError, check_braking, check_density, check_p, check_vmax
from ._kinds import check_options

__all__ = ["Point", "grid", "law_label", "point_seed"]

_SCALARS = (str, bool, int, float, type(None))


def _plain(name: str, value: Any) -> Any:
    """Return an option value as a plain JSON value (tuples for sequences), so keys are stable."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, _SCALARS):
        if isinstance(value, float) and value.is_integer() and name in _INTEGER_OPTIONS:
            return int(value)
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, list | tuple):
        return tuple(_plain(name, v) for v in value)
    raise ParameterError(
        f"sweep option {name} must be a number, string, bool or a tuple of those, "
        f"got {type(value).__name__}"
    )


# Options that are counts: 1000.0 and 1000 must give the same key.
_INTEGER_OPTIONS = {"n", "length", "cars", "steps", "warmup", "replicas", "interval"}


@dataclass(frozen=True)
class Point:
    """One point of a sweep: a kind of computation at one (vmax, p, density).

    Parameters
    ----------
    kind : str
        ``"simulate"`` for Monte Carlo, a theory method name (``"mf"``, ``"pmf"``,
        ``"cluster"``, ``"comf"``, ``"exact"``), or any label a custom point function knows.
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float
        Braking probability in [0, 1]; with option ``braking``, the number of the law that
        the table's column ``p`` shows (one of the law's values, :func:`law_label`).
    density : float
        Car density in [0, 1].
    options : mapping or tuple of (name, value) pairs
        Everything else the computation needs (``n``, ``ordering``, ``length``, ``steps``,
        ``warmup``, ``replicas``, ``init``, ...). Stored sorted by name so that the key does not
        depend on the order in which options were given. A kind of the default point
        function takes only its own options (:func:`nasch.sweeps._kinds.kind_options`: a
        theory method's keyword-only parameters, the simulation's, ...); any other raises
        :class:`~nasch.params.ParameterError`. ``braking``: a braking law
        ``p_0..p_vmax`` (VDR, cruise control) that the computation uses instead of ``p``;
        it is part of the key, so different laws never share a cache file. A constant law
        is dropped (it must equal ``p``): a NaSch point keeps its key, with or without it.

    Raises
    ------
    ParameterError
        An empty or non-string ``kind``; a bad ``vmax``, ``p`` or ``density``; an option
        named like a point field (or ``seed``), or whose value is not a number, string,
        bool or a sequence of those; a ``braking`` law that contradicts ``p``; or an option
        the kind does not take.

    Examples
    --------
    >>> pt = Point("cluster", 2, 0.5, 0.2, {"n": 3})
    >>> pt.option("n"), len(pt.key)
    (3, 16)
    >>> Point("simulate", 2, 0.1, 0.2, {"braking": [0.5, 0.1, 0.1]}).law
    (0.5, 0.1, 0.1)
    """

    kind: str
    vmax: int
    p: float
    density: float
    options: tuple[tuple[str, Any], ...] | Mapping[str, Any] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or not self.kind:
            raise ParameterError(f"kind must be a non-empty string, got {self.kind!r}")
        object.__setattr__(self, "vmax", check_vmax(self.vmax))
        object.__setattr__(self, "p", check_p(self.p, vmax=self.vmax, what="the sweeps"))
        object.__setattr__(self, "density", check_density(self.density))
        items = dict(self.options.items() if isinstance(self.options, Mapping) else self.options)
        for name in items:
            if name in ("kind", "vmax", "p", "density", "seed"):
                raise ParameterError(f"sweep option {name} is a point field, not an option")
        if "braking" in items:
            law = check_braking(items.pop("braking"), self.vmax)
            if not isinstance(law, tuple) and law != self.p:
                raise ParameterError(
                    f"sweep option braking is the constant law {law}, which contradicts "
                    f"p={self.p}; give a constant law as p alone"
                )
            if isinstance(law, tuple):
                if self.p not in law:
                    raise ParameterError(
                        f"p={self.p} of a point with braking law {list(law)} must be one of "
                        f"the law's values (its label in the table, see law_label)"
                    )
                items["braking"] = law
        # Before any point is computed: an option that the kind does not take (a typo, or
        # a theory's option given to another kind) is refused here, not in a worker.
        check_options(self.kind, items)
        opts = tuple(sorted((str(k), _plain(str(k), v)) for k, v in items.items()))
        object.__setattr__(self, "options", opts)

    def option(self, name: str, default: Any = None) -> Any:
        """Return the value of option ``name`` (``default`` when not given).

        Parameters
        ----------
        name : str
            The option's name.
        default : object
            What a point without the option gives.

        Returns
        -------
        object
            The option's value in its stored form (tuples for sequences), or ``default``.
        """
        return dict(self.options).get(name, default)

    @property
    def law(self) -> float | tuple[float, ...]:
        """The braking law the computation uses: option ``braking``, else ``p``."""
        return self.option("braking", self.p)

    def to_dict(self) -> dict[str, Any]:
        """Return the point as flat plain values: kind, vmax, p, density, then the options.

        Returns
        -------
        dict
            ``kind``, ``vmax``, ``p``, ``density`` and one entry per option, in that order.
        """
        return {
            "kind": self.kind,
            "vmax": self.vmax,
            "p": self.p,
            "density": self.density,
            **dict(self.options),
        }

    @property
    def key(self) -> str:
        """16 hex digits of the SHA-256 of the point's canonical JSON.

        The key is stable across runs, machines and Python processes (unlike ``hash``).
        """
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def point_seed(point: Point, base_seed: int) -> int:
    """Return the seed of ``point`` in a sweep with ``base_seed``: a 63-bit integer.

    Derived by :class:`numpy.random.SeedSequence` from the base seed and the point's key,
    so it does not depend on where, when or in which order the point runs: a serial run,
    a local cluster and a remote scheduler use the same seed for the same point, and two
    different points get independent streams.

    Parameters
    ----------
    point : Point
        The point; its :attr:`~Point.key` is the spawn key.
    base_seed : int
        The sweep's base seed, a non-negative integer.

    Returns
    -------
    int
        The point's seed, in ``[0, 2**63)``.

    Raises
    ------
    ParameterError
        ``base_seed`` is not a non-negative integer (a bool is none).
    """
    if isinstance(base_seed, bool) or not isinstance(base_seed, numbers.Integral):
        raise ParameterError(f"seed must be a non-negative integer, got {base_seed!r}")
    if base_seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {base_seed}")
    key = point.key
    spawn_key = (int(key[:8], 16), int(key[8:], 16))
    state = np.random.SeedSequence(int(base_seed), spawn_key=spawn_key).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def law_label(law: Any) -> float:
    """Return the number that stands for a braking law in a table's ``p`` column.

    That is the law's most frequent value, ties going to the higher velocity (VDR
    ``[p0, p, ...]`` and cruise control ``[p, ..., p, 0]`` both give ``p``).

    Parameters
    ----------
    law : float or sequence of float
        A braking probability, or a braking law ``p_0..p_vmax``
        (:func:`nasch.params.check_braking`).

    Returns
    -------
    float
        The law's label; a number, or a constant law, is its one value.

    Raises
    ------
    ParameterError
        ``law`` is not a braking law (a value outside [0, 1], an empty sequence).

    Examples
    --------
    >>> law_label([0.5, 0.01, 0.01]), law_label([0.2, 0.2, 0.0]), law_label(0.3)
    (0.01, 0.2, 0.3)
    """
    values = check_braking(law)
    if not isinstance(values, tuple):
        return values
    counts = {v: values.count(v) for v in values}
    return max(reversed(values), key=lambda v: counts[v])


def _as_list(value: Any) -> list:
    if isinstance(value, str) or not isinstance(value, Iterable):
        return [value]
    return list(value)


def grid(kind: str | Iterable[str], vmax: Any, p: Any, density: Any, **options: Any) -> list[Point]:
    """Return the points of every combination of ``kind``, ``vmax``, ``p`` and ``density``.

    Each point has the same ``options``; the combinations come in that nesting order
    (density varies fastest).

    Parameters
    ----------
    kind : str or iterable of str
        The point kinds (see :class:`Point`).
    vmax : int or sequence of int
        Maximum velocities.
    p : float or sequence of float
        Braking probabilities.
    density : float or sequence of float
        Car densities.
    **options
        The options of every point (see :class:`Point`).

    Returns
    -------
    list of Point
        One point per combination.

    Raises
    ------
    ParameterError
        More points than :data:`nasch._limits.MAX_POINTS`, or a point that
        :class:`Point` refuses.

    Examples
    --------
    >>> [pt.density for pt in grid("mf", 1, 0.5, [0.1, 0.2])]
    [0.1, 0.2]
    """
    axes = [_as_list(kind), _as_list(vmax), _as_list(p), _as_list(density)]
    count = math.prod(len(axis) for axis in axes)
    check_count("the grid (kinds x vmax x p x density)", count, MAX_POINTS, unit="points")
    return [Point(k, v, q, c, options) for k, v, q, c in itertools.product(*axes)]
