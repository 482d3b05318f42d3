"""The random-sequential chain of a short open road: its states, its bound, its matrix.

The chain is that of one elementary update (the definition is in
:mod:`nasch.exact.open_road`, the Monte Carlo's in :mod:`nasch.engine.open_road`).

A state is the velocity of every cell (or empty) at every vmax, also at vmax = 1 under a
constant law (the velocity profile needs it); the states reachable from the empty road are
found by a breadth-first search, one level at a time and vectorised over the level, the
states coded as integers in base ``vmax + 2`` (:func:`sequential_chain`). The observables
are those of the stationary vector ``pi`` of the elementary chain, which is also that of the
configurations seen at the ends of time steps (``pi T = pi`` gives ``pi T^(L+1) = pi``):
``density_profile[x]`` is the probability that cell ``x`` is occupied, ``velocity_profile[x]``
the mean velocity of the car in it (the cells of its last move, ``vmax`` for a car that
entered and has not moved yet), ``current`` the cars leaving per time step,
``(L + 1) sum_s pi(s) P(exit in one elementary update | s)``, and ``entry_current`` likewise.

The bound of the parallel chain does not hold here (a car moves up behind a car that has
just moved), so the states are bounded before the search by
:func:`_count_sequential_states`: ``prod_x (1 + |V(x)|)``, ``V(x)`` the velocities a car in
cell ``x`` can have. A car of velocity ``v >= 1`` in cell ``x`` moved there from ``x - v``,
where its velocity ``w`` was at least ``v - 1`` (R1 adds one); in cell 0 a car is at rest
or has just entered at ``vmax``. For ``0 < p, alpha, beta < 1`` the bound is reached at
vmax = 1 (``3^L``) and vmax = 2 (measured at ``L = 6, 8, 10``), and exceeds the reached
states by 1 % at vmax = 3, ``L = 7``. It is checked against ``max_states``
(:data:`DEFAULT_MAX_SEQUENTIAL_ROAD_STATES` by default: vmax = 1 up to ``L = 12``), its
memory against the machine's, and a run expected to be long says so first.

The recurrent class and its stationary vector are found as for the parallel chain
(:mod:`nasch.exact.open_road`).
One elementary update changes one site, so this chain relaxes over about ``L + 1`` times as
many matrix products: its solve stops at a residual of ``1e-13 / n`` per entry for ``n``
states (about ``1e-13`` summed), where the rings' ``1e-13`` per entry left ``2·10^-9`` in the
current at vmax = 1, ``L = 12`` (measured). A deterministic road (``p``, ``alpha``, ``beta``
in {0, 1}) is still a random chain, the site picked being random. Under ``p_0 = 1`` (``p = 1``,
say) a car that has stopped never moves again (``u <= 1`` brakes to 0), and at vmax > 1 the
empty road can reach several absorbing jams, depending on the order of the updates: that is
refused, as several classes are under the parallel update.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import scipy.sparse as sp

from .._limits import check_memory
from .._pacing import LONG_RUN_SECONDS, _duration
from ..params import ParameterError
from ..road import RoadParams

__all__ = [
    "DEFAULT_MAX_SEQUENTIAL_ROAD_STATES",
    "SEQUENTIAL_TOLERANCE",
    "check_sequential_chain",
    "sequential_chain",
]

#: Largest bound on the states of the random-sequential chain
#: (:func:`_count_sequential_states`, reached at vmax = 1): vmax = 1 up to ``L = 12``
#: (``3^12 = 531441`` states), vmax = 2 up to ``L = 10``.
DEFAULT_MAX_SEQUENTIAL_ROAD_STATES = 600_000
#: Bound transitions (``states * (2 L + 3)``) of the random-sequential chain searched and
#: solved per second (5.7·10^5 measured at vmax = 1, ``L = 12``, on the loaded 2-core
#: machine; a slowly relaxing road takes longer): for the notice of a long run.
SEQUENTIAL_TRANSITIONS_PER_SECOND = 4e5
#: Summed residual the random-sequential solve aims at (module docstring).
SEQUENTIAL_TOLERANCE = 1e-13

_log = logging.getLogger("nasch.exact")


def _sequential_speeds(vmax: int, length: int) -> list[int]:
    """Count the velocities ``|V(x)|`` a car in cell ``x`` can have under random-sequential update.

    ``V(0) = {0, vmax}`` (at rest, or just entered); for ``x >= 1``, ``0`` and every
    ``1 <= v <= min(x, vmax)`` such that ``V(x - v)`` holds a velocity ``>= v - 1`` (the car
    came from ``x - v``, and R1 adds one to the velocity it had there).
    """
    fastest = [vmax]  # the largest velocity of V(x)
    sizes = [2]
    for x in range(1, length):
        speeds = [v for v in range(1, min(x, vmax) + 1) if fastest[x - v] >= v - 1]
        fastest.append(max(speeds))  # v = 1 always qualifies
        sizes.append(1 + len(speeds))
    return sizes


def _count_sequential_states(params: RoadParams, cap: float) -> tuple[float, float]:
    """Bound the states of :func:`sequential_chain` and the transitions it lists.

    The states: ``prod_x (1 + |V(x)|)`` (:func:`_sequential_speeds`; empty, or a car of one
    of those velocities); ``inf`` once above ``cap``. The transitions: at most
    ``2 L + 3`` per state (the stay, the entrance, two braking outcomes per car and the
    front car's exit), listed before the duplicates are summed.
    """
    states = 1.0
    # Every factor is at least 3, so the first log2(cap) + 2 cells exceed any cap reached.
    for size in _sequential_speeds(params.vmax, min(params.length, int(math.log2(cap)) + 2)):
        states *= 1 + size
        if states > cap:
            return math.inf, math.inf
    return states, states * (2.0 * params.length + 3.0)


def check_sequential_chain(params: RoadParams, max_states: int) -> None:
    """Refuse, or announce, the random-sequential enumeration before it starts.

    The bound of :func:`_count_sequential_states` against ``max_states``, the integer codes
    of the states (base ``vmax + 2``) against int64, the memory against the machine's.
    """
    states, transitions = _count_sequential_states(params, max(float(max_states), 1e15))
    where = f"vmax={params.vmax}, length={params.length}, update='random-sequential'"
    shown = f"up to {states:.0f}" if math.isfinite(states) else "more than 10^15"
    if states > max_states:
        raise ParameterError(
            f"state space too large: {shown} states for {where} (a bound on those "
            f"reachable); the limit is max_states={max_states}"
        )
    if (params.vmax + 2) ** params.length >= 2**63:
        raise ParameterError(
            f"state space too large: the states of {where} have no int64 code "
            f"((vmax + 2)^length >= 2^63)"
        )
    # Per state its code, digits, next-car cells, cells and the solver's vectors; per listed
    # transition its source, target code, probability, index and the sparse matrices.
    check_memory(
        f"the open road of {where} ({shown} states)",
        states * (128.0 + 24.0 * params.length) + 100.0 * transitions,
    )
    seconds = transitions / SEQUENTIAL_TRANSITIONS_PER_SECOND
    if seconds > LONG_RUN_SECONDS:
        _log.warning(
            "long run: up to %.0f states and %.0f transitions for %s, about %s at %.3g "
            "transitions/s; length and vmax change them",
            states, transitions, where, _duration(seconds), SEQUENTIAL_TRANSITIONS_PER_SECOND,
        )  # fmt: skip


def _sequential_moves(codes: np.ndarray, params: RoadParams):
    """Every outcome of one elementary update from each state of ``codes``.

    A state's code has digit ``x`` (base ``vmax + 2``) 0 for an empty cell ``x`` and
    ``v + 1`` for a car of velocity ``v``. Returns the source (index into ``codes``), target
    code and probability of every outcome (a state's outcomes sum to 1; duplicates are
    summed later), and the exit and entry rates of each state per time step.
    """
    L, vmax, alpha, beta = params.length, params.vmax, params.alpha, params.beta
    base = vmax + 2
    weight = base ** np.arange(L, dtype=np.int64)
    law = np.asarray(params.braking)
    share = 1.0 / (L + 1)  # the probability of each site
    digits = (codes[:, None] // weight) % base
    occupied = digits > 0
    # The cell of the next car ahead of each cell, L (the closed exit) for none.
    ahead = np.full(digits.shape, L, dtype=np.int64)
    for x in range(L - 2, -1, -1):
        ahead[:, x] = np.where(occupied[:, x + 1], x + 1, ahead[:, x + 1])
    src, dst, prob = [], [], []
    exit_rate = np.zeros(codes.size)
    entry_rate = np.zeros(codes.size)
    # Nothing happens: an empty cell picked, or the entrance with cell 0 occupied or no car.
    free = ~occupied[:, 0]
    stay = share * ((~occupied).sum(axis=1) + np.where(free, 1.0 - alpha, 1.0))
    if alpha > 0.0:
        rows = np.flatnonzero(free)
        src.append(rows)
        dst.append(codes[rows] + (vmax + 1))
        prob.append(np.full(rows.size, share * alpha))
        entry_rate[rows] = alpha
    for x in range(L):
        rows = np.flatnonzero(occupied[:, x])
        v = digits[rows, x] - 1
        gone = codes[rows] - (v + 1) * weight[x]  # the code without this car
        u = np.minimum(v + 1, vmax)
        front = ahead[rows, x] == L
        reach = front & (x + u >= L)  # the front car can leave
        if beta > 0.0:
            leave = rows[reach]
            src.append(leave)
            dst.append(gone[reach])
            prob.append(np.full(leave.size, share * beta))
            exit_rate[leave] = beta
        u = np.minimum(u, ahead[rows, x] - x - 1)  # the car ahead, or the closed exit
        scale = share * np.where(reach, 1.0 - beta, 1.0)
        brake = law[v]  # p_v at the velocity before R1
        for w, pr in ((u, scale * np.where(u > 0, 1.0 - brake, 1.0)), (u - 1, scale * brake)):
            ok = (pr > 0.0) & (w >= 0)
            src.append(rows[ok])
            dst.append(gone[ok] + (w[ok] + 1) * weight[x + w[ok]])
            prob.append(pr[ok])
    rows = np.flatnonzero(stay > 0.0)
    src.append(rows)
    dst.append(codes[rows])
    prob.append(stay[rows])
    return np.concatenate(src), np.concatenate(dst), np.concatenate(prob), exit_rate, entry_rate


def sequential_chain(params: RoadParams, max_states: int):
    """Build the random-sequential chain on the states reachable from the empty road.

    A breadth-first search, one level at a time: the outcomes of every state of the level
    at once (:func:`_sequential_moves`), the new targets found among the sorted codes seen.
    Returns the matrix of one elementary update (state 0 the empty road), the cells
    ``(states, L)`` (-1 empty, else the velocity) and the exit and entry rates per time step.
    """
    L = params.length
    level = np.zeros(1, dtype=np.int64)  # the empty road
    seen = level
    found = [level]
    total = 1
    srcs, dsts, probs, exits, entries = [], [], [], [], []
    while level.size:
        src, dst, prob, exit_rate, entry_rate = _sequential_moves(level, params)
        srcs.append(src + (total - level.size))
        dsts.append(dst)
        probs.append(prob)
        exits.append(exit_rate)
        entries.append(entry_rate)
        targets = np.unique(dst)
        at = np.minimum(np.searchsorted(seen, targets), seen.size - 1)
        level = targets[seen[at] != targets]
        total += level.size
        if total > max_states:
            raise ParameterError(
                f"state space too large: more than max_states={max_states} states for "
                f"vmax={params.vmax}, length={L}, update='random-sequential'"
            )
        seen = np.sort(np.concatenate([seen, level]), kind="stable")  # two sorted runs
        found.append(level)
    codes = np.concatenate(found)
    order = np.argsort(codes)
    cols = order[np.searchsorted(codes[order], np.concatenate(dsts))]
    matrix = sp.coo_matrix(
        (np.concatenate(probs), (np.concatenate(srcs), cols)), shape=(total, total)
    ).tocsr()
    digits = (codes[:, None] // (params.vmax + 2) ** np.arange(L, dtype=np.int64)) % (
        params.vmax + 2
    )
    return matrix, digits - 1, np.concatenate(exits), np.concatenate(entries)
