"""The n-cluster stationary equations at one (n, vmax, ordering, p): map, Jacobian, constraints.

``p`` is a number or a braking law (a tuple ``p_v``), which enters through ``W`` alone.

Unknowns are the probabilities ``P(s)`` of the reachable n-cluster states ``s``. The window
probability is the n-cluster factorisation of the paper (Eqs. condprob1, condprob2)::

    P(w) = P(c_vmax) * prod_{k < vmax} P(c_k) / M_L(w[k+1 : k+n])
                     * prod_{k > vmax} P(c_k) / M_R(w[k : k+n-1])

with ``c_k = w[k : k+n]`` the n-clusters of the window, ``M_L(o) = sum_t P(t o)`` and
``M_R(o) = sum_t P(o t)``. One step is ``F(P) = W @ P(w)`` (Eq. master_struct).

Linear constraints: Kolmogorov consistency ``M_L = M_R`` (a flow conservation on the de
Bruijn graph of (n-1)-strings: one redundant row per connected component), normalisation and
the density of the first cell. For a consistent, normalised ``P`` the window measure is a
genuine translation-invariant (order n-1 Markov) measure, so ``F(P)`` is again consistent,
normalised and of the same density: ``F(P) - P`` lies in the null space of the constraints and
Newton can run on the bordered system of :func:`nasch.theory._solve.solve`.

States that no window can produce (Garden-of-Eden clusters), and, iteratively, states that only
windows containing such clusters produce, have probability 0 in every stationary state; they
are removed from the unknowns and the windows containing them from ``W``.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

from ..params import Braking
from ._windows import n_states, state_law, transition_matrix

__all__ = ["ClusterSystem", "cluster_system"]


def _digits_index(w: np.ndarray, s: int, length: int, start: int, width: int) -> np.ndarray:
    """Index of the sub-string ``w[start : start + width]`` of windows of ``length`` cells."""
    return (w // s ** (length - start - width)) % s**width


def _safe_inverse(m: np.ndarray) -> np.ndarray:
    # An overlap with zero marginal only occurs in windows whose probability is zero anyway.
    out = np.zeros_like(m)
    np.divide(1.0, m, out=out, where=m != 0)
    return out


class ClusterSystem:
    """Reduced n-cluster equations; see the module docstring.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states (see :mod:`nasch.theory._windows`).
    p : float or tuple of float
        Braking probability, or a braking law ``p_v`` (it enters through ``W`` alone).

    Attributes
    ----------
    states : ndarray of int, shape (m,)
        Full indices (base ``S`` digits, cell 0 most significant) of the unknowns.
    a_matrix : scipy.sparse.csr_matrix
        ``A`` of the linear constraints ``A P = b``; :meth:`rhs` gives ``b(density)``.
    """

    def __init__(self, n: int, vmax: int, ordering: str, p: Braking) -> None:
        self.n, self.vmax, self.ordering, self.p = n, vmax, ordering, p
        s = self.s = n_states(vmax, ordering)
        # Braking probability by cell state: what the measure's moves and the limits read.
        self.brake = p if not isinstance(p, tuple) else state_law(p, vmax, ordering, "")
        self.length = n + 2 * vmax
        self.m1 = s ** (n - 1)
        self.w_full = transition_matrix(n, vmax, ordering, p)
        self._levels = self._prune()
        keep = self._levels[-1]
        self.states = np.flatnonzero(self._reach)
        full_to_red = np.full(s**n, -1, np.int64)
        full_to_red[self.states] = np.arange(self.states.size)
        self.w = self.w_full[self.states][:, keep].tocsr()
        k_all = 2 * vmax + 1
        self.clusters = np.stack(
            [full_to_red[_digits_index(keep, s, self.length, k, n)] for k in range(k_all)], 1
        )
        self.left = np.stack(
            [_digits_index(keep, s, self.length, k + 1, n - 1) for k in range(vmax)], 1
        ).reshape(keep.size, vmax)
        self.right = np.stack(
            [_digits_index(keep, s, self.length, k, n - 1) for k in range(vmax + 1, k_all)], 1
        ).reshape(keep.size, vmax)
        m = self.states.size
        cols = np.arange(m)
        # B_L[o, s] = 1 if s = (t, o); B_R[o, s] = 1 if s = (o, t): M_L = B_L P, M_R = B_R P.
        self.b_left = scipy.sparse.csr_matrix(
            (np.ones(m), (self.states % self.m1, cols)), shape=(self.m1, m)
        )
        self.b_right = scipy.sparse.csr_matrix(
            (np.ones(m), (self.states // s, cols)), shape=(self.m1, m)
        )
        self.occupied = (self.states // self.m1 > 0).astype(float)
        self.a_matrix = self._constraint_matrix()

    # -- structure ---------------------------------------------------------------------------
    def _window_ok(self, reach: np.ndarray, windows: np.ndarray) -> np.ndarray:
        ok = np.ones(windows.size, bool)
        for k in range(2 * self.vmax + 1):
            ok &= reach[_digits_index(windows, self.s, self.length, k, self.n)]
        return ok

    def _prune(self) -> list[np.ndarray]:
        """Window sets of the successive pruning levels, the last one self-consistent."""
        reach = self.w_full.getnnz(axis=1) > 0
        windows = np.arange(self.w_full.shape[1], dtype=np.int64)
        levels = [windows]
        while True:
            windows = windows[self._window_ok(reach, windows)]
            sub = self.w_full[:, windows]
            new_reach = sub.getnnz(axis=1) > 0
            levels.append(windows)
            if np.array_equal(new_reach, reach):
                break
            reach = new_reach
        self._reach = reach
        return levels

    def _constraint_matrix(self) -> scipy.sparse.csr_matrix:
        cons = (self.b_left - self.b_right).tocsr()
        # Edge s joins node s[:-1] to node s[1:]; one row per component is redundant.
        graph = scipy.sparse.csr_matrix(
            (np.ones(self.states.size), (self.states // self.s, self.states % self.m1)),
            shape=(self.m1, self.m1),
        )
        _, label = scipy.sparse.csgraph.connected_components(graph, connection="weak")
        used = np.zeros(self.m1, bool)
        used[self.states // self.s] = True
        used[self.states % self.m1] = True
        used_idx = np.flatnonzero(used)
        _, first = np.unique(label[used_idx], return_index=True)
        keep = used.copy()  # nodes without edges give empty rows
        keep[used_idx[first]] = False
        rows = cons[np.flatnonzero(keep)]
        return scipy.sparse.vstack(
            [rows, np.ones((1, self.states.size)), self.occupied[None, :]]
        ).tocsr()

    def rhs(self, density: float) -> np.ndarray:
        """Return ``b`` of the constraints ``A P = b`` at ``density``.

        Parameters
        ----------
        density : float
            Car density in [0, 1].

        Returns
        -------
        numpy.ndarray
            Zero for the consistency rows, then 1 (normalisation) and ``density``.
        """
        b = np.zeros(self.a_matrix.shape[0])
        b[-2], b[-1] = 1.0, density
        return b

    # -- the map and its Jacobian -------------------------------------------------------------
    def marginals(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the marginals ``M_L`` and ``M_R`` of the cluster probabilities.

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities of the reduced states, shape (m,).

        Returns
        -------
        tuple of numpy.ndarray
            ``M_L`` and ``M_R``, each shape (S**(n-1),).
        """
        return self.b_left @ x, self.b_right @ x

    def _factors(self, x: np.ndarray):
        m_left, m_right = self.marginals(x)
        inv = np.prod(_safe_inverse(m_left[self.left]), axis=1) * np.prod(
            _safe_inverse(m_right[self.right]), axis=1
        )
        return x[self.clusters], inv

    def window_probabilities(self, x: np.ndarray) -> np.ndarray:
        """Return the factorised probability of every kept window.

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities of the reduced states, shape (m,).

        Returns
        -------
        numpy.ndarray
            ``P(w)`` of the module docstring, shape (windows,).
        """
        fac, inv = self._factors(x)
        return np.prod(fac, axis=1) * inv

    def step(self, x: np.ndarray) -> np.ndarray:
        """Take one time step of the cluster probabilities, ``F(P)``.

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities ``P`` of the reduced states, shape (m,).

        Returns
        -------
        numpy.ndarray
            ``F(P) = W @ P(w)``, shape (m,).
        """
        return self.w @ self.window_probabilities(x)

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Return the residual ``F(P) - P`` of the stationary equations.

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities ``P`` of the reduced states, shape (m,).

        Returns
        -------
        numpy.ndarray
            ``F(P) - P``, shape (m,).
        """
        return self.step(x) - x

    def jacobian(self, x: np.ndarray):
        """Return the Jacobian ``dF/dP - I`` of the residual.

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities ``P`` of the reduced states, shape (m,).

        Returns
        -------
        numpy.ndarray or scipy.sparse.csr_matrix
            ``dF/dP - I``, shape (m, m): dense for small systems, else scipy sparse (CSR).
        """
        fac, inv = self._factors(x)
        nw, k_all = fac.shape
        # Products of all factors but one, without dividing by possibly zero P(s).
        ones = np.ones((nw, 1))
        pre = np.hstack([ones, np.cumprod(fac, axis=1)[:, :-1]])  # prod fac[:, :k]
        suf = np.hstack([np.cumprod(fac[:, ::-1], axis=1)[:, ::-1][:, 1:], ones])  # fac[:, k+1:]
        others = pre * suf * inv[:, None]
        pw = np.prod(fac, axis=1) * inv
        rows = np.repeat(np.arange(nw), k_all)
        m = self.states.size
        d_c = scipy.sparse.csr_matrix((others.ravel(), (rows, self.clusters.ravel())), (nw, m))
        jac = self.w @ d_c
        # The denominators: d(1/M(o))/dP(s) = -1/M(o)^2 for every s extending o.
        m_left, m_right = self.marginals(x)
        for over, marg, b in (
            (self.left, m_left, self.b_left),
            (self.right, m_right, self.b_right),
        ):
            vals = pw[:, None] * _safe_inverse(marg[over])
            rows = np.repeat(np.arange(nw), over.shape[1])
            d_o = scipy.sparse.csr_matrix((vals.ravel(), (rows, over.ravel())), (nw, self.m1))
            jac = jac - (self.w @ d_o) @ b
        jac = jac - scipy.sparse.identity(m, format="csr")
        return jac.toarray() if m <= 1500 else jac.tocsr()

    # -- starting points ----------------------------------------------------------------------
    def cold_start(self, density: float) -> np.ndarray:
        """Return the pruning-depth-fold image of the product measure: feasible and positive.

        The product measure (cars of uniformly random velocity) is consistent and has the right
        density; each exact step keeps that, and after as many steps as there are pruning
        levels it lives on the reduced states only.

        Parameters
        ----------
        density : float
            Car density in [0, 1].

        Returns
        -------
        numpy.ndarray
            A starting point for Newton on the reduced states, shape (m,).
        """
        s, length = self.s, self.length
        pi = np.full(s, density / (s - 1))
        pi[0] = 1.0 - density
        windows = self._levels[0]
        pw = np.ones(windows.size)
        for i in range(length):
            pw *= pi[_digits_index(windows, s, length, i, 1)]
        full = self.w_full @ pw
        for windows in self._levels[1:]:
            full = self._full_step(full, windows)
        return full[self.states]

    def _full_step(self, full: np.ndarray, windows: np.ndarray) -> np.ndarray:
        s, n, length = self.s, self.n, self.length
        m_left = full.reshape(s, self.m1).sum(axis=0)
        m_right = full.reshape(self.m1, s).sum(axis=1)
        pw = full[_digits_index(windows, s, length, self.vmax, n)].copy()
        for k in range(self.vmax):
            pw *= full[_digits_index(windows, s, length, k, n)]
            pw *= _safe_inverse(m_left[_digits_index(windows, s, length, k + 1, n - 1)])
        for k in range(self.vmax + 1, 2 * self.vmax + 1):
            pw *= full[_digits_index(windows, s, length, k, n)]
            pw *= _safe_inverse(m_right[_digits_index(windows, s, length, k, n - 1)])
        return self.w_full[:, windows] @ pw

    def full_probabilities(self, x: np.ndarray) -> np.ndarray:
        """Return ``P`` on all ``S**n`` cluster states (zeros for the removed ones).

        Parameters
        ----------
        x : numpy.ndarray
            The probabilities of the reduced states, shape (m,).

        Returns
        -------
        numpy.ndarray
            The probabilities of all cluster states, shape (S**n,).
        """
        full = np.zeros(self.s**self.n)
        full[self.states] = x
        return full


@functools.lru_cache(maxsize=16)
def cluster_system(n: int, vmax: int, ordering: str, p: Braking) -> ClusterSystem:
    """Return the (cached) :class:`ClusterSystem`; building it costs more than one density point.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.
    p : float or tuple of float
        Braking probability, or a braking law ``p_v``.

    Returns
    -------
    ClusterSystem
        The equations at ``(n, vmax, ordering, p)``, shared by the calls with the same key.
    """
    return ClusterSystem(n, vmax, ordering, p)
