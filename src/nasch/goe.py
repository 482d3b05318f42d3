"""Garden-of-Eden test: whether a configuration has a predecessor under one parallel update.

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

import functools
import itertools

import numpy as np

from ._limits import check_memory, int_dtype
from .lattice import _gaps_unchecked, check_configuration, parse_configuration
from .params import ParameterError, check_bool, check_int, check_p, check_vmax

__all__ = ["forbidden_pairs", "has_predecessor", "recurrent_pairs"]

#: Most updates :func:`has_predecessor` looks back: its tables hold ``(vmax + 1)^(2 steps + 2)``
#: pairs of histories.
MAX_STEPS = 6
#: Largest number of history pairs ``(vmax + 1)^(2 steps + 2)`` in one table.
MAX_HISTORY_PAIRS = 2 * 10**6


def has_predecessor(
    configuration: str | tuple[np.ndarray, np.ndarray],
    *,
    vmax: int,
    p: float = 0.5,
    ring: bool = True,
    length: int | None = None,
    steps: int = 1,
) -> bool:
    """Tell whether a configuration can be produced by ``steps`` updates of rules R1-R4.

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
    steps : int, default 1
        Number of updates: ``True`` iff some configuration leads to this one in ``steps``
        updates (a ``steps``-step predecessor), so ``False`` for a ``steps``-step
        Garden-of-Eden state. Found by the predecessor search iterated over the cars'
        histories (see the comment above :func:`_k_step_exists`).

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
    >>> [has_predecessor("0..2", vmax=2, ring=False, steps=k) for k in (1, 2)]  # cannot recur
    [True, False]
    """
    vmax = check_vmax(vmax)
    steps = check_int("steps", steps, low=1, high=MAX_STEPS)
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
    if steps > 1:
        return _k_step_exists(pos, vel, length, vmax, p, ring, steps)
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


# --- k-step predecessors: the predecessor search iterated ------------------------------------
#
# A configuration has a k-step predecessor iff every car i can be given a history
# h_i = (w_0, ..., w_k): w_0 its velocity now, w_j the cells it moved j steps earlier, such that
# each of the k steps is a legal update. Positions back in time follow from the velocities, so
# the gap of car i j steps ago is g_j = d + sum_{l < j} (w_l(i) - w_l(i+1)), and the step from
# j to j - 1 is legal for car i iff w_{j-1}(i) is an outcome of R1-R3 from velocity w_j(i) at
# gap g_j. Every condition involves one car and the car ahead only: the k-step question is a
# path problem over histories along the cars, solved by propagating sets of histories. For
# k = 1 this is the one-step rule above (tested); the configuration k steps back is arbitrary.


def gap_cap(vmax: int, steps: int) -> int:
    """Return the gap from which the k-step condition of a pair of cars no longer depends on it.

    From this gap on every earlier gap is at least ``vmax``.

    Parameters
    ----------
    vmax : int
        Maximum velocity.
    steps : int
        Number of updates looked back.

    Returns
    -------
    int
        ``(steps + 1) * vmax``.
    """
    return (steps + 1) * vmax


@functools.lru_cache(maxsize=64)
def _pair_table(vmax: int, steps: int, p_class: float) -> np.ndarray:
    """Tabulate ``ok[h, d, h2]``: whether two histories are compatible at gap ``d``.

    ``h`` is the car's history, ``h2`` that of the car ahead, and ``d`` in ``0..gap_cap``,
    the last meaning ``>= gap_cap``. Histories are indexed by
    ``itertools.product(range(vmax + 1), repeat=steps + 1)``.

    The table has ``(vmax + 1)^(2 steps + 2) (gap_cap + 1)`` entries, a few temporaries of
    them besides; its memory is checked first. A gap here is ``d`` plus a difference of two
    prefix sums, ``|gap| <= (2 steps + 1) vmax``: the integer type is chosen to hold it.
    """
    n, cap = (vmax + 1) ** (steps + 1), gap_cap(vmax, steps)
    # The bool table, and per step an int gap, its minimum and two bool comparisons.
    check_memory(f"the predecessor tables of vmax={vmax}, steps={steps}", 12.0 * n * n * (cap + 1))
    dtype = int_dtype((2 * steps + 1) * vmax + 1, "gaps of the predecessor tables")
    hist = np.array(list(itertools.product(range(vmax + 1), repeat=steps + 1)), dtype=dtype)
    # g_j - d = sum_{l < j} (w_l(h) - w_l(h2)): prefix sums of each history.
    prefix = np.concatenate([np.zeros((n, 1), dtype), np.cumsum(hist, axis=1, dtype=dtype)], axis=1)
    d = np.arange(cap + 1, dtype=dtype)[None, :, None]
    ok = np.ones((n, cap + 1, n), dtype=bool)
    for j in range(1, steps + 1):
        gap = d + (prefix[:, j][:, None, None] - prefix[:, j][None, None, :])
        m = np.minimum(np.minimum(hist[:, j] + 1, vmax)[:, None, None], gap)
        w = hist[:, j - 1][:, None, None]
        if p_class == 0.0:
            legal = w == m
        elif p_class == 1.0:
            legal = (m >= 0) & (w == np.maximum(m - 1, 0))
        else:
            legal = (w == m) | ((w == m - 1) & (m >= 1))
        ok &= legal
    return ok


@functools.lru_cache(maxsize=64)
def _extendable(vmax: int, steps: int, p_class: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the histories a car can have with an infinite road behind it or ahead.

    Behind (left) and ahead (right): the greatest fixed points of "has a compatible
    neighbour that is itself extendable".
    """
    ok = _pair_table(vmax, steps, p_class).any(axis=1)  # some gap
    left = np.ones(ok.shape[0], dtype=bool)
    right = left.copy()
    while True:
        new_left = left & ok[left].any(axis=0)
        new_right = right & ok[:, right].any(axis=1)
        if (new_left == left).all() and (new_right == right).all():
            return left, right
        left, right = new_left, new_right


@functools.lru_cache(maxsize=64)
def _ends(vmax: int, steps: int, p_class: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the histories the first and last car of a window may have.

    They are indexed by the empty cells between the car and the window's end (``[e, h]``):
    some extendable car lies at least ``e`` cells behind the first (ahead of the last) and
    is compatible with it.
    """
    ok = _pair_table(vmax, steps, p_class)
    left, right = _extendable(vmax, steps, p_class)
    behind = ok[left].any(axis=0)  # [d, h]: an extendable car at gap exactly d behind h
    ahead = ok[:, :, right].any(axis=2).T  # [d, h]: ... ahead of h
    # At least e cells: OR over d >= e.
    return (
        np.logical_or.accumulate(behind[::-1], axis=0)[::-1],
        np.logical_or.accumulate(ahead[::-1], axis=0)[::-1],
    )


def _history_mask(vmax: int, steps: int, v: int) -> np.ndarray:
    """Histories whose current velocity ``w_0`` is ``v``."""
    n = (vmax + 1) ** (steps + 1)
    return np.arange(n) // (vmax + 1) ** steps == v


def _k_step_exists(
    pos: np.ndarray, vel: np.ndarray, length: int, vmax: int, p: float, ring: bool, steps: int
) -> bool:
    """:func:`has_predecessor` with ``steps >= 1``: propagate the feasible histories car by car."""
    if pos.size == 0:
        return True
    p_class = 0.0 if p == 0.0 else 1.0 if p == 1.0 else 0.5
    ok = _pair_table(vmax, steps, p_class)
    cap = ok.shape[1] - 1
    d = np.minimum(_gaps_unchecked(pos, length), cap)
    masks = [_history_mask(vmax, steps, int(v)) for v in vel]
    if not ring:
        first_ok, last_ok = _ends(vmax, steps, p_class)
        cur = masks[0] & first_ok[min(int(pos[0]), cap)]
        for i in range(1, pos.size):
            cur = ok[cur, d[i - 1], :].any(axis=0) & masks[i]
        return bool((cur & last_ok[min(length - 1 - int(pos[-1]), cap)]).any())
    # Ring: a cyclic assignment; try each history of the first car in turn.
    for h0 in np.flatnonzero(masks[0]):
        cur = np.zeros_like(masks[0])
        cur[h0] = True
        for i in range(1, pos.size):
            cur = ok[cur, d[i - 1], :].any(axis=0) & masks[i]
            if not cur.any():
                break
        else:
            if ok[cur, d[-1], h0].any():
                return True
    return False


def forbidden_pairs(vmax: int, *, steps: int = 1, p: float = 0.5) -> np.ndarray:
    """Return the pair patterns that ``steps`` updates exclude.

    ``bad[a, d, v]`` is ``True`` where a car of velocity ``v`` at ``d`` empty cells in front
    of a car of velocity ``a`` occurs in no configuration with a ``steps``-step predecessor.

    Parameters
    ----------
    vmax : int
        Maximum velocity.
    steps : int, default 1
        Number of updates looked back, at most :data:`MAX_STEPS`.
    p : float, default 0.5
        Only whether ``p`` is 0, 1 or in between matters.

    Returns
    -------
    ndarray of bool, shape (vmax + 1, gap_cap(vmax, steps), vmax + 1)
        From ``gap_cap`` empty cells on no pair is excluded.

    Raises
    ------
    ParameterError
        A bad ``vmax``, ``steps`` or ``p``, or history tables too large for this machine's
        memory.

    Examples
    --------
    >>> bool(forbidden_pairs(2)[0, 2, 2]), bool(forbidden_pairs(2, steps=2)[0, 2, 2])  # 0..2
    (False, True)
    """
    vmax, p = check_vmax(vmax), check_p(p)
    steps = check_int("steps", steps, low=1, high=MAX_STEPS)
    cap = gap_cap(vmax, steps)
    bad = np.zeros((vmax + 1, cap, vmax + 1), dtype=bool)
    for a, d, v in itertools.product(range(vmax + 1), range(cap), range(vmax + 1)):
        pos = np.array([0, d + 1])
        vel = np.array([a, v])
        bad[a, d, v] = not _k_step_exists(pos, vel, d + 2, vmax, p, False, steps)
    return bad


def recurrent_pairs(vmax: int, p: float = 0.5) -> tuple[np.ndarray, int]:
    """Return the pair patterns of states that cannot recur.

    These are :func:`forbidden_pairs` for ``steps = 1, 2, ...`` until one more step excludes
    no further pair.

    Parameters
    ----------
    vmax : int
        Maximum velocity.
    p : float, default 0.5
        Only whether ``p`` is 0, 1 or in between matters.

    Returns
    -------
    bad : ndarray of bool, shape (vmax + 1, D, vmax + 1)
        As :func:`forbidden_pairs`, trimmed to ``D`` = the longest excluded gap plus one.
    steps : int
        The last number of steps tried (its set equals the one before).

    Raises
    ------
    ParameterError
        If the set still grows at ``MAX_STEPS`` (the history tables would be too large), or
        for a bad ``vmax`` or ``p``.
    """
    vmax, p = check_vmax(vmax), check_p(p)
    previous = forbidden_pairs(vmax, steps=1, p=p)
    for steps in range(2, MAX_STEPS + 1):
        if (vmax + 1) ** (2 * steps + 2) > MAX_HISTORY_PAIRS:
            break
        bad = forbidden_pairs(vmax, steps=steps, p=p)
        width = previous.shape[1]
        same = not bad[:, width:].any() and (bad[:, :width] == previous).all()
        if same:
            top = int(np.nonzero(bad.any(axis=(0, 2)))[0].max()) + 1 if bad.any() else 1
            return bad[:, :top], steps
        previous = bad
    raise ParameterError(
        f"the excluded pairs for vmax={vmax} still grow at {steps} steps, beyond what the "
        "history tables can hold; use a smaller vmax"
    )
