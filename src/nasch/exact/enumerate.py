"""Exact stationary state of a small ring by enumerating its Markov chain (any vmax).

The states are the configurations of ``N`` cars on ``L`` cells, observed after the move
(ordering R1234) and counted up to translation (:mod:`nasch.exact._space`). By default only
states that have a predecessor for ``0 < p < 1`` are enumerated: every recurrent state at
every ``p`` is among them (a recurrent state is the image of its predecessor in the class),
and they are closed under the update. ``include_garden_of_eden=True`` enumerates all
states instead; the Garden-of-Eden states are then transient and get probability zero.

Which recurrent class
---------------------
For ``0 < p < 1`` (a braking law: every ``0 < p_v < 1``) there is exactly one closed
class (every state can reach the compact jam at rest by braking), and it is taken. At
``p = 0`` and ``p = 1`` the dynamics is deterministic and every periodic orbit is a closed
class: the stationary state depends on the start. Then ``initial`` (a configuration string
or ``(positions, velocities)``) must be given; the class reached from it is taken, and the
stationary state is the time average over that orbit. Without ``initial``, or if only one
class exists, the rule is the same as for ``0 < p < 1``: a unique class is taken, several
give a ``ParameterError``.

Random-sequential update
------------------------
``update="random-sequential"`` solves the chain of one elementary update (a car chosen with
probability ``1/N``, R1-R4 applied to it alone; :func:`._chain.successors_random_sequential`).
A car ahead can move after the car behind it, so the predecessor condition of the parallel
update does not hold and all states are enumerated. The velocity of a car is the distance
of its last elementary update. The flow is per time step of ``N`` elementary updates:
``N`` times the mean distance of one elementary update, over ``L``. (Since
``sum_i v_i`` is stationary, this equals ``E[sum_i v_i] / L``, the flow the stored
velocities give; the tests check it.)

Any vmax
--------
After R2 a car's velocity is at most its gap, so once every car has moved no velocity
exceeds ``L - N``, and ``min(v + 1, vmax, d) = min(v + 1, d)`` for every ``vmax >= L - N``:
the chain of such a vmax is that of ``vmax = L - N + 1`` (one more, for the velocities
after acceleration that ordering R2341 observes), with the braking law cut to
``p_0..p_(L-N+1)`` (it is read at velocities the states hold). A start may hold faster
cars (until they move, under random-sequential update), so the cap rises to its fastest
car. The result keeps the vmax asked for; its velocity-resolved arrays have ``vmax + 1``
entries, as the simulator's, up to :data:`PADDED_VMAX`, and above that end at the cap
(``L - N + 1``): the entries beyond it are zero.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from math import comb

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from .._docstrings import fill_doc
from .._limits import check_memory
from .._pacing import LONG_RUN_SECONDS, _duration
from .._schemes import check_update
from ..lattice import check_configuration, gaps, parse_configuration
from ..params import ParameterError, Params, check_bool, check_int, check_ordering
from ._chain import closed_classes, successors, successors_random_sequential, transition_matrix
from ._result import ExactResult, observables
from ._space import (
    canonical,
    count_sequences,
    enumerate_necklaces,
    pack,
    row_keys,
    symbol_dtype,
)

__all__ = [
    "DEFAULT_MAX_STATES",
    "DEFAULT_MAX_TRANSITIONS",
    "PADDED_VMAX",
    "estimate_states",
    "exact_stationary",
]

#: Update schemes of the enumeration (the simulator's names).

#: Largest number of states (up to translation) enumerated unless the caller allows more.
DEFAULT_MAX_STATES = 1_000_000
#: Recurrent classes up to this size are solved by sparse LU, larger ones iteratively.
LU_LIMIT = 1500
#: Power iterations before a large class is handed to BiCGSTAB.
POWER_ITERATIONS = 5000
#: Largest number of (state, decision pattern) pairs one update may enumerate.
DEFAULT_MAX_TRANSITIONS = 20_000_000
#: Largest vmax whose result has ``vmax + 1`` velocity entries (padded with zeros above the
#: cap of the module docstring): the simulator's largest vmax, so the two compare field by
#: field. Above it the arrays end at the cap (a vmax of 10^9 needs no 10^9 zeros).
PADDED_VMAX = 2**16
#: Transitions enumerated and solved per second (measured on the loaded 2-core machine,
#: 2-4·10^5; the lower end): a run estimated to last longer than LONG_RUN_SECONDS says so.
TRANSITIONS_PER_SECOND = 2e5

_log = logging.getLogger("nasch.exact")


def chain_vmax(vmax: int, length: int, cars: int, start: int = 0) -> int:
    """Return the vmax of the chain that is exact for ``vmax`` (module docstring, "Any vmax").

    Parameters
    ----------
    vmax : int
        The maximum velocity asked for.
    length, cars : int
        Ring size ``L`` and number of cars ``N``.
    start : int
        The fastest car of a start configuration (0 without one).

    Returns
    -------
    int
        ``min(vmax, max(L - N + 1, start))``.
    """
    return min(vmax, max(length - cars + 1, start))


def _chain_params(params: Params, start: int = 0) -> Params:
    """``params`` with vmax capped by :func:`chain_vmax` and the braking law cut to it."""
    vmax = chain_vmax(params.vmax, params.length, params.cars, start)
    if vmax == params.vmax:
        return params
    p = params.braking[: vmax + 1] if params.velocity_dependent else params.p
    return Params(vmax=vmax, p=p, length=params.length, cars=params.cars)


def estimate_states(
    vmax: int, p: float, *, length: int, cars: int, include_garden_of_eden: bool = False
) -> tuple[int, int]:
    """Estimate the number of states and of transitions to enumerate, without allocating.

    The counts are those of the chain :func:`exact_stationary` enumerates: vmax capped at
    ``L - N + 1`` (module docstring, "Any vmax").

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or sequence of float
        Braking probability in [0, 1], or a braking law ``p_v`` (see :class:`Params`).
    length, cars : int
        Ring size ``L`` and number of cars ``N``.
    include_garden_of_eden : bool
        Count all states, not only those with a predecessor.

    Returns
    -------
    states : int
        States up to translation, ``ceil(sequences / N)`` (exact up to the few states of
        rotational symmetry, which make the true count slightly larger).
    transitions : int
        (state, random-decision pattern) pairs of one update, estimated the same way.

    Raises
    ------
    ParameterError
        Invalid parameters (see :class:`Params`) or a non-bool ``include_garden_of_eden``.
    """
    params = _chain_params(Params(vmax=vmax, p=p, length=length, cars=cars))
    n_cars = max(params.cars, 1)
    image = not check_bool("include_garden_of_eden", include_garden_of_eden)
    seq = count_sequences(params.length, params.cars, params.vmax, image=image)
    if params.p in (0.0, 1.0):
        trans = seq
    else:
        trans = count_sequences(params.length, params.cars, params.vmax, image=image, weight2=True)
    return -(-seq // n_cars), -(-trans // n_cars)


@fill_doc()
def exact_stationary(
    vmax: int,
    p: float | Sequence[float],
    *,
    length: int,
    cars: int,
    ordering: str = "R1234",
    initial: str | tuple[np.ndarray, np.ndarray] | None = None,
    include_garden_of_eden: bool = False,
    max_states: int = DEFAULT_MAX_STATES,
    max_transitions: int = DEFAULT_MAX_TRANSITIONS,
    return_distribution: bool = False,
    update: str = "parallel",
) -> ExactResult:
    """Compute the exact stationary state of a ring of ``length`` cells with ``cars`` cars.

    Parameters
    ----------
    {{vmax}}
    p : float or sequence of float
        Braking probability in [0, 1]; at 0 and 1 see ``initial``. Or a braking law, the
        ``vmax + 1`` probabilities ``p_v`` by the velocity before R1 (see :class:`Params`);
        a law with entries 0 or 1 may have several recurrent classes (cruise control at low
        density: free flow at vmax is absorbing), and then needs ``initial`` too.
    length, cars : int
        Ring size ``L`` and number of cars ``1 <= N <= L``.
    ordering : {"R1234", "R2341"}
        Observation time of the velocity distribution and of ``headway_by_velocity``.
    initial : str or (positions, velocities), optional
        Start configuration; selects the recurrent class when it is not unique (p = 0, 1).
    include_garden_of_eden : bool, default False
        Enumerate all states, not only those with a predecessor.
    max_states, max_transitions : int
        Limits checked on the estimated counts before anything is allocated.
    return_distribution : bool, default False
        Put the states (symbol rows) and their stationary probabilities into ``extra``
        (keys ``"rows"``, ``"pi"``; the probability of a necklace is that of its orbit), with
        ``"matrix"`` and ``"rows_vmax"``, the vmax of the chain (capped: module docstring)
        whose radix ``rows_vmax + 1`` the symbols have.
    update : {"parallel", "random-sequential"}
        The chain of one parallel update, or of one elementary random-sequential update
        (module docstring; ordering R1234 only, all states enumerated, the flow per time
        step of ``N`` elementary updates, ``"update"`` in ``extra`` and the JSON).

    Returns
    -------
    ExactResult
        The stationary averages of the recurrent class taken (see the module docstring).

    Raises
    ------
    ParameterError
        Bad parameters, a state space above the limits or the machine's memory (the message
        gives the estimate and the limit), or several recurrent classes and no ``initial``.

    References
    ----------
    Sec. 2 (rules R1-R4) and Sec. 3.2 (orderings) of the paper.

    Examples
    --------
    >>> r = exact_stationary(1, 0.5, length=6, cars=3)
    >>> round(r.flow, 12) == round(r.mean_velocity * 0.5, 12)
    True
    """
    start = time.perf_counter()
    params = Params(vmax=vmax, p=p, length=length, cars=cars)
    ordering = check_ordering(ordering)
    if params.cars == 0:
        raise ParameterError("cars must be an integer >= 1 for the exact enumeration, got 0")
    include_garden_of_eden = check_bool("include_garden_of_eden", include_garden_of_eden)
    sequential = check_update(update, ordering) == "random-sequential"
    return_distribution = check_bool("return_distribution", return_distribution)
    max_states = check_int("max_states", max_states, low=1)
    max_transitions = check_int("max_transitions", max_transitions, low=1)
    fastest = 0
    if initial is not None:
        _, start_vel = _initial_arrays(params, initial)  # a bad start is reported before any work
        fastest = int(start_vel.max(initial=0))
    # The chain actually enumerated: vmax capped where it no longer matters (module docstring).
    chain = _chain_params(params, fastest)
    dtype = symbol_dtype(chain.length, chain.cars, chain.vmax)
    # The state count first: it is cheap, and the pattern count is slow on huge rings.
    # Cheaper still, a lower bound: every composition of the gaps gives at least one state.
    # The predecessor condition holds for the parallel update only (module docstring).
    image = not include_garden_of_eden and not sequential
    per_car = max(params.cars, 1)
    m = params.length - params.cars
    compositions = comb(m + params.cars - 1, params.cars - 1)
    lower = compositions // per_car
    if lower > max_states:
        shown = str(lower) if lower < 10**30 else f"10^{int(math.log10(lower))}"
        raise ParameterError(
            f"state space too large: at least {shown} states up to translation for "
            f"vmax={params.vmax}, length={params.length}, cars={params.cars}; "
            f"the limit is max_states={max_states}"
        )
    n_states = -(-count_sequences(params.length, params.cars, chain.vmax, image=image) // per_car)
    if n_states > max_states:
        raise ParameterError(
            f"state space too large: about {n_states} states up to translation for "
            f"vmax={params.vmax}, length={params.length}, cars={params.cars}; "
            f"the limit is max_states={max_states}"
        )
    if sequential:
        n_trans = n_states * 2 * params.cars  # two outcomes per state and chosen car
    elif chain.p in (0.0, 1.0):
        n_trans = n_states
    else:
        weighted = count_sequences(
            params.length, params.cars, chain.vmax, image=image, weight2=True
        )
        n_trans = -(-weighted // per_car)
    if n_trans > max_transitions:
        raise ParameterError(
            f"state space too large: about {n_trans} transitions for vmax={params.vmax}, "
            f"length={params.length}, cars={params.cars}; "
            f"the limit is max_transitions={max_transitions}"
        )
    # Velocity entries of the result: vmax + 1 as the simulator's, or up to the cap.
    top = params.vmax if params.vmax <= PADDED_VMAX else min(params.vmax, m + 1)
    check_memory(
        f"the exact enumeration of vmax={params.vmax}, length={params.length}, "
        f"cars={params.cars} ({n_states} states, {n_trans} transitions)",
        _memory_estimate(n_states, n_trans, compositions, params, dtype.itemsize, top),
    )
    seconds = n_trans / TRANSITIONS_PER_SECOND
    if seconds > LONG_RUN_SECONDS:
        _log.warning(
            "long run: about %d states and %d transitions for vmax=%d, length=%d, cars=%d, "
            "about %s at %.3g transitions/s; length and cars change them",
            n_states, n_trans, params.vmax, params.length, params.cars, _duration(seconds),
            TRANSITIONS_PER_SECOND,
        )  # fmt: skip
    rows = enumerate_necklaces(chain.length, chain.cars, chain.vmax, image=image)
    matrix = transition_matrix(rows, chain.vmax, chain.p, update=update)
    labels, closed = closed_classes(matrix)
    taken = _choose_class(rows, matrix, labels, closed, params, chain, initial)
    members = np.flatnonzero(labels == taken)
    pi_class, residual = _stationary(matrix[members][:, members])
    pi = np.zeros(len(rows))
    pi[members] = pi_class
    residual = max(residual, float(np.max(np.abs(matrix.T @ pi - pi))))
    obs = observables(rows[members], pi_class, chain, ordering, top=top)
    extra: dict = {"closed_classes": len(closed)}
    if sequential:
        # Flow per time step of N elementary updates, from the moves themselves.
        src, _, prob, moved = successors_random_sequential(rows[members], chain.vmax, chain.p)
        per_update = float(np.sum(pi_class[src] * prob * moved))
        obs["flow"] = params.cars * per_update / params.length
        obs["mean_velocity"] = per_update
        extra["update"] = update
    if return_distribution:
        extra.update(rows=rows, pi=pi, matrix=matrix, rows_vmax=chain.vmax)
    return ExactResult(
        params=params,
        ordering=ordering,
        states=len(rows),
        recurrent_states=len(members),
        recurrent_configurations=int(_orbit_sizes(rows[members], params.length).sum()),
        residual=residual,
        seconds=time.perf_counter() - start,
        extra=extra,
        **obs,
    )


def _memory_estimate(
    n_states: int, n_trans: int, compositions: int, params: Params, itemsize: int, top: int
) -> float:
    """Peak bytes of :func:`exact_stationary`, from the counts (floats: no overflow).

    Per transition: the source, target and probability lists, their concatenation, the
    sparse matrix and the class's submatrix and transpose (80 bytes; 61 measured at 4·10^7
    transitions, vmax = 1, L = 20, N = 10: 2.8 GB in all, estimated 4.0 GB). Per state: its
    symbol row a few times (sorting, keys, orbits), the int64 gaps and velocities of the
    observables and their temporaries, and the occupation arrays of the cluster
    probabilities (a few bytes per cell). The compositions of the gaps (int64 rows, four
    arrays) and the velocity-by-headway arrays; the chunks of sequences (10^6) and of
    successors (5·10^5) are bounded by their sizes.
    """
    n_cars, length = float(params.cars), float(params.length)
    per_state = n_cars * (4.0 * itemsize + 64.0) + 8.0 * length
    sequences = min(1e6, n_cars * n_states)
    chunks = sequences * 8.0 * (3 * n_cars + 2) + min(5e5, n_trans) * 80.0 * n_cars
    return (
        80.0 * n_trans
        + per_state * n_states
        + 32.0 * n_cars * compositions
        + 64.0 * (top + 1.0) * (length - n_cars + 1.0)
        + chunks
    )


def _orbit_sizes(rows: np.ndarray, length: int) -> np.ndarray:
    """Count the configurations per necklace: ``L * k / N`` for a period of ``k`` cars."""
    n_cars = rows.shape[1]
    period = np.full(len(rows), n_cars)
    for k in range(n_cars - 1, 0, -1):
        if n_cars % k == 0:
            same = np.all(np.roll(rows, -k, axis=1) == rows, axis=1)
            period[same] = k
    return length * period // n_cars


def _choose_class(rows, matrix, labels, closed, params: Params, chain: Params, initial) -> int:
    """Return the label of the recurrent class to take (see the module docstring).

    ``params`` are the parameters asked for (the start is checked against them), ``chain``
    those of the enumerated chain (:func:`_chain_params`), whose symbols ``rows`` hold.
    """
    if initial is None:
        if len(closed) == 1:
            return int(closed[0])
        raise ParameterError(
            f"p={params.p}: the stationary state depends on the start "
            f"({len(closed)} recurrent classes); give an initial configuration "
            "(initial=..., --initial)"
        )
    pos, vel = _initial_arrays(params, initial)
    sym = _symbols(pos, vel, chain, rows.dtype)
    start = _initial_state(rows, sym)
    if start is None:
        # A Garden-of-Eden start lies outside the enumerated space (only the parallel
        # update enumerates a part of the states): take one update first.
        _, targets, prob = successors(sym[None, :], chain.vmax, chain.p)
        keys = row_keys(rows)
        starts = np.searchsorted(keys, row_keys(targets[prob > 0]))
    else:
        starts = np.array([start])
    reached = set()
    for s in starts:
        order = csgraph.breadth_first_order(
            matrix, int(s), directed=True, return_predecessors=False
        )
        reached.update(int(x) for x in np.intersect1d(labels[order], closed))
    if len(reached) != 1:
        raise ParameterError(
            f"p={params.p}: the start reaches {len(reached)} recurrent classes; "
            "the stationary state depends on the realisation"
        )
    return reached.pop()


def _initial_arrays(params: Params, initial) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(initial, str):
        pos, vel = parse_configuration(initial, vmax=params.vmax)
        if len(initial) != params.length:
            raise ParameterError(
                f"initial must have length={params.length} cells, got {len(initial)}"
            )
    elif isinstance(initial, tuple | list) and len(initial) == 2:
        pos, vel, _ = check_configuration(*initial, params.length, vmax=params.vmax)
    else:
        raise ParameterError(
            "initial must be a configuration string or a tuple (positions, velocities), "
            f"got {type(initial).__name__}"
        )
    if pos.size != params.cars:
        raise ParameterError(f"initial must have cars={params.cars} cars, got {pos.size}")
    return pos, vel


def _symbols(pos: np.ndarray, vel: np.ndarray, chain: Params, dtype: np.dtype) -> np.ndarray:
    """Return the symbol row of a configuration, in the chain's radix (``vel <= chain.vmax``)."""
    return pack(gaps(pos, chain.length), vel, chain.vmax, dtype)


def _initial_state(rows: np.ndarray, sym: np.ndarray) -> int | None:
    """Index of the necklace of the symbol row ``sym`` among ``rows``, or None if absent."""
    key = row_keys(canonical(sym[None, :]))
    keys = row_keys(rows)
    i = int(min(np.searchsorted(keys, key[0]), len(rows) - 1))
    return i if keys[i] == key[0] else None


def _stationary(matrix: sp.csr_matrix, *, tol: float = 1e-13) -> tuple[np.ndarray, float]:
    """Stationary vector of an irreducible stochastic matrix and its max-norm residual.

    Small classes: ``pi (T - I) = 0`` with one equation replaced by ``sum(pi) = 1``, by
    sparse LU plus one step of iterative refinement (single-threaded, so it stays fast on a
    busy machine, unlike a threaded dense solve). The LU fills in almost completely (the
    chain mixes in a few steps), so larger classes, which for ``0 < p < 1`` are aperiodic
    (the compact jam at rest stays put with probability ``p``), are solved by power
    iteration down to a summed residual of ``1e-15`` or until rounding stops it (far below
    ``tol``, so that the error, residual over the spectral gap, is small too), polished by
    BiCGSTAB on the regular system ``(I - T^T + 1 1^T / n) pi = 1 / n`` if that stalls
    (the rank-one term moves the zero eigenvalue of ``I - T^T`` to 1; ``sum(pi) = 1``
    follows).
    """
    n = matrix.shape[0]
    if n == 1:
        return np.ones(1), 0.0
    tt = matrix.T.tocsr()
    rhs = np.full(n, 1.0 / n)
    if n <= LU_LIMIT:
        a = (tt - sp.identity(n, format="csr")).tocsr()
        a = sp.vstack([a[: n - 1], sp.csr_matrix(np.ones((1, n)))]).tocsc()
        e = np.zeros(n)
        e[n - 1] = 1.0
        lu = spla.splu(a)
        pi = lu.solve(e)
        pi = pi + lu.solve(e - a @ pi)
    else:
        # Stop on the sum of the residuals, not its largest entry: with 10^5 states an
        # entry-wise 1e-16 still leaves 1e-13 in a sum such as the flow. Stop as well when
        # rounding stops the residual from falling.
        pi, best, stalled = rhs.copy(), np.inf, 0
        for _ in range(POWER_ITERATIONS):
            new = tt @ pi
            res1 = float(np.abs(new - pi).sum())
            pi = new
            if res1 <= 1e-15:
                break
            stalled = stalled + 1 if res1 >= best else 0
            best = min(best, res1)
            if stalled >= 50:
                break
        if np.max(np.abs(tt @ pi - pi)) > tol:
            op = spla.LinearOperator(
                (n, n), matvec=lambda x: x - tt @ x + x.sum() / n, dtype=np.float64
            )
            pi, _info = spla.bicgstab(op, rhs, x0=pi / pi.sum(), rtol=1e-15, atol=0.0)
    pi = np.clip(pi, 0.0, None)
    pi /= pi.sum()
    return pi, float(np.max(np.abs(tt @ pi - pi)))
