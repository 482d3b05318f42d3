"""Observables of the n-cluster measure: marginals, moves, gaps and jams (Sec. 3.2, 4.4).

The n-cluster approximation defines a translation-invariant measure on the whole line: an
order-(n-1) Markov chain whose transition from the (n-1) cells ``o`` to the next cell ``t`` is
the conditional probability ``P(o t) / M(o)`` (Eq. condprob2). Every quantity below is a
marginal or a pattern probability of that chain, so they are also defined where ``n`` is
smaller than the pattern (the factorised measure).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse

from .._results import CLUSTER3_KEYS

__all__ = ["ClusterMeasure"]

#: A tail (gap or jam longer than the returned ones) below this is cut off.
TAIL = 1e-16
#: Hard cap on the length of the returned gap and jam distributions.
MAX_LENGTH = 100_000


class ClusterMeasure:
    """The Markov measure of the cluster probabilities ``full`` (shape (S**n,)).

    Parameters
    ----------
    full : numpy.ndarray
        The n-cluster probabilities ``P(o t)``, shape ``(S**n,)``, the first cell most
        significant.
    n : int
        The cluster size.
    s : int
        The number of cell states ``S``.
    """

    def __init__(self, full: np.ndarray, n: int, s: int) -> None:
        self.n, self.s = n, s
        self.m1 = s ** (n - 1)
        self.full = full
        self.marginal = full.reshape(self.m1, s).sum(axis=1)  # M(o), o = first n-1 cells
        with np.errstate(divide="ignore", invalid="ignore"):
            cond = full.reshape(self.m1, s) / self.marginal[:, None]
        self.cond = np.where(self.marginal[:, None] > 0, cond, 0.0)  # P(t | o)

    def window(self, length: int) -> np.ndarray:
        """Return the distribution of ``length`` consecutive cells.

        Parameters
        ----------
        length : int
            The number of consecutive cells, ``>= 1``.

        Returns
        -------
        numpy.ndarray
            The joint probabilities of the cells' states, shape ``(S,) * length``.
        """
        s, n = self.s, self.n
        if length <= n:
            return self.full.reshape(s**length, -1).sum(axis=1).reshape((s,) * length)
        q = self.full.reshape(-1, self.m1)  # (prefix, last n-1 cells)
        for _ in range(length - n):
            q = (q[:, :, None] * self.cond[None, :, :]).reshape(-1, self.m1)
        return q.reshape((s,) * length)

    def _extend(self, u: np.ndarray, allowed: np.ndarray) -> np.ndarray:
        """Append one cell with a state in ``allowed``; ``u`` is over the last n-1 cells."""
        joint = u[:, None] * self.cond * allowed[None, :]  # index o * S + t
        return joint.reshape(self.s, self.m1).sum(axis=0)  # keep the last n-1 cells

    def _run(self, first: np.ndarray, repeat: np.ndarray, final: np.ndarray) -> np.ndarray:
        """Return ``Prob(prefix, repeat^k, final) / Prob(prefix)`` for k = 0, 1, ....

        ``first`` is the chain state after the prefix. Stops once ``Prob(prefix, repeat^k)`` is
        below TAIL.
        """
        s, m1 = self.s, self.m1
        # One appended cell in ``repeat`` is a linear map of the chain state (sparse, m1 x m1);
        # the probability to end with a cell in ``final`` is a dot product.
        o, t = np.nonzero(self.cond * repeat[None, :])
        step = scipy.sparse.csr_matrix((self.cond[o, t], ((o * s + t) % m1, o)), shape=(m1, m1))
        end = (self.cond * final[None, :]).sum(axis=1)
        norm = first.sum()
        out = []
        u = first / norm
        while len(out) < MAX_LENGTH and u.sum() >= TAIL:
            out.append(float(end @ u))
            u = step @ u
        return np.array(out)

    def headway_distribution(self) -> np.ndarray | None:
        """Return ``P_k``, the probability that a car has ``k`` empty cells in front.

        Returns
        -------
        numpy.ndarray or None
            ``P_k`` for k = 0, 1, ... at index k, cut where the tail falls below :data:`TAIL`
            (at most :data:`MAX_LENGTH` entries); None if the measure holds no car.
        """
        car = np.arange(self.s) > 0
        start = self._extend(self.marginal, car)
        if start.sum() <= 0:
            return None
        return self._run(start, ~car, car)

    def jam_sizes(self) -> np.ndarray | None:
        """Return ``C_k``, the distribution of the lengths of compact jams.

        A compact jam (k consecutive occupied cells between empty ones) has length k; the
        distribution is normalised by the number of jams P(0, car).

        Returns
        -------
        numpy.ndarray or None
            ``C_k``, k = 1, 2, ... at index k - 1, cut where the tail falls below :data:`TAIL`
            (at most :data:`MAX_LENGTH` entries); None if no empty cell is followed by a car.
        """
        car = np.arange(self.s) > 0
        start = self._extend(self._extend(self.marginal, ~car), car)
        if start.sum() <= 0:
            return None
        return self._run(start, car, ~car)

    def occupation3(self) -> dict[str, float]:
        """Return ``P(n_j, n_{j+1}, n_{j+2})`` with velocities summed out (Fig. 10).

        Returns
        -------
        dict of str to float
            The occupation probabilities of three consecutive cells, keys "000".."111".
        """
        w = self.window(3)
        occ = np.zeros((2, 2, 2))
        for idx in np.ndindex(w.shape):
            occ[tuple(int(t > 0) for t in idx)] += w[idx]
        return {k: float(occ[tuple(int(b) for b in k)]) for k in CLUSTER3_KEYS}

    def moves(self, vmax: int, p: float | np.ndarray, ordering: str) -> np.ndarray:
        """Return the joint probability that a cell holds a car that moves alpha cells next step.

        A car's move depends on its state and on the cells up to ``vmax`` ahead (R1-R3), so it
        is a function of the (vmax + 1)-cell marginal.

        Parameters
        ----------
        vmax : int
            Maximum velocity, ``>= 1``.
        p : float or numpy.ndarray
            A number or the braking probability by cell state (shape (S,), as
            :func:`nasch.theory._windows.state_law` gives it).
        ordering : {"R2341", "R1234"}
            The observation ordering of the cell states. Both encodings give a car in state
            ``s > 0`` the velocity ``min(s, vmax)`` after R1, so it does not change the result.

        Returns
        -------
        numpy.ndarray
            The probability by move alpha = 0..vmax, shape (vmax + 1,); sums to the density.
        """
        w = self.window(vmax + 1).reshape(self.s, -1)
        rest = np.array(np.unravel_index(np.arange(w.shape[1]), (self.s,) * vmax)).T
        # Leading empty cells ahead of the car, at most vmax.
        blocked = np.hstack([rest > 0, np.ones((rest.shape[0], 1), bool)])
        gap = np.argmax(blocked, axis=1)
        out = np.zeros(vmax + 1)
        for state in range(1, self.s):
            v1 = min(state, vmax)  # R1 (R2341 states are already accelerated)
            v2 = np.minimum(gap, v1)  # R2
            prob = w[state]
            brake = p if np.ndim(p) == 0 else float(p[state])
            np.add.at(out, v2, (1.0 - brake) * prob)  # R3: no braking
            np.add.at(out, np.maximum(v2 - 1, 0), brake * prob)  # R3: braking
        return out
