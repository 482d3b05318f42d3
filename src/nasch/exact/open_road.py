"""Exact stationary state of a short open road by enumerating its Markov chain.

The update is the simulator's (:mod:`nasch.engine.open_road`): from the configuration at the
start of a step a car enters an empty cell 0 with probability ``alpha`` (velocity
``vmax``), every car but the front one applies R1-R4, and the front car leaves with
probability ``beta`` when it can reach beyond the last cell. States are observed after the
move, as the simulator samples them.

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

The stationary vector is that of the one recurrent class reached from the empty road,
solved as for the rings (:func:`nasch.exact.enumerate._stationary`: sparse LU for small
classes, power iteration with a BiCGSTAB polish for large ones). A deterministic road
(``p``, ``alpha``, ``beta`` in {0, 1}) ends on one periodic orbit, whose time average the
stationary vector of its class is.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .._results import plain_list
from ..params import ParameterError, check_int
from ..road import RoadParams, bulk_slice
from ._chain import closed_classes
from .enumerate import _stationary

__all__ = [
    "DEFAULT_MAX_ROAD_STATES",
    "DEFAULT_MAX_ROAD_TRANSITIONS",
    "OpenRoadExact",
    "open_road_exact",
]

#: Largest number of (state, decision pattern) pairs the vmax = 1 matrix may have (about
#: 0.6 GB while it is assembled): ``L = 17`` at ``0 < p, alpha, beta < 1``.
DEFAULT_MAX_ROAD_TRANSITIONS = 20_000_000
#: Largest number of states the enumeration with velocities explores.
DEFAULT_MAX_ROAD_STATES = 200_000


@dataclass(frozen=True)
class OpenRoadExact:
    """Exact stationary state of one open road.

    Attributes
    ----------
    params : RoadParams
    current : float
        Cars leaving per step.
    entry_current : float
        Cars entering per step (equal to ``current``: a check of the solution).
    mean_density : float
        Cars per cell.
    bulk_density : float
        Mean of ``density_profile`` over :func:`nasch.road.bulk_slice`, as in the simulator.
    density_profile : ndarray, shape (length,)
        Probability that cell ``x`` is occupied, after the move.
    velocity_profile : ndarray, shape (length,)
        Mean velocity of the cars in cell ``x`` (cells moved in the last step, ``vmax`` for
        a car that just entered); NaN for a cell that is never occupied.
    states : int
        States enumerated.
    recurrent_states : int
        Size of the recurrent class.
    residual : float
        ``max |pi T - pi|``.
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

    def to_json(self) -> dict:
        """The JSON of ``nasch exact --boundary open``."""
        return {
            **self.params.to_dict(),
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
    max_states: int = DEFAULT_MAX_ROAD_STATES,
    max_transitions: int = DEFAULT_MAX_ROAD_TRANSITIONS,
) -> OpenRoadExact:
    """Exact stationary state of an open road of ``length`` cells.

    Parameters
    ----------
    vmax : int
    p : float or sequence of float
        Braking probability, in [0, 1], or a braking law ``p_0..p_vmax``
        (:func:`nasch.params.check_braking`).
    alpha, beta : float
        Entrance and exit probabilities, in [0, 1].
    length : int
        ``>= vmax + 1``.
    velocities : bool, optional
        Keep the velocities in the state (the only way for ``vmax > 1`` or a law that
        depends on the velocity); ``None``: only there. At ``vmax = 1`` under a constant law
        both give the same result (a test).
    max_states, max_transitions : int
        Limits of the enumeration with velocities and of the ``vmax = 1`` matrix; checked
        before anything is allocated where they can be (``vmax = 1``), else while
        exploring.

    Returns
    -------
    OpenRoadExact

    Examples
    --------
    >>> r = open_road_exact(1, 0.0, alpha=1.0, beta=1.0, length=6)
    >>> r.current
    0.5
    """
    params = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    max_states = check_int("max_states", max_states, low=1)
    max_transitions = check_int("max_transitions", max_transitions, low=1)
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
    """The outcomes of one event of probability ``prob`` that have a nonzero weight."""
    return [(f, w) for f, w in ((True, prob), (False, 1.0 - prob)) if w > 0.0]


def _occupation_chain(params: RoadParams, max_transitions: int):
    """The vmax = 1 chain on the ``2**L`` occupations (bit ``x``: cell ``x``).

    Returns the matrix, the occupation ``(2**L, L)``, the exit and entry rates per state and
    the rate of the event that fills each cell (the flow into it), ``(2**L, L)``.
    """
    L = params.length
    total = _count_transitions(params)
    if total > max_transitions:
        raise ParameterError(
            f"state space too large: {total:.0f} transitions for length={L} (vmax=1); the "
            f"limit is max_transitions={max_transitions}"
        )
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


def _count_transitions(params: RoadParams) -> float:
    """``sum over states of 2**(random events active)``, by a transfer matrix over the cells.

    ``f[b]``: the sum over the occupations of the cells so far that end with ``b``; a random
    event (probability strictly between 0 and 1) that becomes active doubles the weight.
    Nothing of size ``2**L`` is allocated, so a refusal is instant.
    """

    def doubles(prob: float) -> float:
        return 2.0 if 0.0 < prob < 1.0 else 1.0

    hop = doubles(1.0 - params.p)
    f = np.array([doubles(params.alpha), 1.0])  # cell 0 empty: the entrance is active
    for _ in range(params.length - 1):
        # 1 -> 0 activates the hop into the next cell.
        f = np.array([f[0] + hop * f[1], f[0] + f[1]])
    return float(f[0] + doubles(params.beta) * f[1])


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
    """The chain on cell states reachable from the empty road, by breadth-first search."""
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
