"""Garden-of-Eden test: does a configuration have a predecessor under one parallel update?

Configurations are observed in the ordering R1-R2-R3-R4, so a car's velocity is the number of
cells it moved in the last step. Car ``i`` came from ``y_i = x_i - v_i``; the gap it had then is
``d_i + v_i - v_{i+1}`` (``d_i`` its gap now, ``v_{i+1}`` the velocity of the car ahead). A
predecessor exists iff, for every car whose car ahead is known, some previous velocity
``u in 0..vmax`` makes rules R1-R3 produce ``v_i``:

* ``0 < p < 1``: ``v_i <= min(vmax, gap_prev)``, i.e. ``v_{i+1} <= d_i``;
* ``p = 0``: additionally ``v_i = 0`` only if ``gap_prev = 0``, i.e. ``d_i = v_{i+1}``;
* ``p = 1``: ``v_i >= 1`` needs ``v_i + 1 <= min(vmax, gap_prev)``, i.e. ``v_i < vmax`` and
  ``v_{i+1} <= d_i - 1``; ``v_i = 0`` needs ``v_{i+1} <= d_i``.

So for ``0 < p < 1`` the minimal forbidden local patterns are "a car, ``d`` empty cells, a car
with velocity ``> d``" (for vmax=1: ``(0,1)`` and ``(1,1)``, Sec. 3.4 of the paper; for vmax=2
additionally ``x2`` and ``x.2``, Fig. 5). The exhaustive check against all configurations of
small rings is in the tests and in :mod:`nasch.exact`.
"""

from __future__ import annotations

import numpy as np

from .lattice import _gaps_unchecked, check_configuration, parse_configuration
from .params import ParameterError, check_bool, check_int, check_p, check_vmax

__all__ = ["has_predecessor"]


def has_predecessor(
    configuration: str | tuple[np.ndarray, np.ndarray],
    *,
    vmax: int,
    p: float = 0.5,
    ring: bool = True,
    length: int | None = None,
) -> bool:
    """Tell whether a configuration can be produced by one update of rules R1-R4.

    Parameters
    ----------
    configuration : str or (positions, velocities)
        A string such as ``"0.2"`` (``.`` empty, digit = velocity), or position and velocity
        arrays sorted by position (then ``length`` is required).
    vmax : int
        Maximum velocity.
    p : float, default 0.5
        Braking probability; only whether it is 0, 1 or in between matters.
    ring : bool, default True
        ``True``: the string is a whole periodic ring. ``False``: it is a window of an infinite
        road whose cells outside the window are arbitrary; then the question is whether the
        window occurs in some configuration that has a predecessor.
    length : int, optional
        Ring length; required with arrays, and if given with a string it must be its length.

    Returns
    -------
    bool
        ``False`` for a Garden-of-Eden configuration.

    Raises
    ------
    ParameterError
        A bad ``vmax``, ``p`` or ``ring``, or a configuration that is not one of a ring of
        ``length`` cells with velocities in ``0..vmax``.

    Examples
    --------
    >>> has_predecessor("..1..1..1..", vmax=2)
    True
    >>> has_predecessor("0.2", vmax=2, ring=False)   # Fig. 5: the cars would have collided
    False
    """
    vmax = check_vmax(vmax)
    p = check_p(p)
    ring = check_bool("ring", ring)
    if isinstance(configuration, str):
        pos, vel = parse_configuration(configuration, vmax=vmax)
        if length is not None and check_int("length", length, low=1) != len(configuration):
            raise ParameterError(
                f"length={length} contradicts the configuration string (length "
                f"{len(configuration)})"
            )
        length = len(configuration)
    elif isinstance(configuration, tuple | list) and len(configuration) == 2:
        if length is None:
            raise ParameterError("length is required when positions and velocities are given")
        if not ring:
            raise ParameterError("ring=False needs the window as a string, got arrays")
        pos, vel, length = check_configuration(*configuration, length, vmax=vmax)
    else:
        raise ParameterError(
            "configuration must be a string such as '..1..0' or a tuple (positions, "
            f"velocities), got {type(configuration).__name__}"
        )
    return _predecessor_exists(pos, vel, length, vmax, p, ring)


def _predecessor_exists(
    pos: np.ndarray, vel: np.ndarray, length: int, vmax: int, p: float, ring: bool
) -> bool:
    """:func:`has_predecessor` on a configuration already validated (no checks here).

    For the exhaustive loops of :mod:`nasch.exact.goe_analysis`, which call it once per
    configuration of a ring and would otherwise spend most of their time validating.
    """
    if pos.size == 0:
        return True
    d = _gaps_unchecked(pos, length)
    v_ahead = np.roll(vel, -1)
    if p == 0.0:
        ok = (v_ahead <= d) & ((vel > 0) | (d == v_ahead))
    elif p == 1.0:
        ok = np.where(vel > 0, (vel < vmax) & (v_ahead <= d - 1), v_ahead <= d)
    else:
        ok = v_ahead <= d
    if not ring:
        # The last car's leader lies outside the window: its gap is at least the empty cells
        # that end the window, and leader and gap can be chosen freely beyond that. What
        # remains is the part of the condition that does not involve the leader.
        trailing = length - 1 - pos[-1]
        if p == 0.0:
            # v = 0 needs gap == leader's velocity <= vmax, and the gap is >= trailing.
            ok[-1] = vel[-1] > 0 or trailing <= vmax
        elif p == 1.0:
            ok[-1] = vel[-1] < vmax
        else:
            ok[-1] = True
    return bool(np.all(ok))
