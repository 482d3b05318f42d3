"""Exact stationary state of a short open road by enumerating its Markov chain.

The parallel update is the simulator's (:mod:`nasch.engine.open_road`; the random-sequential
update: below): from the configuration at the start of a step a car enters an empty cell 0
with probability ``alpha`` (velocity ``vmax``), every car but the front one applies R1-R4,
and the front car leaves with probability ``beta`` when it can reach beyond the last cell.
States are observed after the move, as the simulator samples them.

* ``vmax = 1``: a car's velocity does not influence its next move (``min(v + 1, 1) = 1``),
  so a state is the occupation of the ``L`` cells, ``2**L`` states. One step is a set of
  independent events, each active on the configuration at the start of the step: the
  entrance (cell 0 empty, probability ``alpha``), a hop across bond ``x -> x + 1`` (car in
  ``x``, ``x + 1`` empty, probability ``1 - p``) and the exit (car in ``L - 1``,
  probability ``beta``). Events never share a cell, so a decision pattern toggles disjoint
  bits; the matrix is built vectorised over all states. Since a car in cell ``x`` has
  velocity 1 exactly when it arrived in the last step, ``rho(x) v(x)`` is the rate of the
  event that fills ``x``, computed from the stationary vector.
* any ``vmax`` (very short roads): a state is the velocity of every cell (or empty); the
  states reachable from the empty road are found by breadth-first search.
* a braking law ``p_v`` (any ``vmax``): a car brakes with probability ``p_v[v]``, ``v`` its
  velocity at the start of the step (``vmax`` for a car that entered in the last step), so
  the velocity is part of the state even at ``vmax = 1`` (whether the car moved in the last
  step): the enumeration with velocities. A constant law is the occupation chain above.

Before anything is enumerated the states are counted (:func:`_count_cell_states`): the
configurations in which every car has moved at most the empty cells behind it (the car
behind could not have passed its old cell; the rearmost car came from the road) are a bound
on the reachable ones, counted with their decision patterns by a transfer matrix over the
cells. The bound is checked against ``max_states``, its memory against the machine's, and a
run expected to be long says so first.

The stationary vector is that of the one recurrent class reached from the empty road,
solved as for the rings (:func:`nasch.exact.enumerate._stationary`: sparse LU for small
classes, power iteration with a BiCGSTAB polish for large ones). A deterministic road
(``p``, ``alpha``, ``beta`` in {0, 1}) ends on one periodic orbit, whose time average the
stationary vector of its class is.

Random-sequential update
------------------------
``update="random-sequential"`` solves the chain of one elementary update (the definition the
Monte Carlo kernel implements):

* One time step is ``L + 1`` elementary updates. Each elementary update picks one of
  ``L + 1`` sites uniformly at random: site 0 is the entrance, site ``x + 1`` is cell ``x``
  (``x = 0 .. L - 1``).
* The entrance picked: if cell 0 is empty, a car enters cell 0 with probability ``alpha``,
  with velocity ``vmax``. If cell 0 is occupied, nothing happens.
* An empty cell picked: nothing happens.
* A cell ``x`` holding a car of velocity ``v`` picked: R1-R4 for this car alone, against the
  current configuration. The front car (no car ahead on the road) accelerates,
  ``u = min(v + 1, vmax)``. If ``x + u >= L`` it leaves the road with probability ``beta``
  (leaving replaces the move: no braking); otherwise (probability ``1 - beta``) the closed
  exit acts as a car at rest just beyond the road, ``u = L - 1 - x``. Any other car, the
  car ahead in cell ``y``, has ``u = min(v + 1, vmax, y - x - 1)``. Then (unless it left)
  the car brakes, ``u <- max(u - 1, 0)`` with probability ``p_v[v]`` (the braking law at the
  velocity before R1; one constant ``p`` for NaSch), moves to ``x + u`` and its velocity
  becomes ``u``.

The enumeration, its bound on the states and its solver tolerance are in
:mod:`nasch.exact._open_sequential`; its observables are those of the stationary vector
``pi`` of the elementary chain, which is also that of the configurations seen at the ends of
time steps (``pi T = pi`` gives ``pi T^(L+1) = pi``): ``current`` is the cars leaving per
time step, ``(L + 1) sum_s pi(s) P(exit in one elementary update | s)``, and
``entry_current`` likewise.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .._limits import check_memory
from .._pacing import LONG_RUN_SECONDS, _duration
from .._results import plain_list
from .._schemes import check_update
from ..params import ParameterError, check_int
from ..road import RoadParams, bulk_slice
from ._chain import closed_classes
from ._open_sequential import (
    DEFAULT_MAX_SEQUENTIAL_ROAD_STATES,
    SEQUENTIAL_TOLERANCE,
    check_sequential_chain,
    sequential_chain,
)
from .enumerate import _stationary

__all__ = [
    "DEFAULT_MAX_ROAD_STATES",
    "DEFAULT_MAX_ROAD_TRANSITIONS",
    "DEFAULT_MAX_SEQUENTIAL_ROAD_STATES",
    "OpenRoadExact",
    "open_road_exact",
]

#: Largest number of (state, decision pattern) pairs the vmax = 1 matrix may have (about
#: 0.6 GB while it is assembled): ``L = 17`` at ``0 < p, alpha, beta < 1``.
DEFAULT_MAX_ROAD_TRANSITIONS = 20_000_000
#: Largest bound on the states of the enumeration with velocities (:func:`_count_cell_states`;
#: it exceeds the states reached by up to half near this size: L = 13 reaches 1.7-1.8·10^5).
DEFAULT_MAX_ROAD_STATES = 300_000
#: Transitions the breadth-first search explores per second (measured 2.3-2.5·10^5 on the
#: loaded 2-core machine): for the notice of a long run.
ROAD_TRANSITIONS_PER_SECOND = 2e5
#: Transitions the vmax = 1 matrix is built and solved with per second (1.4·10^6 measured at
#: L = 18, the lower end of the runs on the loaded machine).
OCCUPATION_TRANSITIONS_PER_SECOND = 1e6

_log = logging.getLogger("nasch.exact")


@dataclass(frozen=True)
class OpenRoadExact:
    """Exact stationary state of one open road.

    Attributes
    ----------
    params : RoadParams
        The road: ``vmax``, ``p`` (or the braking law), ``length``, ``alpha`` and ``beta``.
    current : float
        Cars leaving per time step (under random-sequential update: per ``length + 1``
        elementary updates).
    entry_current : float
        Cars entering per time step (equal to ``current``: a check of the solution).
    mean_density : float
        Cars per cell.
    bulk_density : float
        Mean of ``density_profile`` over :func:`nasch.road.bulk_slice`, as in the simulator.
    density_profile : ndarray, shape (length,)
        Probability that cell ``x`` is occupied, after the move.
    velocity_profile : ndarray, shape (length,)
        Mean velocity of the cars in cell ``x`` (cells moved in the last step, or in the
        car's last elementary update; ``vmax`` for a car that just entered); NaN for a cell
        that is never occupied.
    states : int
        States enumerated.
    recurrent_states : int
        Size of the recurrent class.
    residual : float
        ``max |pi T - pi|`` (``T`` the matrix of one step, or of one elementary update).
    update : str
        The update scheme, ``"parallel"`` or ``"random-sequential"``.
    """

    params: RoadParams
    current: float
    entry_current: float
    mean_density: float
    bulk_density: float
    density_profile: np.ndarray = field(repr=False)
    velocity_profile: np.ndarray = field(repr=False)
    states: int
    recurrent_states: int
    residual: float
    update: str = "parallel"

    def to_json(self) -> dict:
        """Return the JSON of ``nasch exact --boundary open``.

        Returns
        -------
        dict
            The parameters' own keys, ``update`` (only when it is not parallel), and every
            other field, as plain numbers and lists (NaN of ``velocity_profile`` as
            ``None``).
        """
        return {
            **self.params.to_dict(),
            # Only for other updates: the JSON of parallel roads stays as it always was.
            **({"update": self.update} if self.update != "parallel" else {}),
            "current": self.current,
            "entry_current": self.entry_current,
            "mean_density": self.mean_density,
            "bulk_density": self.bulk_density,
            "density_profile": plain_list(self.density_profile),
            "velocity_profile": [None if np.isnan(v) else float(v) for v in self.velocity_profile],
            "states": self.states,
            "recurrent_states": self.recurrent_states,
            "residual": self.residual,
        }


def open_road_exact(
    vmax: int,
    p: float | Sequence[float],
    *,
    alpha: float,
    beta: float,
    length: int,
    velocities: bool | None = None,
    max_states: int | None = None,
    max_transitions: int = DEFAULT_MAX_ROAD_TRANSITIONS,
    update: str = "parallel",
) -> OpenRoadExact:
    """Compute the exact stationary state of an open road of ``length`` cells.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or sequence of float
        Braking probability, in [0, 1], or a braking law ``p_0..p_vmax``
        (:func:`nasch.params.check_braking`).
    alpha, beta : float
        Entrance and exit probabilities, in [0, 1].
    length : int
        ``>= vmax + 1``.
    velocities : bool, optional
        Keep the velocities in the state (the only way for ``vmax > 1``, a law that depends
        on the velocity or the random-sequential update); ``None``: only there. At
        ``vmax = 1`` under a constant law and parallel update both give the same result (a
        test).
    max_states : int, optional
        Limit of the enumeration with velocities, on the bound of its states
        (:func:`_count_cell_states`, or :func:`_count_sequential_states` under
        random-sequential update); ``None``: :data:`DEFAULT_MAX_ROAD_STATES`, or
        :data:`DEFAULT_MAX_SEQUENTIAL_ROAD_STATES` under random-sequential update.
    max_transitions : int
        Limit of the parallel ``vmax = 1`` matrix. Both limits are checked, with the memory
        they need, before anything is enumerated (a deterministic parallel road, one orbit
        far below the bound, is stopped by the search at ``max_states``).
    update : {"parallel", "random-sequential"}
        One step of the parallel update, or the chain of one elementary random-sequential
        update (module docstring; ``length + 1`` of them are one time step, and the
        currents are per time step).

    Returns
    -------
    OpenRoadExact
        The stationary state of the one recurrent class reachable from the empty road.

    Raises
    ------
    ParameterError
        Invalid parameters (see :class:`nasch.road.RoadParams`), an unknown ``update``,
        ``velocities=False`` with ``vmax > 1``, a velocity-dependent law or
        random-sequential update, a chain above the limits or the machine's memory, or
        several recurrent classes reachable from the empty road.

    Examples
    --------
    >>> r = open_road_exact(1, 0.0, alpha=1.0, beta=1.0, length=6)
    >>> r.current
    0.5
    >>> s = open_road_exact(1, 0.0, alpha=1.0, beta=1.0, length=6, update="random-sequential")
    >>> round(s.current, 12)  # the TASEP's (L + 2) / (2 (2 L + 1))
    0.307692307692
    """
    params = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    sequential = check_update(update) == "random-sequential"
    if max_states is None:
        max_states = DEFAULT_MAX_SEQUENTIAL_ROAD_STATES if sequential else DEFAULT_MAX_ROAD_STATES
    max_states = check_int("max_states", max_states, low=1)
    max_transitions = check_int("max_transitions", max_transitions, low=1)
    if sequential:
        if velocities is not None and not velocities:
            raise ParameterError(
                "velocities must be True for update='random-sequential' (a car's velocity is "
                "that of its last elementary update)"
            )
        return _sequential_road(params, max_states)
    needed = params.vmax > 1 or params.velocity_dependent
    velocities = needed if velocities is None else bool(velocities)
    if params.vmax > 1 and not velocities:
        raise ParameterError(f"velocities must be True for vmax > 1, got vmax={params.vmax}")
    if params.velocity_dependent and not velocities:
        raise ParameterError(
            f"velocities must be True for a braking law that depends on the velocity, "
            f"got p={list(params.p)}"
        )
    if velocities:
        _check_cells_chain(params, max_states)
        matrix, cells, out_rate, in_rate = _cells_chain(params, max_states)
        occupied = cells >= 0
        speed = np.where(occupied, cells, 0).astype(float)
    else:
        matrix, occupied, out_rate, in_rate, fill_rate = _occupation_chain(params, max_transitions)
        speed = fill_rate
    keep = _recurrent_class(matrix)
    pi, residual = _stationary(matrix[keep][:, keep].tocsr())
    rho = pi @ occupied[keep].astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        vel = np.where(rho > 0, (pi @ speed[keep]) / np.where(rho > 0, rho, 1.0), np.nan)
    bulk = bulk_slice(params.length)
    return OpenRoadExact(
        params=params,
        current=float(pi @ out_rate[keep]),
        entry_current=float(pi @ in_rate[keep]),
        mean_density=float(rho.mean()),
        bulk_density=float(rho[bulk].mean()),
        density_profile=rho,
        velocity_profile=vel,
        states=int(matrix.shape[0]),
        recurrent_states=int(keep.size),
        residual=residual,
    )


def _recurrent_class(matrix: sp.csr_matrix) -> np.ndarray:
    """States of the one closed class reachable from state 0 (the empty road)."""
    reach = np.sort(
        csgraph.breadth_first_order(matrix, 0, directed=True, return_predecessors=False)
    )
    sub = matrix[reach][:, reach].tocsr()
    labels, closed = closed_classes(sub)
    if closed.size != 1:
        raise ParameterError(
            f"the stationary state depends on chance: {closed.size} recurrent classes are "
            "reachable from the empty road"
        )
    return reach[labels == closed[0]]


def _branches(prob: float) -> list[tuple[bool, float]]:
    """Return the outcomes of one event of probability ``prob`` that have a nonzero weight."""
    return [(f, w) for f, w in ((True, prob), (False, 1.0 - prob)) if w > 0.0]


def _occupation_chain(params: RoadParams, max_transitions: int):
    """Build the vmax = 1 chain on the ``2**L`` occupations (bit ``x``: cell ``x``).

    Returns the matrix, the occupation ``(2**L, L)``, the exit and entry rates per state and
    the rate of the event that fills each cell (the flow into it), ``(2**L, L)``.
    """
    L = params.length
    total = _count_transitions(params, cap=max_transitions)
    if total > max_transitions:
        shown = f"{total:.0f}" if math.isfinite(total) else f"more than {max_transitions}"
        raise ParameterError(
            f"state space too large: {shown} transitions for length={L} (vmax=1); the "
            f"limit is max_transitions={max_transitions}"
        )
    # Per state its index, occupation, active events, fill rates and the products of the
    # patterns' flips (int64 over the events); per transition the lists and the matrix.
    check_memory(
        f"the open road of vmax=1, length={L} (2^{L} states, {total:.0f} transitions)",
        2.0**L * (24.0 * L + 64.0) + 80.0 * total,
    )
    seconds = total / OCCUPATION_TRANSITIONS_PER_SECOND
    if seconds > LONG_RUN_SECONDS:
        _log.warning(
            "long run: 2^%d states and %.0f transitions for vmax=1, length=%d, about %s at "
            "%.3g transitions/s; length changes them",
            L, total, L, _duration(seconds), OCCUPATION_TRANSITIONS_PER_SECOND,
        )  # fmt: skip
    n = 1 << L
    s = np.arange(n, dtype=np.int64)
    occ = ((s[:, None] >> np.arange(L)) & 1).astype(bool)
    # Events: 0 the entrance, 1 + x the hop x -> x + 1, L the exit.
    active = np.empty((n, L + 1), dtype=bool)
    active[:, 0] = ~occ[:, 0]
    active[:, 1:L] = occ[:, :-1] & ~occ[:, 1:]
    active[:, L] = occ[:, L - 1]
    weight = np.array([params.alpha, *([1.0 - params.p] * (L - 1)), params.beta])
    toggle = np.array(
        [1, *((3 << x) for x in range(L - 1)), 1 << (L - 1)], dtype=np.int64
    )  # bits an event flips
    fill = np.zeros((n, L))  # rate of the event that fills cell x: entrance, or hop x-1 -> x
    fill[:, 0] = active[:, 0] * weight[0]
    fill[:, 1:] = active[:, 1:L] * weight[1:L]
    out_rate = active[:, L] * weight[L]
    in_rate = active[:, 0] * weight[0]
    sure = weight == 1.0
    random = (weight > 0.0) & ~sure
    base = s ^ ((active & sure) @ toggle)
    branching = active & random
    k = branching.sum(axis=1)
    total = float(np.sum(2.0**k))
    if total > max_transitions:
        raise ParameterError(
            f"state space too large: {total:.0f} transitions for length={L} (vmax=1); the "
            f"limit is max_transitions={max_transitions}"
        )
    rows, cols, probs = [], [], []
    for kk in np.unique(k):
        sel = np.flatnonzero(k == kk)
        ev = np.nonzero(branching[sel])[1].reshape(sel.size, kk)  # (m, kk) event ids
        pats = np.array(list(itertools.product((0, 1), repeat=int(kk))), dtype=np.int64)
        pats = pats.reshape(2**kk, kk)  # (P, kk): 1 = the event fires
        flips = (pats[None, :, :] * toggle[ev][:, None, :]).sum(axis=2)  # (m, P)
        w = weight[ev][:, None, :]
        pr = np.where(pats[None, :, :] == 1, w, 1.0 - w).prod(axis=2)  # (m, P)
        rows.append(np.repeat(sel, 2**kk))
        cols.append((base[sel][:, None] ^ flips).ravel())
        probs.append(pr.ravel())
    matrix = sp.coo_matrix(
        (np.concatenate(probs), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    return matrix, occ, out_rate, in_rate, fill


def _count_transitions(params: RoadParams, cap: float = math.inf) -> float:
    """``sum over states of 2**(random events active)``, by a transfer matrix over the cells.

    ``f[b]``: the sum over the occupations of the cells so far that end with ``b``; a random
    event (probability strictly between 0 and 1) that becomes active doubles the weight.
    Nothing of size ``2**L`` is allocated, and the sum, which at least doubles with every
    cell, is given up as ``inf`` once above ``cap``, so a refusal is instant at any length.
    """

    def doubles(prob: float) -> float:
        return 2.0 if 0.0 < prob < 1.0 else 1.0

    hop = doubles(1.0 - params.p)
    f = np.array([doubles(params.alpha), 1.0])  # cell 0 empty: the entrance is active
    for _ in range(params.length - 1):
        if f.sum() > cap:
            return math.inf
        # 1 -> 0 activates the hop into the next cell.
        f = np.array([f[0] + hop * f[1], f[0] + f[1]])
    return float(f[0] + doubles(params.beta) * f[1])


def _outcomes(prob: float) -> int:
    """Outcomes of an event of probability ``prob`` with a nonzero weight (as :func:`_branches`)."""
    return 2 if 0.0 < prob < 1.0 else 1


def _count_cell_states(params: RoadParams, cap: float) -> tuple[float, float]:
    """Bound the states of :func:`_cells_chain` and their transitions, before any search.

    A state reached after the move satisfies: the rearmost car moved at most the cells behind
    it (a car in cell 0 has velocity 0, or ``vmax`` if it just entered), every other car at
    most the empty cells between it and the car behind (that car moved at most up to the
    cell behind this one's old cell). These configurations are counted by a transfer matrix
    over the cells, each with the number of outcomes :func:`_moves` yields from it (the
    product of its cars' and the entrance's, for the transitions). The state of the matrix
    is the velocity of the last car so far (row) and the empty cells after it (column, at
    most ``vmax``: beyond, nothing depends on it). Equal to the reached states for vmax = 1;
    up to 1.5 times more at vmax = 2..5 and ``L <= 13`` (measured).

    Every cell at least doubles the count (empty, or a car at rest), so the count exceeds
    ``cap`` after ``log2(cap) + 2`` cells: the sweep stops there and returns ``(inf, inf)``.
    In those cells only the car that entered is faster than its cell number, so the
    matrix has ``min(vmax, cells) + 2`` rows, one of them that car's.
    """
    vmax, length = params.vmax, params.length
    cells = min(length, int(math.log2(max(cap, 1.0))) + 3)
    top = min(vmax, cells)  # largest velocity and gap that need their own row and column
    speeds = list(range(top + 1)) + ([vmax] if vmax > top else [])
    law = params.p

    def brake_outcomes(v: int) -> int:
        return _outcomes(law[v] if isinstance(law, tuple) else law)

    rows = len(speeds)
    fast = rows - 1 if vmax > top else vmax  # the row of velocity vmax
    random_car = np.array([brake_outcomes(v) for v in speeds], dtype=float)
    # A car's outcomes once the cell after it is known: none to choose without a gap.
    closing = np.ones((rows, top + 1))
    closing[:, 1:] = random_car[:, None]
    count = np.zeros((rows, top + 1))
    trans = np.zeros((rows, top + 1))
    # Cell 0: empty (the entrance is active), or a car at rest or just entered.
    none_count, none_trans = 1.0, float(_outcomes(params.alpha))
    count[0, 0] += 1.0
    trans[0, 0] += 1.0
    count[fast, 0] += 1.0
    trans[fast, 0] += 1.0
    for x in range(1, length):
        if none_count + count.sum() > cap:
            return math.inf, math.inf
        # A car of velocity w in cell x: after a gap g >= w, or the rearmost (w <= x).
        closed = (count.sum(axis=0), (trans * closing).sum(axis=0))
        new_count = np.zeros_like(count)
        new_trans = np.zeros_like(trans)
        reach = min(x, vmax)
        for w in range(min(reach, top) + 1):
            new_count[w, 0] = closed[0][w:].sum() + none_count
            new_trans[w, 0] = closed[1][w:].sum() + none_trans
        # Or the cell is empty: one more empty cell after the last car.
        new_count[:, 1:] += count[:, :-1]
        new_trans[:, 1:] += trans[:, :-1]
        new_count[:, -1] += count[:, -1]
        new_trans[:, -1] += trans[:, -1]
        count, trans = new_count, new_trans
    total = none_count + count.sum()
    if total > cap:
        return math.inf, math.inf
    # The front car: it may leave when it reaches beyond the road (u > the cells ahead).
    gap = np.arange(top + 1)[None, :]
    u = np.minimum(np.array(speeds) + 1, vmax)[:, None]
    leave = float(params.beta > 0.0) + float(params.beta < 1.0) * closing
    front = np.where(u > gap, leave, random_car[:, None])
    return total, none_trans + float((trans * front).sum())


def _check_cells_chain(params: RoadParams, max_states: int) -> None:
    """Refuse, or announce, the enumeration with velocities before it starts.

    A road with a random event (an entrance, exit or braking probability strictly between
    0 and 1) is refused when the bound of :func:`_count_cell_states` exceeds ``max_states``.
    A deterministic road is one orbit of the empty road, one transition per state: the
    bound can be far above it, so only the search stops it at ``max_states`` (in at most
    ``max_states`` steps, a few seconds), and its memory is checked for that many states.
    """
    memory_cap = 1e15  # no count of interest is larger; the memory check refuses far below
    states, transitions = _count_cell_states(params, max(float(max_states), memory_cap))
    where = f"vmax={params.vmax}, length={params.length}"
    shown = f"up to {states:.0f}" if math.isfinite(states) else "more than 10^15"
    law = params.p if isinstance(params.p, tuple) else (params.p,)
    random = any(0.0 < q < 1.0 for q in (params.alpha, params.beta, *law))
    if random and states > max_states:
        raise ParameterError(
            f"state space too large: {shown} states for {where} (a bound on those "
            f"reachable); the limit is max_states={max_states}"
        )
    if not random:
        states = transitions = min(states, float(max_states))
        shown = f"up to {states:.0f}"
    # Per state its tuple, dictionary entry and rates; per transition three list entries.
    check_memory(
        f"the open road of {where} ({shown} states)",
        states * (256.0 + 8.0 * params.length) + 100.0 * transitions,
    )
    seconds = transitions / ROAD_TRANSITIONS_PER_SECOND
    if seconds > LONG_RUN_SECONDS:
        _log.warning(
            "long run: up to %.0f states and %.0f transitions for %s, up to about %s at "
            "%.3g transitions/s; length and vmax change them",
            states, transitions, where, _duration(seconds), ROAD_TRANSITIONS_PER_SECOND,
        )  # fmt: skip


def _moves(cells: tuple[int, ...], params: RoadParams):
    """Every outcome of one step from ``cells`` (-1 empty, else the velocity).

    Yields ``(probability, new cells, exited, entered)``.
    """
    L, vmax, law = params.length, params.vmax, params.braking
    cars = [x for x in range(L) if cells[x] >= 0]
    options = []  # per car: list of (cells moved or None for leaving, weight)
    for i, x in enumerate(cars):
        front = i == len(cars) - 1
        u = min(cells[x] + 1, vmax) if front else min(cells[x] + 1, vmax, cars[i + 1] - x - 1)
        opts = []
        if front and x + u >= L:
            if params.beta > 0.0:
                opts.append((None, params.beta))
            u, scale = L - 1 - x, 1.0 - params.beta
        else:
            scale = 1.0
        if scale > 0.0:
            if u == 0:
                opts.append((0, scale))
            else:
                # p_v of the velocity at the start of the step, before R1.
                opts += [(u - b, scale * w) for b, w in _branches(law[cells[x]])]
        options.append(opts)
    enter = _branches(params.alpha) if cells[0] < 0 else [(False, 1.0)]
    for entered, we in enter:
        for combo in itertools.product(*options):
            prob = we
            new = [-1] * L
            exited = 0
            for x, (w, wt) in zip(cars, combo, strict=True):
                prob *= wt
                if w is None:
                    exited = 1
                else:
                    new[x + w] = w
            if entered:
                new[0] = vmax
            yield prob, tuple(new), exited, int(entered)


def _cells_chain(params: RoadParams, max_states: int):
    """Build the chain on cell states reachable from the empty road, by breadth-first search."""
    L = params.length
    start = (-1,) * L
    index = {start: 0}
    order = [start]
    rows, cols, probs, out_rate, in_rate = [], [], [], [], []
    head = 0
    while head < len(order):
        state = order[head]
        out = inn = 0.0
        for prob, new, exited, entered in _moves(state, params):
            j = index.get(new)
            if j is None:
                if len(order) >= max_states:
                    raise ParameterError(
                        f"state space too large: more than max_states={max_states} states "
                        f"for vmax={params.vmax}, length={L}"
                    )
                j = index[new] = len(order)
                order.append(new)
            rows.append(head)
            cols.append(j)
            probs.append(prob)
            out += prob * exited
            inn += prob * entered
        out_rate.append(out)
        in_rate.append(inn)
        head += 1
    n = len(order)
    matrix = sp.coo_matrix((probs, (rows, cols)), shape=(n, n)).tocsr()
    return matrix, np.array(order, dtype=np.int64), np.array(out_rate), np.array(in_rate)


# --- Random-sequential update (module docstring) ------------------------------------------


def _sequential_road(params: RoadParams, max_states: int) -> OpenRoadExact:
    """Solve the random-sequential chain of ``params`` (after the size checks)."""
    check_sequential_chain(params, max_states)
    matrix, cells, out_rate, in_rate = sequential_chain(params, max_states)
    keep = _recurrent_class(matrix)
    pi, residual = _stationary(
        matrix[keep][:, keep].tocsr(),
        tol=min(SEQUENTIAL_TOLERANCE, SEQUENTIAL_TOLERANCE / keep.size),
    )
    occupied = cells[keep] >= 0
    rho = pi @ occupied.astype(float)
    moved = pi @ np.where(occupied, cells[keep], 0).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        vel = np.where(rho > 0, moved / np.where(rho > 0, rho, 1.0), np.nan)
    bulk = bulk_slice(params.length)
    return OpenRoadExact(
        params=params,
        current=float(pi @ out_rate[keep]),
        entry_current=float(pi @ in_rate[keep]),
        mean_density=float(rho.mean()),
        bulk_density=float(rho[bulk].mean()),
        density_profile=rho,
        velocity_profile=vel,
        states=int(matrix.shape[0]),
        recurrent_states=int(keep.size),
        residual=residual,
        update="random-sequential",
    )
