"""Stationary vector of a level-homogeneous chain with a geometric tail (matrix-geometric).

A chain on levels ``k = 0, 1, 2, ...`` (each of ``m`` phases) that moves at most one level
per step, with the same blocks from every level ``k >= 1`` (``A0`` up, ``A1`` within,
``A2`` down) and its own blocks at level 0 (``B1`` within, ``B0`` up), is a
quasi-birth-death process. Where it is positive recurrent its stationary vector is
``pi_k = pi_1 R^(k-1)`` for ``k >= 1``, ``R`` the minimal solution of
``R = A0 + R A1 + R^2 A2`` (Latouche & Ramaswami, *Introduction to Matrix Analytic Methods
in Stochastic Modeling*, SIAM 1999, Ch. 6 and 8): the whole infinite tail in ``m x m``
matrices, whatever its length. Every operation is analytic in the blocks, so a complex
perturbation of them gives exact derivatives (complex-step differentiation).
"""

from __future__ import annotations

import numpy as np

from ._markov import stationary_vector

__all__ = ["QBDStationary", "qbd_stationary"]

#: Logarithmic reduction doubles the horizon per iteration: 64 reach 2^64 steps.
MAX_REDUCTIONS = 64


class QBDStationary:
    """Stationary vector of a quasi-birth-death chain, with its tail in closed form.

    It holds ``pi_0``, ``pi_1``, ``R`` and the tail sums ``S1 = pi_1 (I - R)^-1``,
    ``S2 = pi_1 (I - R)^-2`` (so ``sum_(k>=1) k pi_k = S2``).

    Parameters
    ----------
    pi0, pi1 : numpy.ndarray
        ``pi_0`` and ``pi_1``, the stationary vector at levels 0 and 1, shape (..., m).
    rate : numpy.ndarray
        ``R``, shape (..., m, m): ``pi_k = pi_1 R^(k-1)`` for ``k >= 1``.
    s1, s2 : numpy.ndarray
        The tail sums ``S1`` and ``S2``, shape (..., m).
    """

    def __init__(self, pi0, pi1, rate, s1, s2) -> None:
        self.pi0, self.pi1, self.rate, self.s1, self.s2 = pi0, pi1, rate, s1, s2

    def levels(self, tail: float) -> np.ndarray:
        """Return ``pi_0, pi_1, ...`` (real parts) as rows, to the first level of mass <= ``tail``.

        Parameters
        ----------
        tail : float
            The levels are generated until one has a total mass at or below ``tail``.

        Returns
        -------
        numpy.ndarray
            One row per level, shape (levels, m); the last row is the first level of mass
            ``<= tail``.
        """
        rows = [self.pi0.real, self.pi1.real]
        rate, row = self.rate.real, self.pi1.real
        while row.sum() > tail:
            row = row @ rate
            rows.append(row)
        return np.array(rows)


def _down(a0, a1, a2):
    """Return ``G``, the minimal solution of ``G = A2 + A1 G + A0 G^2``, by logarithmic reduction.

    ``G`` is the law of the first passage one level down.
    """
    eye = np.eye(a1.shape[-1])
    inv = np.linalg.inv(eye - a1)
    up, down = inv @ a0, inv @ a2
    g, t = down.copy(), up.copy()
    for _ in range(MAX_REDUCTIONS):
        u = up @ down + down @ up
        solve = np.linalg.inv(eye - u)
        up, down = solve @ (up @ up), solve @ (down @ down)
        g = g + t @ down
        t = t @ up
        # G's small entries (a car in free flow falling to a low velocity, ~1e-8) converge
        # with the rest in absolute terms: stop when T, their last update, is far below.
        if np.max(np.abs(t.real)) < 1e-40:
            break
    # A positive recurrent chain returns to the level below for sure: G is stochastic. Near
    # null recurrence (free flow at low density and small p: a drift of ~1e-2 levels a step)
    # the reduction's round-off sits in the row sums (~1e-11 at c = 0.002, vmax = 5,
    # p = 0.01), amplified ~1e3 in the mean headway; dividing by them removes it, and the
    # division is analytic, so complex steps still differentiate exactly.
    return g / g.sum(axis=-1, keepdims=True)


def _descends(a0, a1, a2) -> bool:
    """Test positive recurrence by Neuts' drift condition.

    The chain is positive recurrent when the mean level change is negative under the
    stationary phase law of ``A0 + A1 + A2``.
    """
    a = (a0 + a1 + a2).real
    try:
        phase = stationary_vector(a)
    except np.linalg.LinAlgError:
        return False
    return bool(phase @ a0.real.sum(axis=1) < phase @ a2.real.sum(axis=1))


def _vm(v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Multiply row vectors by matrices over the leading (batch) axes."""
    return (v[..., None, :] @ a)[..., 0, :]


def qbd_stationary(b1, b0, a2, a1, a0, *, check: bool = True) -> QBDStationary | None:
    """Return the stationary vector of the chain ``[[B1, B0], [A2, A1, A0], [A2, A1, A0], ...]``.

    Parameters
    ----------
    b1, b0, a2, a1, a0 : ndarray, shape (..., m, m)
        Row-substochastic blocks: level 0 to 0 and to 1; level k >= 1 to k - 1, k, k + 1.
        Real, or complex for complex-step derivatives; leading axes are a batch (one chain
        each, solved together).
    check : bool
        Test the drift condition first (unbatched blocks only); off for the complex
        perturbations of a chain already tested.

    Returns
    -------
    QBDStationary or None
        ``None`` where the chain is not positive recurrent (or a solve is singular).
    """
    if check and not _descends(a0, a1, a2):
        return None
    m = a1.shape[-1]
    eye = np.eye(m)
    try:
        g = _down(a0, a1, a2)
        rate = a0 @ np.linalg.inv(eye - a1 - a0 @ g)
        tail = np.linalg.inv(eye - rate)
        # x [[B1 - I, B0], [A2, A1 + R A2 - I]] = 0 with the first equation replaced by
        # x_0 = 1, normalised after the solve: a row of ones would spread the round-off of
        # the large entries over the small ones (a car at headway 0 in free flow, ~1e-8).
        top = np.concatenate([b1 - eye, b0], axis=-1)
        bottom = np.concatenate([a2, a1 + rate @ a2 - eye], axis=-1)
        system = np.swapaxes(np.concatenate([top, bottom], axis=-2), -1, -2).copy()
        system[..., 0, :] = 0.0
        system[..., 0, 0] = 1.0
        rhs = np.zeros((*system.shape[:-1], 1))
        rhs[..., 0, 0] = 1.0
        x = np.linalg.solve(system, rhs)[..., 0]
    except np.linalg.LinAlgError:
        return None
    x = x / (x[..., :m].sum(axis=-1) + (x[..., m:] * tail.sum(axis=-1)).sum(axis=-1))[..., None]
    pi0, pi1 = x[..., :m], x[..., m:]
    s1 = _vm(pi1, tail)
    return QBDStationary(pi0, pi1, rate, s1, _vm(s1, tail))
