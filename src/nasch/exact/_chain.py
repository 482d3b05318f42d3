"""The Markov chain of one parallel update on necklaces: transition matrix, recurrent classes.

One update of rules R1-R4 from a state ``(d, v)`` observed after the move: every car computes
``u_i = min(v_i + 1, vmax, d_i)`` (R1, R2); a car with ``u_i > 0`` brakes by one with
probability ``p`` (R3), independently of the others; it then moves ``w_i`` cells (R4), and
gap ``i`` becomes ``d_i + w_{i+1} - w_i``. A car with ``u_i = 0`` cannot brake further, so
its decision is irrelevant and is not enumerated: a state with ``m`` non-zero gaps has
``2**m`` decision patterns (one if ``p`` is 0 or 1).

A braking law ``p_v`` (``p`` a tuple of ``vmax + 1`` probabilities) makes a car brake with
the probability of its velocity in the state, the velocity before R1: only the cars with
``u_i > 0`` and ``0 < p_v < 1`` have a decision to enumerate, those with ``p_v = 1`` always
brake, and each pattern has the product of its cars' probabilities.

The random-sequential update (:func:`successors_random_sequential`) is the chain of one
elementary update: car ``i`` is chosen with probability ``1/N`` and R1-R4 are applied to it
alone, ``w = u_i - brake``; gap ``i`` loses ``w``, gap ``i - 1`` gains it, ``v_i = w``.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ._space import canonical, decode, pack, row_keys

__all__ = ["closed_classes", "successors", "successors_random_sequential", "transition_matrix"]


def _brake_probability(v: np.ndarray, vmax: int, p: float | tuple[float, ...]) -> np.ndarray:
    """Return the braking probability of each car, by its velocity ``v`` before R1."""
    if not isinstance(p, tuple):
        return np.full(v.shape, float(p))  # no table of vmax + 1 entries: vmax may be huge
    return np.asarray(p, dtype=np.float64)[v]


def successors(
    rows: np.ndarray, vmax: int, p: float | tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return all one-step successors of the given states.

    Parameters
    ----------
    rows : ndarray, shape (n, N)
        Symbol rows (any rotation) of the states.
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or tuple of float
        Braking probability, or the braking law ``p_0..p_vmax`` (module docstring).

    Returns
    -------
    source : ndarray of int64, shape (k,)
        Row index of the state each successor comes from.
    target : ndarray, shape (k, N)
        Canonical symbol rows of the successors, of the type of ``rows``.
    prob : ndarray of float64, shape (k,)
        Probability of the decision pattern (patterns of zero probability are left out).
    """
    rows = np.asarray(rows)
    d, v = decode(rows, vmax)
    n_cars = d.shape[1]
    u = np.minimum(np.minimum(v + 1, vmax), d)
    q = _brake_probability(v, vmax, p)
    certain = (u > 0) & (q == 1.0)  # brakes for sure: no decision to enumerate
    active = (u > 0) & (q > 0.0) & (q < 1.0)
    m = active.sum(axis=1)
    sources, targets, probs = [], [], []
    for k in np.unique(m):
        sel = np.flatnonzero(m == k)
        patterns = np.array(list(itertools.product((False, True), repeat=k)), dtype=bool)
        patterns = patterns.reshape(2**k, k)
        # Column indices of the active cars of each selected state, shape (len(sel), k).
        act_idx = np.nonzero(active[sel])[1].reshape(len(sel), k)
        if isinstance(p, tuple):  # each car its own probability: one weight per state
            q_act = np.take_along_axis(q[sel], act_idx, axis=1)[:, None, :]
            weight = np.where(patterns[None], q_act, 1.0 - q_act).prod(axis=2).ravel()
        else:
            n_brake = patterns.sum(axis=1)
            weight = np.tile(p**n_brake * (1.0 - p) ** (k - n_brake), len(sel))
        brake = np.zeros((len(sel), len(patterns), n_cars), dtype=np.int64)
        brake[
            np.arange(len(sel))[:, None, None],
            np.arange(len(patterns))[None, :, None],
            act_idx[:, None, :],
        ] = patterns[None, :, :]
        brake |= certain[sel][:, None, :]
        w = u[sel][:, None, :] - brake
        new_d = d[sel][:, None, :] + np.roll(w, -1, axis=2) - w
        sym = pack(new_d, w, vmax, rows.dtype).reshape(-1, n_cars)
        sources.append(np.repeat(sel, len(patterns)))
        targets.append(canonical(sym))
        probs.append(weight)
    return (
        np.concatenate(sources),
        np.concatenate(targets),
        np.concatenate(probs),
    )


def successors_random_sequential(
    rows: np.ndarray, vmax: int, p: float | tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return all successors of one elementary random-sequential update (car ``i`` w.p. ``1/N``).

    Per state and car two outcomes (no brake, brake; one for p in {0, 1}), a car with
    ``u_i = 0`` giving the same twice.

    Parameters
    ----------
    rows : ndarray, shape (n, N)
        Symbol rows (any rotation) of the states.
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or tuple of float
        Braking probability, or the braking law ``p_0..p_vmax`` (module docstring).

    Returns
    -------
    source, target, prob : ndarray
        As :func:`successors` returns them; ``prob`` includes the chosen car's ``1/N``.
    moved : ndarray of int64, shape (k,)
        The cells the chosen car moves.
    """
    rows = np.asarray(rows)
    d, v = decode(rows, vmax)
    n_states, n_cars = d.shape
    u = np.minimum(np.minimum(v + 1, vmax), d)
    q = _brake_probability(v, vmax, p)  # (states, cars)
    outcomes = [False, True]
    if p in (0.0, 1.0):
        outcomes = [p == 1.0]
    sources, targets, probs, moved = [], [], [], []
    cars = np.arange(n_cars)
    for i in range(n_cars):
        for brake in outcomes:
            weight = q[:, i] if brake else 1.0 - q[:, i]
            # A law's p_v = 0 or 1 leaves an outcome impossible: no edge for the classes.
            keep = np.flatnonzero(weight > 0.0) if isinstance(p, tuple) else np.arange(n_states)
            w = np.maximum(u[keep, i] - int(brake), 0)
            new_d = d[keep]
            new_v = v[keep]
            new_d[:, i] -= w
            new_d[:, cars[i - 1]] += w  # the gap behind car i (itself for one car)
            new_v[:, i] = w
            sources.append(keep)
            targets.append(canonical(pack(new_d, new_v, vmax, rows.dtype)))
            probs.append(weight[keep] / n_cars)
            moved.append(w)
    return (
        np.concatenate(sources),
        np.concatenate(targets),
        np.concatenate(probs),
        np.concatenate(moved).astype(np.int64),
    )


def transition_matrix(
    states: np.ndarray,
    vmax: int,
    p: float,
    *,
    budget: int = 500_000,
    update: str = "parallel",
) -> sp.csr_matrix:
    """Return the row-stochastic sparse matrix ``T[i, j]`` = probability of state ``j`` after ``i``.

    Parameters
    ----------
    states : ndarray, shape (n, N)
        Sorted canonical rows closed under the update (every successor is among them).
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or tuple of float
        Braking probability, or the braking law ``p_0..p_vmax`` (module docstring).
    budget : int
        States are processed in chunks of at most about ``budget`` successors (``2**N`` per
        state at most), which bounds the temporary arrays.
    update : {"parallel", "random-sequential"}
        ``"random-sequential"``: the matrix of one elementary update
        (:func:`successors_random_sequential`).

    Returns
    -------
    scipy.sparse.csr_matrix
        ``T``, shape (n, n); the probabilities of patterns that lead to the same necklace are
        summed.

    Raises
    ------
    RuntimeError
        If a successor is missing from ``states`` (a programming error).
    """
    keys = row_keys(states)
    n = len(states)
    patterns = 1 if p in (0.0, 1.0) else 2 ** states.shape[1]
    if update == "random-sequential":
        patterns = 2 * states.shape[1]
    chunk = max(1, budget // patterns)
    src_all, dst_all, prob_all = [], [], []
    for start in range(0, n, chunk):
        if update == "random-sequential":
            src, tgt, prob, _ = successors_random_sequential(states[start : start + chunk], vmax, p)
        else:
            src, tgt, prob = successors(states[start : start + chunk], vmax, p)
        tkeys = row_keys(tgt)
        dst = np.searchsorted(keys, tkeys)
        dst = np.minimum(dst, n - 1)
        if not np.all(keys[dst] == tkeys):
            raise RuntimeError("a successor state is missing from the state space")
        src_all.append(src + start)
        dst_all.append(dst)
        prob_all.append(prob)
    # Duplicate (i, j) pairs (different patterns, same necklace) are summed by tocsr.
    return sp.coo_matrix(
        (np.concatenate(prob_all), (np.concatenate(src_all), np.concatenate(dst_all))),
        shape=(n, n),
    ).tocsr()


def closed_classes(matrix: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Return the strongly connected components that no transition leaves (recurrent classes).

    Parameters
    ----------
    matrix : scipy.sparse.csr_matrix
        The transition matrix (only its nonzero pattern matters).

    Returns
    -------
    labels : ndarray of int, shape (n_states,)
        Component label of every state.
    closed : ndarray of int
        Labels of the closed components, in increasing order.
    """
    n_comp, labels = csgraph.connected_components(matrix, directed=True, connection="strong")
    coo = matrix.tocoo()
    leaving = labels[coo.row] != labels[coo.col]
    has_exit = np.zeros(n_comp, dtype=bool)
    has_exit[labels[coo.row[leaving]]] = True
    return labels, np.flatnonzero(~has_exit)
