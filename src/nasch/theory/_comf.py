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

Braking law: a car brakes in R3 with ``p_u``, ``u`` its velocity before R1 (the cells it
moved in the last step). In this state ``u = v - 1`` for ``v < vmax``, and ``u`` is vmax - 1
or vmax at ``v = vmax``; the state carries every law with ``p_(vmax-1) = p_vmax`` (NaSch,
VDR for vmax >= 2) with ``W`` braking at ``p_(v-1)``. Any other law (cruise control, VDR at
vmax = 1) takes the extended state ``(n, u)``, ``u in 0..vmax``, observed after the move
(R1-R2-R3-R4): ``v = min(u + 1, vmax)``, braking at ``p_u``, next ``u' = beta``. For a
constant law the extended chain lumps exactly onto the compact one.

Solving it: for fixed ``g`` the equation is a linear Markov chain on ``(n, v)``. From
``n >= vmax`` on, R2 does not bind and the chain is homogeneous in ``n``; in levels of
``vmax`` headways it is a quasi-birth-death process, whose stationary vector has the
matrix-geometric tail ``pi_k = pi_1 R^(k-1)`` (:mod:`._qbd`): no cut-off, the sums
(COMFnorm), (COMFdensity) and ``G_alpha`` in closed form, and a cost that does not grow as
the density falls (the truncated chain needed ~40/c headways). Stationarity conserves the
mean headway, which makes ``sum_alpha alpha G_alpha = sum_alpha alpha g_alpha`` automatic, so
the unknowns ``g_1..g_vmax`` are fixed by the ``vmax`` self-consistency equations together
with the density. The shared Newton solver works on the logits ``ln(g_alpha / g_0)`` (so
``g`` stays a distribution; where that fails, on the ratios to the largest ``g``, see
:class:`_Point`) with the equations in the form ``G_alpha / g_alpha - 1`` and
``c(g)/c - 1`` (well scaled near a jam, where ``g_vmax`` is tiny, and near free flow, where
the mean headway diverges), and a Jacobian by complex step (exact to round-off). The
reported ``residual`` is the max-norm of the equations as stated above. Each density
is solved from the two fixed densities around it (rungs a factor 1.2 apart), walked out to
from a cold start at c = 0.3, halving a step where Newton fails
(:func:`._densities.continuation`), so that its result depends on that density alone.

At ``p = 0`` and ``p = 1`` the gap chain has no unique stationary state (at p=0 any headways
``>= vmax`` are frozen, at p=1 stopped cars never restart), so COMF needs ``0 < p < 1``;
a law needs every ``0 < p_v < 1`` except ``p_vmax = 0`` (cruise control, whose free cars
never brake: at low density COMF then tends to deterministic free flow, ``g_vmax -> 1``,
where the chain freezes and Newton fails with a ConvergenceError).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse

from .._docstrings import fill_doc
from .._limits import check_memory
from .._results import CLUSTER3_KEYS
from ..params import (
    ParameterError,
    check_braking,
    check_density,
    check_int,
    check_ordering,
    check_p,
    check_vmax,
)
from ._densities import Ladder, Walk, check_densities, continuation, linear_extrapolation
from ._markov import geometric_tail, stationary_vector
from ._mean_field import mean_field
from ._qbd import QBDStationary, qbd_stationary
from ._result import TheoryResult
from ._solve import ConvergenceError, check_tolerance, solve

__all__ = ["comf", "comf_finite"]


class _Chain:
    """COMF's one-car chain for a braking law, in levels of ``vmax`` headways.

    A state is a headway ``n`` and a velocity label: the velocity after acceleration
    ``v = 1..vmax`` (compact), or the velocity before it, the cells moved in the last step,
    ``u = 0..vmax`` (extended; ``v = min(u + 1, vmax)``). Level 0 holds the headways
    ``0..vmax-1``, level ``k`` the headways ``k vmax .. k vmax + vmax - 1``; from ``n >= vmax``
    on, R2 no longer binds and the rules do not depend on ``n``, so every level ``k >= 1``
    has the same blocks, linear in ``g``: ``block(g) = sum_alpha g_alpha block_alpha``.
    """

    def __init__(self, vmax: int, law: tuple[float, ...], extended: bool) -> None:
        self.vmax, self.extended = vmax, extended
        if extended:
            speed = np.minimum(np.arange(vmax + 1) + 1, vmax)  # v after R1 of label u
            brake = np.array(law, dtype=float)  # p_u
        else:
            speed = np.arange(1, vmax + 1)
            brake = np.array(law[:vmax], dtype=float)  # p_(v-1); p_(vmax-1) = p_vmax
        labels = speed.size
        self.labels, self.speed, self.size = labels, speed, vmax * labels
        offset = np.repeat(np.arange(vmax), labels)
        label = np.tile(np.arange(labels), vmax)
        self.gap_plus_one = offset + 1.0  # within a level
        self.coef, self.moves = [], []
        for level, span in ((0, 2), (1, 3)):
            n = level * vmax + offset
            # W(beta | state): R2 gives min(v, n), R3 lowers it with the label's p_v.
            v2 = np.minimum(speed[label], n)
            stand, go = np.nonzero(v2 == 0)[0], np.nonzero(v2 > 0)[0]
            src = np.concatenate([stand, go, go])
            beta = np.concatenate([np.zeros(stand.size, int), v2[go], v2[go] - 1])
            b = brake[label[go]]
            weight = np.concatenate([np.ones(stand.size), 1.0 - b, b])
            keep = weight > 0.0
            src, beta, weight = src[keep], beta[keep], weight[keep]
            moves = np.zeros((self.size, vmax + 1))
            np.add.at(moves, (src, beta), weight)
            self.moves.append(moves)
            nxt = beta if extended else np.minimum(beta + 1, vmax) - 1
            # Column of headway n' and label l': the blocks of level 0 and those of level 1
            # (levels 0, 1, 2) both start at headway 0, so the column is n' labels + l'.
            flat, alphas, vals = [], [], []
            for alpha in range(vmax + 1):
                gap = n[src] - beta + alpha
                flat.append(src * span * self.size + gap * labels + nxt)
                alphas.append(np.full(src.size, alpha)), vals.append(weight)
            self.coef.append(
                scipy.sparse.csr_matrix(
                    (np.concatenate(vals), (np.concatenate(flat), np.concatenate(alphas))),
                    shape=(self.size * span * self.size, vmax + 1),
                )
            )

    def stationary(self, g: np.ndarray, check: bool = True) -> QBDStationary | None:
        """Return the chain's stationary vector for the car ahead's law ``g``.

        ``g`` is real or complex, shape (..., vmax + 1), leading axes a batch.
        """
        m = self.size
        batch = g.shape[:-1]
        flat = g.reshape(-1, g.shape[-1])
        b = (self.coef[0] @ flat.T).T.reshape((*batch, m, 2 * m))
        a = (self.coef[1] @ flat.T).T.reshape((*batch, m, 3 * m))
        return qbd_stationary(
            b[..., :m],
            b[..., m:],
            a[..., :m],
            a[..., m : 2 * m],
            a[..., 2 * m :],
            check=check,
        )

    def observables(self, g: np.ndarray, check: bool = True):
        """``(G_alpha, mean headway + 1, stationary vector)``, or None off the range."""
        st = self.stationary(g, check)
        if st is None:
            return None
        moved = st.pi0 @ self.moves[0] + st.s1 @ self.moves[1]
        # sum_(k>=1) pi_k (k vmax + j + 1): the tail sums of the geometric levels.
        mean = (
            st.pi0 @ self.gap_plus_one + self.vmax * st.s2.sum(axis=-1) + st.s1 @ self.gap_plus_one
        )
        return moved, mean, st

    def headways(self, st: QBDStationary) -> tuple[np.ndarray, np.ndarray | None]:
        """Return ``P_n(v)`` and, for the extended state, ``P_n(u)``.

        ``P_n(v)`` has shape (headways, vmax), down to a level of mass 1e-18; ``P_n(u)`` of the
        extended state has shape (headways, vmax + 1) (else None).
        """
        rows = np.clip(st.levels(1e-18).reshape(-1, self.labels), 0.0, None)  # per headway
        if not self.extended:
            return rows, None
        lumped = rows[:, : self.vmax].copy()
        lumped[:, -1] += rows[:, -1]  # u = vmax - 1 and u = vmax both accelerate to vmax
        return lumped, rows


def _unknowns_to_g(x: np.ndarray) -> np.ndarray:
    """Return ``g`` from logits ``x_alpha = ln(g_alpha / g_0)``: Newton cannot leave the simplex.

    ``x``: shape (..., vmax), leading axes a batch.
    """
    zero = np.zeros((*x.shape[:-1], 1))
    e = np.exp(np.concatenate([zero, x], axis=-1) - max(0.0, float(np.max(np.real(x)))))
    return e / e.sum(axis=-1, keepdims=True)


def _g_to_unknowns(g: np.ndarray) -> np.ndarray:
    g = np.clip(g, 1e-12, None)
    return np.log(g[1:] / g[0])


#: Smallest scale of a self-consistency equation (see ``_Point._solver_form``).
FLOOR = 1e-5
#: Complex step of the Jacobian: exact to round-off for any small step.
_STEP = 1e-20


def _ratios_to_g(y: np.ndarray, ref: int) -> np.ndarray:
    """Return ``g`` from the ratios ``y_alpha = g_alpha / g_ref`` (``alpha != ref``, all > 0).

    ``y``: shape (..., vmax), leading axes a batch.
    """
    one = np.ones((*y.shape[:-1], 1), dtype=y.dtype)
    full = np.concatenate([y[..., :ref], one, y[..., ref:]], axis=-1)
    return full / full.sum(axis=-1, keepdims=True)


class _Point:
    """Residual and Jacobian (complex step) of COMF at one density.

    Unknowns: the logits ``x_alpha = ln(g_alpha / g_0)`` (``ref`` None), or the ratios
    ``y_alpha = g_alpha / g_ref`` (``alpha != ref``) to the largest ``g_ref`` of the start,
    kept positive by the solver. The equations of the ``g_alpha`` below FLOOR are absolute,
    so the smallest ``g`` barely enters any equation (free flow, VDR vmax = 5, p = 0.1,
    c = 0.05: ``g_0`` ~ 1e-10, condition 7e9): along that direction Newton on the logits
    is exponential and overshoots, on the ratios (``g_ref`` ~ 1) it is linear.
    """

    def __init__(self, chain: _Chain, c: float, ref: int | None = None) -> None:
        self.chain, self.c, self.ref = chain, c, ref
        self._key: bytes | None = None

    def g(self, y: np.ndarray) -> np.ndarray:
        return _unknowns_to_g(y) if self.ref is None else _ratios_to_g(y, self.ref)

    def _evaluate(self, y: np.ndarray):
        if self._key != y.tobytes():
            self._value = self.chain.observables(self.g(y))
            self._key = y.tobytes()
        return self._value

    def stationary(self, y: np.ndarray) -> QBDStationary:
        return self._evaluate(y)[2]

    def equations(self, y: np.ndarray) -> np.ndarray:
        """Return the stationary equations as stated: ``G_alpha - g_alpha`` and the density."""
        moved, mean, _ = self._evaluate(y)
        g = self.g(y)
        return np.concatenate([moved[1:] - g[1:], [self.c * mean - 1.0]])

    def _solver_form(self, value, y):
        g = self.g(y)
        if (
            value is None
            or np.any(g[..., 1:].real == 0.0)
            or (self.ref is not None and np.any(y.real <= 0.0))
        ):
            return np.full(g.shape, np.inf)  # a trial step out of range: the line search halves
        moved, mean, _ = value
        # Relative where g_alpha >= FLOOR; below, the round-off of G_alpha (~1e-16 absolute)
        # would dominate (g_1 ~ 1e-7 in free flow at c = 0.02). Piecewise analytic, so the
        # complex step differentiates it exactly.
        scale = np.where(g[..., 1:].real >= FLOOR, g[..., 1:], FLOOR)
        density = 1.0 / (mean[..., None] * self.c) - 1.0
        return np.concatenate([(moved[..., 1:] - g[..., 1:]) / scale, density], axis=-1)

    def residual(self, y: np.ndarray) -> np.ndarray:
        """Return the solver form: ``G_alpha / g_alpha - 1`` and ``c(g) / c - 1``.

        Here ``c(g) = 1 / sum (n + 1) P``. Near a jam ``g_vmax`` is ~1e-10, which absolute
        equations leave undetermined; near free flow the mean headway diverges like the
        inverse drift, while ``c(g)`` stays smooth (roughly linear in the drift). One
        equation is redundant (the chain conserves the mean headway), but the square system
        without it is far worse conditioned (1e12 against 1e7 at c = 0.02, vmax = 5).
        """
        return self._solver_form(self._evaluate(y), y)

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        # Complex step in every direction at once: one batch of vmax chains.
        yk = y.astype(complex) + 1j * _STEP * np.eye(y.size)
        value = self.chain.observables(self.g(yk), check=False)
        return self._solver_form(value, yk).imag.T / _STEP


#: Continuation: cold at COLD (mean field is a good enough start at and above it, see the
#: tests for vmax <= 5), then along the rungs of nasch.theory._densities.Walk, a factor 1.2
#: apart in c at low density and in 1 - c near the jam (RUNG_STEP, a logit step), each rung
#: from the one before it, each density from the linear interpolation of the two rungs
#: around it (in the logits). Steps are halved geometrically where Newton fails.
COLD = 0.3
RUNG_STEP = float(np.log(1.2))
WALK = Walk(
    start=COLD,
    rung_step=RUNG_STEP,
    cold_range=(COLD, 1.0),
    anchor=COLD,
    geometric=True,
    max_depth=10,
    interpolate=linear_extrapolation,
)
#: The congested branch of a law: as WALK, but a fold is expected, and a failing step
#: stops after fewer bisections (2^-4 of a rung step).
LAW_WALK = dataclasses.replace(WALK, max_depth=4)
#: The free-flow branch of a law: cold at FREE_COLD, walked down and up from there (a cold
#: start higher up, near the fold, fails for VDR at vmax = 5, and one at c = 0.002 for
#: p = 0.01).
FREE_COLD = 0.05
#: Its rungs are closer (a factor 1.1): near deterministic free flow (p_v = 0.01) Newton
#: from rungs a factor 1.2 apart took 12 to 19 steps a density.
FREE_WALK = dataclasses.replace(
    WALK,
    start=FREE_COLD,
    rung_step=float(np.log(1.1)),
    cold_range=(FREE_COLD, FREE_COLD),
    anchor=None,
)


def _solve_point(chain: _Chain, c: float, x0: np.ndarray, tol: float):
    """Run Newton at one density from the logits ``x0``; return the solution's logits.

    The headway distribution's tail is geometric, not cut off.

    Newton runs on the logits first, then, where that fails, on the ratios to the largest
    ``g`` of ``x0`` (see :class:`_Point`).
    """
    g0 = _unknowns_to_g(x0)
    ref = int(np.argmax(g0))
    error = None
    for problem, y0 in (
        (_Point(chain, c), x0),
        (_Point(chain, c, ref), np.delete(g0 / g0[ref], ref)),
    ):
        try:
            # Newton from a neighbouring density converges in a few steps; fail fast
            # otherwise so that the continuation halves the step. Below tol it goes on
            # towards round-off.
            y, report = solve(
                problem.residual,
                y0,
                jacobian=problem.jacobian,
                tol=tol,
                max_iter=20,
                positive=problem.ref is not None,
                polish_tol=1e-12,
                name="COMF",
            )
        except ConvergenceError as err:
            error = error or err
            continue
        pn, pnu = chain.headways(problem.stationary(y))
        g = problem.g(y)
        x = y if problem.ref is None else np.log(g[1:] / g[0])  # not clipped: g_0 ~ 1e-15
        return x, (pn, pnu), float(np.max(np.abs(problem.equations(y)))), report
    raise error


def _check_memory(vmax: int) -> None:
    """Reject a vmax whose level blocks cannot fit in memory.

    The blocks have ``m = vmax (vmax + 1)`` phases at most; a solve holds about ten complex
    ``m x m`` matrices at a time (16 bytes an entry), and the blocks' coefficients
    (``2 (vmax + 1)`` entries per phase and column of a level).
    """
    m = vmax * (vmax + 1)
    check_memory(f"COMF at vmax={vmax}", 16.0 * 10 * m * m + 8.0 * 10 * m * (vmax + 1) ** 2)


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
    """Return ``P(n_j, n_(j+1), n_(j+2))`` of the renewal measure COMF assumes.

    The renewal measure has independent, identically distributed headways; the headway behind
    a car has the same law.
    """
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
    vmax: int, p, density, *, ordering: str = "R2341", tol: float = 1e-10
) -> TheoryResult | list[TheoryResult]:
    """Compute the car-oriented mean-field stationary state at one or many densities.

    Parameters
    ----------
    {{vmax}}
    p : float or sequence of float
        Braking probability, ``0 < p < 1``; or a braking law ``p_0..p_vmax`` by the velocity
        before R1 (VDR, cruise control, see :class:`~nasch.Params`), each ``0 < p_v < 1``
        except ``p_vmax = 0``. A law with ``p_(vmax-1) != p_vmax`` (cruise control, VDR at
        vmax = 1) is solved on the state that carries the velocity before R1.
    {{density}}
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
        (Eq. COMFjamdist), ``extra["P_nv"]``: ndarray, shape (headways, vmax), ``P_n(v)``
        (``v`` after R1, down to the headway where the tail's mass is 1e-18); for a law on
        the extended state also ``extra["P_nu"]``, shape (headways, vmax + 1), ``P_n(u)``
        by the velocity ``u`` before R1.

    Raises
    ------
    ParameterError
        Invalid ``vmax``, ``p`` (outside ``0 < p_v < 1``, but ``p_vmax = 0``), ``density``,
        ``ordering`` or ``tol``, a vmax whose level blocks do not fit in memory, or cruise
        control (``p_vmax = 0``) where Newton fails at low density (deterministic free flow
        solves the equations there: no unique stationary state).
    ConvergenceError
        If Newton does not converge at a density.

    References
    ----------
    Eqs. (comfv1), (COMFnorm), (COMFdensity), (gapdist), (COMFjamdist).

    Examples
    --------
    >>> r = comf(1, 0.5, 0.5)
    >>> round(r.flow, 10)   # exact for vmax = 1: (1 - sqrt(p)) / 2
    0.1464466094
    >>> round(comf(2, [0.5, 0.1, 0.1], 0.3).flow, 6)   # VDR, p0 = 0.5
    0.345003
    """
    vmax, ordering = check_vmax(vmax), check_ordering(ordering)
    p = check_braking(p, vmax)
    law = _check_law(p, vmax)
    tol = check_tolerance("tol", tol, high=1e-10)
    check_densities(density)
    _check_memory(vmax)
    # The compact state (v after R1) tells v_old = v - 1 apart except at v = vmax, where
    # v_old is vmax - 1 or vmax: it carries every law with p_(vmax-1) = p_vmax (NaSch, VDR
    # for vmax >= 2). Any other law (cruise control, VDR at vmax = 1) takes the extended one.
    chain = _Chain(vmax, law, extended=law[vmax - 1] != law[vmax])
    # The cold start is NaSch mean field at the law's p_1 (the moving cars' braking).
    p_cold = law[min(1, vmax)]

    def point(c: float, x0: np.ndarray):
        x, (pn, pnu), residual, report = _solve_point(chain, c, x0, tol)

        def make() -> TheoryResult:
            g = _unknowns_to_g(x)
            result = _result(vmax, p, c, ordering, g, pn, residual, report.iterations)
            if pnu is not None:
                result.extra["P_nu"] = pnu
            return result

        return make, x  # made only where a density asks for it (not on a rung)

    def limit(c: float) -> TheoryResult | None:
        return _limit(vmax, p, law, c, ordering)

    # The solves depend on vmax, the law and tol (ordering only shapes the result).
    key = ("comf", vmax, p, tol)

    def ladder(solve, cold, how) -> Ladder:
        return Ladder(solve, cold, how, limit, key)

    def cold(c: float) -> tuple[TheoryResult, np.ndarray]:
        return point(c, _g_to_unknowns(mean_field(vmax, p_cold, c).g))

    if not isinstance(p, tuple):
        return continuation(density, point, cold, limit=limit, walk=WALK, key=key)
    try:
        return _law_branches(
            check_densities(density), ladder, point, cold, vmax, p_cold, law[vmax], tol
        )
    except ConvergenceError as error:
        if law[vmax] != 0.0:
            raise
        raise ParameterError(
            f"p: COMF with p_vmax = 0 (cruise control) has no unique stationary state at "
            f"low density: deterministic free flow (g_vmax = 1, every headway >= vmax frozen) "
            f"solves it, and Newton does not converge there ({error})"
        ) from None


def _law_branches(checked, ladder, point, cold, vmax: int, p_cold: float, p_free: float, tol):
    """Solve the densities of ``checked`` (values, scalar) for a law: congested, then free flow.

    A law can fold the diagram: VDR's congested branch, walked down from high density,
    ends at a density below which only the free-flow branch exists (docs/theory.md, "COMF
    with a braking law"). The densities from COLD up are solved as for NaSch, each one below
    on the congested branch where its walk down reaches it, else on the free-flow branch,
    from FREE_COLD, started from a car alone (or mean field at ``p_1``, or NaSch COMF at
    ``p_1``, where that fails). Each density's branch and result depend on it alone.
    """
    values, scalar = checked

    def cold_free(c: float):
        # A car alone: moves vmax, or vmax - 1 when it brakes (the rest ~0).
        alone = np.full(vmax + 1, 1e-12)
        alone[vmax - 1 :] = p_free, 1.0 - p_free
        for start in (lambda: alone, lambda: mean_field(vmax, p_cold, c).g):
            try:
                return point(c, _g_to_unknowns(start()))
            except ConvergenceError:
                pass
        return point(c, _g_to_unknowns(comf(vmax, p_cold, c, tol=tol).g))

    congested, folded = ladder(point, cold, WALK), ladder(point, cold, LAW_WALK)
    free = ladder(point, cold_free, FREE_WALK)
    results: list[TheoryResult | None] = [None] * len(values)
    for i in sorted(range(len(values)), key=values.__getitem__):
        c = values[i]
        if c >= COLD:
            results[i] = congested.result(c)
            continue
        try:
            results[i] = folded.result(c)
        except ConvergenceError:
            results[i] = free.result(c)
    return results[0] if scalar else results


def _check_law(p: float | tuple[float, ...], vmax: int) -> tuple[float, ...]:
    """Return the law as ``p_0..p_vmax``; COMF needs a unique stationary state."""
    if not isinstance(p, tuple):
        if not 0.0 < p < 1.0:
            raise ParameterError(
                f"p must be in (0, 1) for COMF (no unique stationary state), got {p}"
            )
        return (p,) * (vmax + 1)
    for v, x in enumerate(p):
        # p_vmax = 0 (cruise control) leaves free cars deterministic but the chain ergodic:
        # a car that closes in on a slower one leaves vmax and brakes again.
        if not 0.0 < x < 1.0 and not (v == vmax and x == 0.0):
            raise ParameterError(
                f"p[{v}] must be in (0, 1) for COMF (no unique stationary state; p_vmax may "
                f"be 0), got {x}"
            )
    return p


def _limit(vmax: int, p, law: tuple[float, ...], c: float, ordering: str) -> TheoryResult | None:
    """Return the full jam (c = 1) and the free-flow limit c -> 0 (one car alone)."""
    if c == 1.0:
        g = np.zeros(vmax + 1)
        g[0] = 1.0
        pn = np.zeros((1, vmax))
        pn[0, 0] = 1.0
        return _result(vmax, p, c, ordering, g, pn, 0.0, 0)
    if c == 0.0:
        g = np.zeros(vmax + 1)
        # A car alone at vmax brakes with p_vmax.
        g[vmax], g[vmax - 1] = 1.0 - law[vmax], g[vmax - 1] + law[vmax]
        velocity_free = np.zeros((1, vmax))
        velocity_free[0, -1] = 1.0
        res = _result(vmax, p, c, ordering, g, velocity_free, 0.0, 0)
        # No headway distribution in the empty limit (every headway infinite).
        return dataclasses.replace(res, headway_distribution=None, jam_sizes=None, extra={})
    return None


@fill_doc()
def comf_finite(p: float, density: float, *, length: int, vmax: int = 1) -> TheoryResult:
    """Solve COMF on a finite ring of ``length`` cells for vmax = 1, Eq. (COMFfinite).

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

    Raises
    ------
    ParameterError
        If ``vmax`` is not 1, ``p`` is not in (0, 1), ``length < 4``, ``density * length`` is
        not a whole number of cars >= 1, or ``M = length - cars < 3``.
    ConvergenceError
        If the solver does not converge.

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
