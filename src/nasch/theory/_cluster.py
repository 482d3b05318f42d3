"""The n-cluster approximation (Sec. 3.2) for any (n, vmax), in either observation ordering.

The stationary, translation-invariant, Kolmogorov-consistent n-cluster probabilities at fixed
density are the fixed point of the master equation (Eq. master_struct) with the
(n + 2 vmax)-cell window probability factorised into n-clusters (Eqs. condprob1, condprob2).
The transition W is enumerated once per (n, vmax, ordering) (:mod:`._windows`, cached on disk);
the equations, their Jacobian and the linear constraints are in :mod:`._cluster_system`; the
observables of the resulting Markov measure in :mod:`._cluster_measure`. The method and its
checks are described in ``docs/cluster.md``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from .._docstrings import fill_doc
from ..params import Braking, check_braking, check_int, check_ordering, check_vmax
from ._cluster_measure import ClusterMeasure
from ._cluster_system import ClusterSystem, cluster_system
from ._densities import Walk, check_densities, continuation, linear_extrapolation
from ._law import LAW_DOC, by_velocity
from ._result import TheoryResult
from ._solve import ConvergenceError, check_tolerance, solve
from ._windows import check_size, state_law

__all__ = ["cluster"]

#: Continuation: cold at c = 1/2, then rung by rung out to both ends (the rungs of
#: nasch.theory._densities.Walk, a logit step of 0.3 apart: 0.075 in density at c = 1/2),
#: each rung from the one before it, each density from the linear interpolation of the two
#: rungs around it (a convex combination: it stays positive and consistent), else from the
#: rung before it, else cold. No guess has density c exactly; the bordered Newton step
#: restores the linear constraints. (Not a mixture with the full jam: that is an exact but
#: unphysical solution, see _degenerate.) Measured on the report's curves (c = k/120) and
#: on 19 densities 0.05..0.95 (vmax = 2, n = 3, 5, p = 0.01 .. 0.95; vmax = 3, n = 1): a
#: geometric extrapolation between rungs cost Newton steps (at p = 0.01 its guesses fail),
#: and so did a geometric interpolation; logit steps of 0.3 and 0.4 took the fewest.
WALK = Walk(rung_step=0.3, max_depth=0, interpolate=linear_extrapolation)


@fill_doc(p=LAW_DOC)
def cluster(
    vmax: int,
    p: Braking | Sequence[float],
    density: float | Sequence[float] | np.ndarray,
    *,
    n: int = 2,
    ordering: str = "R2341",
    tol: float = 1e-10,
    max_iter: int = 50,
) -> TheoryResult | list[TheoryResult]:
    """Compute the stationary state of the n-cluster approximation.

    Parameters
    ----------
    {{vmax, p, density}}
        The points are solved by continuation from fixed densities (the same result at a
        density, asked alone or in a list).
    n : int
        Cluster size, ``>= 1``; ``n = 1`` is mean-field theory.
    ordering : {"R2341", "R1234"}
        Observation time: after acceleration (the paper's choice; cell states empty and
        ``v = 1..vmax``) or after the move (``v = 0..vmax``). A braking law runs in
        R1234 always and in R2341 where ``p_(vmax-1) = p_vmax`` (VDR at vmax >= 2; not
        cruise control, not VDR at vmax = 1: ParameterError, see ``docs/cluster.md``).
    tol : float
        Max-norm tolerance on the stationary equations and the constraints (Newton goes on
        to 1e-12 where round-off allows).
    max_iter : int
        Newton iterations per density point.

    Returns
    -------
    TheoryResult or list of TheoryResult
        ``flow``, ``g`` (moves in the next step), ``velocity_distribution`` (in
        ``ordering``), ``cluster3_occupation`` (Fig. 10), ``headway_distribution``,
        ``jam_sizes`` (Sec. 4.4), ``residual``, ``iterations``, ``seconds``;
        ``extra["cluster_probabilities"]`` has shape ``(S,) * n`` indexed by cell states
        left to right (cars move right), ``extra["n"]``.

    Raises
    ------
    ParameterError
        Invalid ``vmax``, ``p``, ``density``, ``n``, ``ordering``, or a window too large to
        enumerate (the message gives its size and the limit).
    ConvergenceError
        If the solver does not reach ``tol``; the message gives the residual reached.

    References
    ----------
    The paper, Sec. 3.2, Eqs. (master_struct), (condprob1), (condprob2), (2clustsol1).

    Examples
    --------
    >>> r = cluster(1, 0.25, 0.3, n=2)
    >>> round(r.flow, 12) == round(0.5 * (1 - (1 - 4 * 0.75 * 0.3 * 0.7) ** 0.5), 12)
    True
    """
    vmax = check_vmax(vmax)
    p = check_braking(p, vmax)
    n = check_int("n", n, low=1)
    ordering = check_ordering(ordering)
    if isinstance(p, tuple):
        state_law(p, vmax, ordering, "the n-cluster approximation")  # R2341 may refuse
    check_size(n, vmax, ordering)
    tol = check_tolerance("tol", tol, high=1.0)
    max_iter = check_int("max_iter", max_iter, low=1)
    check_densities(density)  # before the (possibly slow) enumeration
    system = cluster_system(n, vmax, ordering, p)
    kwargs = {
        "jacobian": system.jacobian,
        "tol": tol,
        "polish_tol": 1e-12,  # a further Newton step where round-off allows
        "max_iter": max_iter,
    }
    cold = {"fixed_point": system.step, "fixed_point_iter": 5000, "switch_tol": 1e-5}
    return continuation(
        density,
        lambda c, x0: _attempt(system, x0, c, kwargs, unrestricted=False),
        lambda c: _attempt(system, system.cold_start(c), c, kwargs | cold, unrestricted=True),
        limit=lambda c: _limit(system, c),
        walk=WALK,
        key=("cluster", n, vmax, ordering, p, tol, max_iter),
    )


def _limit(system: ClusterSystem, c: float) -> TheoryResult | None:
    """Density 0 (all cells empty) or 1 (a jam of stopped cars, state 1 in both orderings)."""
    if c not in (0.0, 1.0):
        return None
    x = np.zeros(system.states.size)
    target = 0 if c == 0.0 else sum(system.s**k for k in range(system.n))
    x[np.flatnonzero(system.states == target)] = 1.0
    res = max(np.abs(system.residual(x)).max(), np.abs(system.a_matrix @ x - system.rhs(c)).max())
    return _result(system, c, x, float(res), 0)


def _attempt(system, start, c, kwargs, *, unrestricted: bool):
    """Run Newton from ``start``, first keeping the iterates positive.

    Keeping the iterates positive keeps them away from the degenerate solutions; then, if
    ``unrestricted``, Newton runs without that (at small p true probabilities are ~1e-19 and
    positive steps crawl there); a degenerate result is discarded. Returns how to make the
    result (the continuation's rungs need only ``x``) and ``x``.

    Raises
    ------
    ConvergenceError
        If no attempt converges to a physical solution.
    """
    name = f"{system.n}-cluster vmax={system.vmax} p={system.p} density={c}"
    constraints = (system.a_matrix, system.rhs(c))
    error = None
    for positive in (True, False) if unrestricted else (True,):
        try:
            x, rep = solve(
                system.residual, start, positive=positive, constraints=constraints, name=name,
                **kwargs,
            )  # fmt: skip
        except ConvergenceError as err:
            error = err
            continue
        if not _degenerate(system, x, c):
            return functools.partial(_result, system, c, x, rep.residual, rep.iterations), x
        error = ConvergenceError(
            f"{name}: converged to a phase-separated (degenerate) solution", rep
        )
    raise error


def _degenerate(system: ClusterSystem, x: np.ndarray, c: float) -> bool:
    """Whether ``x`` is (near) a mixture of the empty road and the full jam.

    Such mixtures solve the n-cluster equations exactly for n >= 2 (both are stationary
    measures, and no window joins them), at every density, but no finite ring approaches
    them. Their mark is a vanishing number of jam fronts ``P(empty, car)``; physical
    solutions have ``P(empty, car)`` comparable to the flow (zero only at p = 1).
    """
    pairs = ClusterMeasure(system.full_probabilities(x), system.n, system.s).window(2)
    fronts = pairs[0, 1:].sum()
    # A law: the largest p_v, so that no physical solution is taken for degenerate.
    return bool(fronts < 1e-4 * c * (1.0 - c) * (1.0 - np.max(system.brake)))


def _free_moves(system: ClusterSystem) -> np.ndarray:
    """Law of the move of a car alone on the road (the c -> 0 limit of ``g``).

    It moves vmax or vmax - 1. Under a law, from velocity vmax it brakes with ``p_vmax``
    and from vmax - 1 with ``p_(vmax-1)``: the two-state chain has
    ``P(vmax - 1) = p_vmax / (p_vmax + 1 - p_(vmax-1))``.
    """
    vmax = system.vmax
    g = np.zeros(vmax + 1)
    if not isinstance(system.p, tuple):
        g[vmax], g[vmax - 1] = 1.0 - system.p, system.p
        return g
    law = by_velocity(system.p, vmax)
    low, top = law[vmax - 1], law[vmax]
    slow = top / (top + 1.0 - low) if top + 1.0 - low > 0.0 else 1.0
    g[vmax], g[vmax - 1] = 1.0 - slow, slow
    return g


def _result(system, c, x, residual, iterations) -> TheoryResult:
    s, n, vmax = system.s, system.n, system.vmax
    full = system.full_probabilities(x)
    measure = ClusterMeasure(full, n, s)
    single = measure.window(1)
    moves = measure.moves(vmax, system.brake, system.ordering)
    if c > 0.0:
        g = moves / moves.sum()
        cars = single[1:] / single[1:].sum()
    else:
        # No cars: a test car would drive freely (g, velocities of the c -> 0 limit).
        g = _free_moves(system)
        cars = g.copy() if system.ordering == "R1234" else np.eye(vmax)[vmax - 1]
    velocities = cars if system.ordering == "R1234" else np.concatenate(([0.0], cars))
    flow = float(np.dot(np.arange(vmax + 1), moves))
    return TheoryResult(
        method="cluster",
        vmax=vmax,
        p=system.p,
        density=c,
        flow=flow,
        g=g,
        velocity_distribution=velocities,
        ordering=system.ordering,
        residual=residual,
        iterations=iterations,
        headway_distribution=measure.headway_distribution() if 0.0 < c < 1.0 else None,
        cluster3_occupation=measure.occupation3(),
        jam_sizes=measure.jam_sizes() if 0.0 < c < 1.0 else None,
        extra={"cluster_probabilities": full.reshape((s,) * n), "n": n},
    )
