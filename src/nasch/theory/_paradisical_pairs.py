"""pMF on a forbidden set of car pairs.

This is the ``goe="n-step"`` variant of :func:`nasch.theory.paradisical_mean_field`.

Which states cannot recur
-------------------------
One-step pMF removes the states without a predecessor (:mod:`nasch.goe`). A state with a
predecessor can still be unreachable after two updates: its predecessors may all be
Garden-of-Eden states themselves. Iterating the predecessor search
(:func:`nasch.goe.has_predecessor` with ``steps=k``) on every window of up to 8 cells finds,
for ``0 < p < 1`` and k <= 4, pairs of cars as the new minimal forbidden patterns, and for
vmax = 3 one three-car pattern (below). After two updates a car of velocity ``v`` at ``d``
empty cells in front of a car of velocity ``a`` is excluded iff

    d < v    (no predecessor)    or    d < 2 v - a - 1    (no two-step predecessor)

(:func:`two_step_pairs`). Derivation: one step back the gap was ``g = d + a - v``, and the
front car had velocity ``u >= v - 1`` (R1 adds at most one, R3 removes at most one);
``u = max(v - 1, 0)`` is always a legal earlier velocity, and the smallest, so the earlier
state has a predecessor iff ``u <= g`` for every pair. For vmax = 1 nothing new appears
(pMF is exact there); for vmax = 2 the one new pattern is ``0..2``, and a third step
excludes nothing more; for vmax = 3 the third step adds ``0.....3`` and ``0.1....3`` and the
fourth nothing. ``goe="n-step"`` uses the pairs at which the iteration stops
(:func:`nasch.goe.recurrent_pairs`); a three-car pattern needs a longer memory than this
chain's and is not excluded.

The restricted measure
----------------------
The pattern now depends on the velocity of the car behind, so the transfer matrix runs over
``(a, s)``: the velocity of the last car and the empty cells since it, capped at ``D`` (the
longest forbidden gap plus one). A car of velocity ``v`` may follow ``(a, s)`` iff
``(a, s, v)`` is not forbidden; it moves the chain to ``(v, 0)`` with weight ``x_v``. The
headway in front of a car then depends on its velocity (from state ``(v, 0)``), and the one
MF step of pMF uses ``P(headway | v)``. The Perron root and vectors come from the small
matrix numerically; the unknowns are ``ln x_v``, the equations those of one-step pMF.
"""

from __future__ import annotations

import itertools

import numpy as np

from .._ordering import after_acceleration
from ..goe import forbidden_pairs, recurrent_pairs
from ..params import ParameterError
from ._densities import Walk, continuation, linear_extrapolation
from ._markov import geometric_tail
from ._result import TheoryResult
from ._solve import solve

__all__ = ["MAX_VMAX_NSTEP", "excluded_pairs", "pairs_pmf", "two_step_pairs"]

#: Largest vmax of the n-step variant: the iterated predecessor search holds
#: ``(vmax + 1)^(2 k + 2)`` pairs of k-step histories (vmax = 3 needs k = 4, ~10 s once).
MAX_VMAX_NSTEP = 3

#: As one-step pMF's walk (nasch.theory._paradisical.WALK).
WALK = Walk(max_depth=12, extrapolate=linear_extrapolation, interpolate=linear_extrapolation)


def excluded_pairs(vmax: int, goe: str) -> np.ndarray:
    """Return ``bad[a, d, v]``, the car pairs that the measure of ``goe`` excludes.

    ``bad[a, d, v]``: a car of velocity ``v`` at ``d`` empty cells in front of one of
    velocity ``a`` is excluded (``0 < p < 1``); from ``D`` empty cells on every car may follow.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    goe : {"one-step", "n-step"}
        ``"one-step"``: ``d < v`` (``D = vmax``); ``"n-step"``:
        :func:`nasch.goe.recurrent_pairs`, the predecessor search iterated until it excludes
        no further pair.

    Returns
    -------
    numpy.ndarray of bool
        ``bad``, shape ``(vmax + 1, D, vmax + 1)``.
    """
    if goe == "one-step":
        return forbidden_pairs(vmax, steps=1)[:, :vmax]
    return recurrent_pairs(vmax)[0]


def two_step_pairs(vmax: int) -> np.ndarray:
    """Return the closed form of the two-step set, ``d < v`` or ``d < 2 v - a - 1``.

    See the module docstring for its derivation; a reference for the tests.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.

    Returns
    -------
    numpy.ndarray of bool
        ``bad[a, d, v]`` as :func:`excluded_pairs` gives it, shape
        ``(vmax + 1, max(2 vmax - 1, vmax), vmax + 1)``.
    """
    top = max(2 * vmax - 1, vmax)
    a, d, v = np.meshgrid(*(np.arange(n) for n in (vmax + 1, top, vmax + 1)), indexing="ij")
    return (d < v) | (d < 2 * v - a - 1)


class _PairMeasure:
    """The measure on weights ``x`` (shape (vmax + 1,)) avoiding ``bad`` (:func:`excluded_pairs`).

    States ``(a, s)`` are indexed ``a * (D + 1) + s``.
    """

    def __init__(self, x: np.ndarray, bad: np.ndarray) -> None:
        vmax, top = x.size - 1, bad.shape[1]
        self.x, self.vmax, self.top = x, vmax, top
        nst = (vmax + 1) * (top + 1)
        allowed = np.ones((vmax + 1, top + 1, vmax + 1), dtype=bool)
        allowed[:, :top, :] = ~bad
        self.allowed = allowed
        m = np.zeros((nst, nst))
        for a in range(vmax + 1):
            for s in range(top + 1):
                row = a * (top + 1) + s
                m[row, a * (top + 1) + min(s + 1, top)] += 1.0
                m[row, np.arange(vmax + 1) * (top + 1)] += np.where(allowed[a, s], x, 0.0)
        self.matrix = m
        w, vr = np.linalg.eig(m)
        k = int(np.argmax(w.real))
        self.lam = float(w[k].real)
        r = np.abs(vr[:, k].real)
        wl, vl = np.linalg.eig(m.T)
        l_ = np.abs(vl[:, int(np.argmax(wl.real))].real)
        self.r = r / r.max()
        self.l = l_ / l_.max()
        self.norm = float(self.l @ self.r)
        self.r0 = self.r[np.arange(vmax + 1) * (top + 1)]  # r at (v, 0)
        reach = self.l.reshape(vmax + 1, top + 1)[:, :, None] * allowed
        self.c_v = x * self.r0 * reach.sum(axis=(0, 1)) / (self.lam * self.norm)

    def headway(self, v: int, k: int) -> float:
        """``P(headway = k | car of velocity v)``."""
        ok = self.allowed[v, min(k, self.top)]
        return float(np.sum(self.x * self.r0 * ok)) / (self.lam ** (k + 1) * self.r0[v])

    def headway_at_least(self, v: int, u: int) -> float:
        r = self.r[v * (self.top + 1) + min(u, self.top)]
        return float(r / (self.lam**u * self.r0[v]))

    def step(self, p: float) -> np.ndarray:
        """Velocity densities after one update with the headway laws ``P(k | v)``."""
        vmax = self.vmax
        new = np.zeros(vmax + 1)
        for v in range(vmax + 1):
            u = min(v + 1, vmax)
            limits = [(k, self.headway(v, k)) for k in range(u)]
            limits.append((u, self.headway_at_least(v, u)))
            for v2, prob in limits:
                if v2 == 0:
                    new[0] += self.c_v[v] * prob
                else:
                    new[v2] += self.c_v[v] * prob * (1.0 - p)
                    new[v2 - 1] += self.c_v[v] * prob * p
        return new

    def occupation3(self) -> dict[str, float]:
        """``P(n_j, n_(j+1), n_(j+2))`` by summing the chain over cell types."""
        m = self.matrix
        empty = np.zeros_like(m)
        nz = np.arange(m.shape[0])
        empty[nz, [self._after_empty(i) for i in nz]] = 1.0
        car = m - empty
        out = {}
        for occ in itertools.product((0, 1), repeat=3):
            vec = self.l.copy()
            for o in occ:
                vec = vec @ (car if o else empty)
            out["".join(map(str, occ))] = float(vec @ self.r) / (self.lam**3 * self.norm)
        return out

    def _after_empty(self, state: int) -> int:
        a, s = divmod(state, self.top + 1)
        return a * (self.top + 1) + min(s + 1, self.top)

    def jam_sizes(self) -> np.ndarray | None:
        """Return ``C_n``, the distribution of jam sizes.

        A jam (a run of cars) begins after an empty cell; its first car's velocity sets the
        chance of a second, every later car has velocity 0.
        """
        vmax, top = self.vmax, self.top
        lv = self.l.reshape(vmax + 1, top + 1)[:, 1:, None] * self.allowed[:, 1:, :]
        first = self.x * self.r0 * lv.sum(axis=(0, 1))  # after an empty cell, car v
        first /= first.sum()
        beta = self.x[0] * self.r0[0] / (self.lam * self.r0)  # next cell a car, after v
        alpha = self.x[0] / self.lam
        tail = geometric_tail(float(first @ beta) * (1.0 - alpha), alpha)
        if tail is None:
            return None
        return np.concatenate([[float(first @ (1.0 - beta))], tail])

    def headway_distribution(self, pi: np.ndarray) -> np.ndarray | None:
        """``P_n`` over all cars: the headway laws of each velocity, weighted by ``pi``."""
        vs = range(self.vmax + 1)
        gaps = [sum(pi[v] * self.headway(v, k) for v in vs) for k in range(self.top)]
        first = sum(pi[v] * self.headway(v, self.top) for v in vs)
        tail = geometric_tail(first, 1.0 / self.lam)
        return None if tail is None else np.concatenate([gaps, tail])


def _solve_pairs(vmax, p, c, ordering, y0, bad) -> tuple[TheoryResult, np.ndarray]:
    def measure(y: np.ndarray) -> _PairMeasure | None:
        if np.max(np.abs(y)) > 200.0:
            return None
        with np.errstate(all="ignore"):
            meas = _PairMeasure(np.exp(y), bad)
        return meas if np.isfinite(meas.lam) and meas.lam > 1.0 else None

    def residual(y: np.ndarray) -> np.ndarray:
        # As one-step pMF: ln(c_v' / c_v) keeps rare velocities near a jam resolved.
        out = np.full(vmax + 2, np.inf)
        meas = measure(y)
        if meas is None:
            return out
        with np.errstate(all="ignore"):
            res = np.concatenate([[meas.c_v.sum() / c - 1.0], np.log(meas.step(p) / meas.c_v)])
        return res if np.all(np.isfinite(res)) else out

    def jacobian(y: np.ndarray) -> np.ndarray:
        h = 1e-5
        cols = [(residual(y + h * e) - residual(y - h * e)) / (2 * h) for e in np.eye(y.size)]
        return np.array(cols).T

    # To 1e-14, as one-step pMF (nasch.theory._paradisical._solve).
    y, report = solve(residual, y0, jacobian=jacobian, polish_tol=1e-14, name="n-step pMF")
    meas = _PairMeasure(np.exp(y), bad)
    new = meas.step(p)
    pi = meas.c_v / meas.c_v.sum()
    stated = np.concatenate([[meas.c_v.sum() - c], new - meas.c_v])
    result = TheoryResult(
        method="pmf",
        vmax=vmax,
        p=p,
        density=c,
        flow=float(np.arange(vmax + 1) @ new),
        g=new / new.sum(),
        velocity_distribution=pi if ordering == "R1234" else after_acceleration(pi),
        ordering=ordering,
        residual=float(np.max(np.abs(stated))),
        iterations=report.iterations,
        headway_distribution=meas.headway_distribution(pi),
        cluster3_occupation=meas.occupation3(),
        jam_sizes=meas.jam_sizes(),
        extra={
            "c_v": meas.c_v,
            "weights": meas.x,
            "transfer_matrix": meas.matrix,
            "forbidden_pairs": bad,
        },
    )
    return result, y


def pairs_pmf(vmax, p, density, ordering, goe, *, limit, cold_guess):
    """Solve pMF on the forbidden pairs of ``goe`` (validated by the caller).

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``1 <= vmax <= MAX_VMAX_NSTEP``.
    p : float
        Braking probability, ``0 < p < 1`` (a constant; the pair tables are NaSch's).
    density : float or sequence of float
        Car density ``c`` in [0, 1]; a sequence gives one result per value, in the given
        order.
    ordering : {"R1234", "R2341"}
        Ordering of ``velocity_distribution`` (the theory itself lives in R1234).
    goe : {"one-step", "n-step"}
        The excluded set (see :func:`excluded_pairs`).
    limit : callable
        ``limit(c) -> result | None``, the closed form where there is one (``c = 0``,
        ``c = 1``).
    cold_guess : callable
        ``cold_guess(vmax, p, c)``: one-step pMF's starting point (``ln x_v``, then
        ``ln(lambda - 1)``, which is dropped).

    Returns
    -------
    TheoryResult or list of TheoryResult
        As :func:`nasch.theory.paradisical_mean_field`, with ``extra["forbidden_pairs"]``.

    Raises
    ------
    ParameterError
        If ``vmax > MAX_VMAX_NSTEP``, or a density is invalid.
    ConvergenceError
        If Newton does not converge at a density.
    """
    if vmax > MAX_VMAX_NSTEP:
        raise ParameterError(
            f"vmax must be <= {MAX_VMAX_NSTEP} for goe='{goe}' (the iterated predecessor "
            f"search grows as (vmax + 1)^(2 k + 2) for k steps), got {vmax}"
        )
    bad = excluded_pairs(vmax, goe)
    return continuation(
        density,
        lambda c, y0: _solve_pairs(vmax, p, c, ordering, y0, bad),
        lambda c: _solve_pairs(vmax, p, c, ordering, cold_guess(vmax, p, c)[:-1], bad),
        limit=limit,
        walk=WALK,
        key=("pmf on pairs", vmax, p, ordering, goe),  # not pMF's unknowns
    )
