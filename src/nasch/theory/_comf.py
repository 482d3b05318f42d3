"""Car-oriented mean-field theory, COMF (Sec. 3.3 of the paper), for any ``vmax``.

Derivation for general vmax
---------------------------
Observe the system after acceleration (R2-R3-R4-R1). The state of a car is its headway
``n >= 0`` and velocity ``v in 1..vmax``; ``P_n(v)`` is their joint probability. In one step
the car brakes to ``min(v, n)`` (R2), then to ``beta = max(min(v, n) - 1, 0)`` with
probability ``p`` (R3), and moves ``beta`` cells (R4); its next velocity is
``min(beta + 1, vmax)`` (R1). COMF's one approximation: the car ahead moves ``alpha`` cells
with probability ``g_alpha``, independently of the headway behind it, so the new headway is
``n - beta + alpha``. The master equation is therefore

    P_n'(v') = sum_{n, v, alpha, beta} P_n(v) g_alpha W(beta | v, n)
               [n' = n - beta + alpha] [v' = min(beta + 1, vmax)],

with ``g_alpha = sum_{n,v} P_n(v) W(alpha | v, n)`` (self-consistency) and the sum rules
(COMFnorm) ``sum P = 1`` and (COMFdensity) ``sum (n + 1) P = 1/c``. For vmax = 1 this is
Eq. (comfv1); for vmax = 2 the two coupled systems for ``P_n(1)``, ``P_n(2)``.

Solving it: for fixed ``g`` the equation is a linear Markov chain on ``(n, v)``, truncated at
``n <= n_max`` (headways above are mapped to ``n_max``; ``n_max`` is doubled until the
stationary mass in the top ``vmax`` headways is below 1e-16). Stationarity conserves the mean
headway, which makes ``sum_alpha alpha G_alpha = sum_alpha alpha g_alpha`` automatic, so the
unknowns ``g_1..g_vmax`` are fixed by the ``vmax`` self-consistency equations together with
the density. The shared Newton solver works on the logits ``ln(g_alpha / g_0)`` (so ``g``
stays a distribution) with the equations in the form ``G_alpha / g_alpha - 1`` and
``c(g)/c - 1`` (well scaled near a jam, where ``g_vmax`` is tiny, and near free flow, where
the mean headway diverges), and an analytic Jacobian (one sparse LU per step, reused for the
derivative of the stationary vector). The reported ``residual`` is the max-norm of the
equations as stated above. Each density continues from the previous one in hops of at most
a factor 1.5, halved where Newton fails (:func:`._densities.continuation`). The chains do
not depend on the density and are built once per call and ``n_max``.

At ``p = 0`` and ``p = 1`` the gap chain has no unique stationary state (at p=0 any headways
``>= vmax`` are frozen, at p=1 stopped cars never restart), so COMF needs ``0 < p < 1``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .._docstrings import fill_doc
from .._limits import check_memory
from .._results import CLUSTER3_KEYS
from ..params import ParameterError, check_density, check_int, check_ordering, check_p, check_vmax
from ._densities import Walk, check_densities, continuation
from ._markov import geometric_tail, stationary_vector
from ._mean_field import mean_field
from ._result import TheoryResult
from ._solve import check_tolerance, solve

__all__ = ["comf", "comf_finite"]


class _Chain:
    """The (n, v) chain for fixed (vmax, p, n_max); the matrices split by ``alpha``."""

    def __init__(self, vmax: int, p: float, n_max: int) -> None:
        self.vmax, self.n_max = vmax, n_max
        size = (n_max + 1) * vmax
        n = np.repeat(np.arange(n_max + 1), vmax)
        v = np.tile(np.arange(1, vmax + 1), n_max + 1)
        self.gap_plus_one = n + 1.0
        # W(beta | state) for the car itself: R2 gives min(v, n), R3 lowers it w.p. p.
        v2 = np.minimum(v, n)
        stand = np.nonzero(v2 == 0)[0]
        go = np.nonzero(v2 > 0)[0]
        src = np.concatenate([stand, go, go])
        beta = np.concatenate([np.zeros(stand.size, int), v2[go], v2[go] - 1])
        weight = np.concatenate(
            [np.ones(stand.size), np.full(go.size, 1.0 - p), np.full(go.size, p)]
        )
        keep = weight > 0.0
        src, beta, weight = src[keep], beta[keep], weight[keep]
        self.moves = np.zeros((size, vmax + 1))
        np.add.at(self.moves, (src, beta), weight)
        v_next = np.minimum(beta + 1, vmax)
        # Transposed (column-stochastic) pieces: pi' = sum_alpha g_alpha T_alpha^T pi.
        self.pieces = []
        rows, cols, vals, which = [], [], [], []
        for alpha in range(vmax + 1):
            n_next = np.minimum(n[src] - beta + alpha, n_max)
            dest = n_next * vmax + v_next - 1
            self.pieces.append(scipy.sparse.csc_matrix((weight, (dest, src)), shape=(size, size)))
            rows.append(dest), cols.append(src), vals.append(weight)
            which.append(np.full(src.size, alpha))
        self.size = size
        # The system matrix sum_alpha g_alpha T_alpha^T - I with row 0 replaced by e_0 has a
        # fixed sparsity pattern: store it once in CSC form with one coefficient column per
        # alpha and one for the constant part, so that system(g) is a product, not sparse sums.
        eye = np.arange(size)
        rows.append(eye), cols.append(eye), vals.append(-np.ones(size))
        which.append(np.full(size, vmax + 1))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        vals, which = np.concatenate(vals), np.concatenate(which)
        keep = rows != 0
        rows, cols, vals, which = rows[keep], cols[keep], vals[keep], which[keep]
        rows, cols = np.append(rows, 0), np.append(cols, 0)
        vals, which = np.append(vals, 1.0), np.append(which, vmax + 1)
        keys, inverse = np.unique(cols * size + rows, return_inverse=True)
        self.coef = np.zeros((keys.size, vmax + 2))
        np.add.at(self.coef, (inverse, which), vals)
        self.indices = (keys % size).astype(np.int32)
        self.indptr = np.searchsorted(keys // size, np.arange(size + 1)).astype(np.int32)

    def system(self, g: np.ndarray) -> scipy.sparse.csc_matrix:
        """``A`` with ``A u = e_0``: stationarity with the equation of state (n=0, v=1)
        replaced by ``u_0 = 1`` (a sparse row: a dense row of ones would spread round-off
        of ~1e-14 over the far tail of the headway distribution)."""
        data = self.coef @ np.append(g, 1.0)
        return scipy.sparse.csc_matrix(
            (data, self.indices, self.indptr), shape=(self.size, self.size)
        )


def _unknowns_to_g(x: np.ndarray) -> np.ndarray:
    """``g`` from logits ``x_alpha = ln(g_alpha / g_0)``: Newton cannot leave the simplex."""
    e = np.exp(np.concatenate([[0.0], x]) - max(0.0, float(x.max())))
    return e / e.sum()


def _g_to_unknowns(g: np.ndarray) -> np.ndarray:
    g = np.clip(g, 1e-12, None)
    return np.log(g[1:] / g[0])


class _Point:
    """Residual and Jacobian of COMF at one density, sharing the LU of the last ``x``."""

    def __init__(self, chain: _Chain, c: float) -> None:
        self.chain, self.c = chain, c
        self._key: bytes | None = None

    def _factor(self, x: np.ndarray):
        if self._key != x.tobytes():
            g = _unknowns_to_g(x)
            rhs = np.zeros(self.chain.size)
            rhs[0] = 1.0
            try:
                # Banded by headway: the natural order fills in less than COLAMD.
                self.lu = scipy.sparse.linalg.splu(self.chain.system(g), permc_spec="NATURAL")
                u = self.lu.solve(rhs)
            except RuntimeError:
                # A trial step where some g_alpha underflowed to 0 and the chain split: a
                # non-finite residual makes the solver's line search step back.
                self.lu, u = None, np.full(self.chain.size, np.nan)
            self.pi = u / u.sum()
            self._key = x.tobytes()
        return self.lu, self.pi

    def equations(self, x: np.ndarray) -> np.ndarray:
        """The stationary equations as stated: ``G_alpha - g_alpha`` and the density."""
        _, pi = self._factor(x)
        moved = pi @ self.chain.moves
        g = _unknowns_to_g(x)
        return np.concatenate([moved[1:] - g[1:], [self.c * (self.chain.gap_plus_one @ pi) - 1.0]])

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Solver form: ``G_alpha / g_alpha - 1`` and ``c(g) / c - 1`` with
        ``c(g) = 1 / sum (n + 1) P``. Near a jam ``g_vmax`` is ~1e-10, which absolute
        equations leave undetermined; near free flow the mean headway diverges like the
        inverse drift, while ``c(g)`` stays smooth (roughly linear in the drift)."""
        _, pi = self._factor(x)
        moved = pi @ self.chain.moves
        g = _unknowns_to_g(x)
        if np.any(g[1:] == 0.0) or not np.all(np.isfinite(pi)):
            return np.full(g.size, np.inf)  # a trial step out of range: the line search halves
        density = 1.0 / (self.chain.gap_plus_one @ pi)
        return np.concatenate([moved[1:] / g[1:] - 1.0, [density / self.c - 1.0]])

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        lu, pi = self._factor(x)
        vmax = self.chain.vmax
        jac = np.empty((vmax + 1, vmax))
        g = _unknowns_to_g(x)
        base = self.chain.pieces[0] @ pi
        for k in range(1, vmax + 1):
            da_pi = self.chain.pieces[k] @ pi - base
            da_pi[0] = 0.0  # the pinned row does not depend on g
            du = -lu.solve(da_pi)  # derivative of u / total, u = total * pi
            dpi = du - pi * du.sum()
            jac[:vmax, k - 1] = dpi @ self.chain.moves[:, 1:]
            jac[vmax, k - 1] = self.chain.gap_plus_one @ dpi
        # Chain rule to the logits: dg_k / dx_j = g_k (delta_kj - g_j), k, j >= 1.
        dg = np.diag(g[1:]) - np.outer(g[1:], g[1:])
        jac = jac @ dg
        moved = pi @ self.chain.moves[:, 1:]
        jac[:vmax] = jac[:vmax] / g[1:, None] - (moved / g[1:] ** 2)[:, None] * dg
        density = 1.0 / (self.chain.gap_plus_one @ pi)
        jac[vmax] *= -(density**2) / self.c
        return jac


#: Continuation: largest density ratio between two Newton solves, and the density of a cold
#: start (mean field is a good enough start at and above it, see the tests for vmax <= 5).
#: Hops are halved geometrically where Newton fails. No predictor: a linear one made the
#: diagram for vmax = 4 slower, not faster.
STEP, COLD = 1.5, 0.3
WALK = Walk(cold_range=(COLD, 1.0), anchor=COLD, max_ratio=STEP, geometric=True, max_depth=10)


def _solve_point(chains: dict, vmax: int, p: float, c: float, x0: np.ndarray, tol: float):
    """Newton at one density, doubling ``n_max`` until the truncated tail is below 1e-16."""
    n_max = _n_max_guess(c, vmax)
    while True:
        if n_max not in chains:
            chains[n_max] = _Chain(vmax, p, n_max)
        problem = _Point(chains[n_max], c)
        # Newton from a neighbouring density converges in a few steps; fail fast otherwise
        # so that the continuation halves the step. Below tol it goes on towards round-off.
        x, report = solve(
            problem.residual,
            x0,
            jacobian=problem.jacobian,
            tol=tol,
            max_iter=20,
            polish_tol=1e-12,
            name="COMF",
        )
        problem._factor(x)
        pn = np.clip(problem.pi, 0.0, None).reshape(n_max + 1, vmax)
        if pn[-vmax:].sum() < 1e-16:
            return x, pn, float(np.max(np.abs(problem.equations(x)))), report
        if n_max >= 2**18:
            raise ParameterError(
                f"density {c} too small for COMF: headways beyond n_max={n_max} carry "
                f"probability {pn[-vmax:].sum():.1e}"
            )
        n_max, x0 = 2 * n_max, x


def _check_memory(vmax: int, densities: list[float]) -> None:
    """Reject a vmax whose first chain (at the smallest density) cannot fit in memory.

    A chain has ``(n_max + 1) vmax`` states with about ``2 (vmax + 1)`` entries each, and
    the system's coefficients store ``vmax + 2`` numbers per entry: ~vmax^4 bytes, measured
    at 3x the coefficients for vmax = 20 and 30 (the factor 4 below covers the LU too).
    """
    inner = [c for c in densities if 0.0 < c < 1.0]
    if not inner:
        return
    n_max = _n_max_guess(min(inner), vmax)
    entries = 2.0 * (vmax + 1) * (n_max + 1) * vmax
    check_memory(f"COMF at vmax={vmax} (n_max={n_max})", 4 * 8.0 * entries * (vmax + 2))


def _n_max_guess(c: float, vmax: int) -> int:
    # A power of two, so that a fundamental diagram shares few chains.
    guess = min(max(40.0 / c + 20 * vmax, 64), 200_000)
    return int(2 ** np.ceil(np.log2(guess)))


def _result(vmax, p, c, ordering, g, pn, residual, iterations) -> TheoryResult:
    gaps = pn.sum(axis=1) if pn is not None else None
    if gaps is not None:
        keep = np.nonzero(gaps > 1e-16)[0]
        gaps = gaps[: keep[-1] + 1 if keep.size else 1]
    velocity = g.copy() if ordering == "R1234" else np.concatenate([[0.0], pn.sum(axis=0)])
    # Eq. (COMFjamdist): C_n = (1 - P_0) P_0^(n-1).
    jams = geometric_tail(1.0 - gaps[0], gaps[0]) if gaps is not None else None
    return TheoryResult(
        cluster3_occupation=_occupation3(c, gaps) if gaps is not None else None,
        method="comf",
        vmax=vmax,
        p=p,
        density=c,
        flow=c * float(np.arange(vmax + 1) @ g),
        g=g,
        velocity_distribution=velocity,
        ordering=ordering,
        residual=float(residual),
        iterations=int(iterations),
        headway_distribution=gaps,
        jam_sizes=jams,
        extra={"P_nv": pn} if pn is not None else {},
    )


def _occupation3(c: float, gaps: np.ndarray) -> dict[str, float]:
    """``P(n_j, n_(j+1), n_(j+2))`` of the renewal measure COMF assumes (independent,
    identically distributed headways; the headway behind a car has the same law)."""
    p0 = gaps[0]
    p1 = gaps[1] if gaps.size > 1 else 0.0
    occ = {
        "111": c * p0 * p0,
        "110": c * p0 * (1.0 - p0),
        "011": c * (1.0 - p0) * p0,
        "101": c * p1,
        "100": c * (1.0 - p0 - p1),
        "001": c * (1.0 - p0 - p1),
        "010": c * (1.0 - p0) ** 2,
    }
    occ["000"] = 1.0 - sum(occ.values())
    return {k: occ[k] for k in CLUSTER3_KEYS}


@fill_doc()
def comf(
    vmax: int, p: float, density, *, ordering: str = "R2341", tol: float = 1e-10
) -> TheoryResult | list[TheoryResult]:
    """Car-oriented mean-field stationary state at one or many densities.

    Parameters
    ----------
    {{vmax, p_open, density}}
        At 0 and 1 the limits: free flow, full jam.
    ordering : {"R2341", "R1234"}
        ``velocity_distribution`` after acceleration (the theory's own) or after the move
        (then it equals ``g``).
    tol : float
        Solver tolerance on the max-norm residual (at most 1e-10).

    Returns
    -------
    TheoryResult or list of TheoryResult
        ``g`` (``g_alpha``), ``headway_distribution`` (``P_n = sum_v P_n(v)``), ``jam_sizes``
        (Eq. COMFjamdist), ``extra["P_nv"]``: ndarray, shape (n_max + 1, vmax), ``P_n(v)``.

    References
    ----------
    Eqs. (comfv1), (COMFnorm), (COMFdensity), (gapdist), (COMFjamdist).

    Examples
    --------
    >>> r = comf(1, 0.5, 0.5)
    >>> round(r.flow, 10)   # exact for vmax = 1: (1 - sqrt(p)) / 2
    0.1464466094
    """
    vmax, ordering = check_vmax(vmax), check_ordering(ordering)
    p = check_p(p, vmax=vmax, what="COMF")
    if not 0.0 < p < 1.0:
        raise ParameterError(f"p must be in (0, 1) for COMF (no unique stationary state), got {p}")
    tol = check_tolerance("tol", tol, high=1e-10)
    _check_memory(vmax, check_densities(density)[0])
    chains: dict[int, _Chain] = {}  # density-independent, shared by all densities

    def point(c: float, x0: np.ndarray) -> tuple[TheoryResult, np.ndarray]:
        x, pn, residual, report = _solve_point(chains, vmax, p, c, x0, tol)
        g = _unknowns_to_g(x)
        return _result(vmax, p, c, ordering, g, pn, residual, report.iterations), x

    return continuation(
        density,
        point,
        lambda c: point(c, _g_to_unknowns(mean_field(vmax, p, c).g)),
        limit=lambda c: _limit(vmax, p, c, ordering),
        walk=WALK,
    )


def _limit(vmax: int, p: float, c: float, ordering: str) -> TheoryResult | None:
    """The full jam (c = 1) and the free-flow limit c -> 0 (one car alone)."""
    if c == 1.0:
        g = np.zeros(vmax + 1)
        g[0] = 1.0
        pn = np.zeros((1, vmax))
        pn[0, 0] = 1.0
        return _result(vmax, p, c, ordering, g, pn, 0.0, 0)
    if c == 0.0:
        g = np.zeros(vmax + 1)
        g[vmax], g[vmax - 1] = 1.0 - p, g[vmax - 1] + p
        velocity_free = np.zeros((1, vmax))
        velocity_free[0, -1] = 1.0
        res = _result(vmax, p, c, ordering, g, velocity_free, 0.0, 0)
        # No headway distribution in the empty limit (every headway infinite).
        return dataclasses.replace(res, headway_distribution=None, jam_sizes=None, extra={})
    return None


@fill_doc()
def comf_finite(p: float, density: float, *, length: int, vmax: int = 1) -> TheoryResult:
    """COMF on a finite ring of ``length`` cells for vmax = 1, Eq. (COMFfinite).

    The largest headway is ``M = L - N``; the equations for ``P_(M-1)`` and ``P_M`` are
    replaced by Eq. (COMFfinite) so that (COMFnorm) and (COMFdensity) hold with ``1/c = L/N``.

    Parameters
    ----------
    {{p_open}}
    density : float
        ``N / L``; ``density * length`` must be a whole number of cars.
    length : int
        Ring length ``L``; needs ``M = L - N >= 3`` (the modified equations then do not touch
        the special equations of ``P_0`` and ``P_1``).
    vmax : int
        Must be 1.

    Returns
    -------
    TheoryResult
        ``headway_distribution``: ``P_0 .. P_M``; ``extra["cars"]``, ``extra["length"]``.

    References
    ----------
    Eqs. (comfv1), (COMFfinite).
    """
    start = time.perf_counter()
    if check_vmax(vmax) != 1:
        raise ParameterError(f"vmax must be 1 for the finite-ring COMF, got {vmax}")
    p, c = check_p(p), check_density(density)
    length = check_int("length", length, low=4)
    cars = round(c * length)
    if abs(cars - c * length) > 1e-9 * length or cars < 1:
        raise ParameterError(
            f"density * length must be a whole number of cars >= 1, got {c} * {length}"
        )
    big_m = length - cars
    if big_m < 3:
        raise ParameterError(f"length - cars must be >= 3, got M = {big_m}")
    if not 0.0 < p < 1.0:
        raise ParameterError(f"p must be in (0, 1) for COMF, got {p}")
    q = 1.0 - p

    def matrix(g: float) -> np.ndarray:
        gb = 1.0 - g
        m = np.zeros((big_m + 1, big_m + 1))
        m[0, 0], m[0, 1] = gb, q * gb
        for n in range(1, big_m + 1):
            m[n, n - 1] = g if n == 1 else p * g
            m[n, n] = q * g + p * gb
            if n < big_m:
                m[n, n + 1] = q * gb
        m[big_m - 1, big_m] = q * gb - p * g
        m[big_m, big_m] = 1.0 - q * gb + p * g
        return m

    def stationary(g: float) -> np.ndarray:
        return stationary_vector(matrix(g).T)  # matrix(g) is column-stochastic

    def residual(x: np.ndarray) -> np.ndarray:
        pn = stationary(x[0])
        gaps = np.arange(1, big_m + 2)
        return np.array([q * (1.0 - pn[0]) - x[0], gaps @ pn - length / cars])

    x0 = np.array([comf(1, p, c).g[1]])
    x, report = solve(residual, x0, name="COMF finite")
    pn = stationary(x[0])
    g = np.array([1.0 - x[0], x[0]])
    return TheoryResult(
        method="comf_finite",
        vmax=1,
        p=p,
        density=c,
        flow=c * x[0],
        g=g,
        velocity_distribution=np.array([0.0, 1.0]),
        ordering="R2341",
        residual=max(report.residual, float(np.max(np.abs(matrix(x[0]) @ pn - pn)))),
        iterations=report.iterations,
        seconds=time.perf_counter() - start,
        headway_distribution=pn,
        extra={"cars": cars, "length": length},
    )
