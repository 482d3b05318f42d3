"""Paradisical mean-field theory, pMF (Sec. 3.4 of the paper): MF without Garden-of-Eden states.

The excluded local patterns
---------------------------
Observed after the move (R1-R2-R3-R4), a car's velocity is the distance it just moved. For
``0 < p < 1`` a configuration has a predecessor iff no car has velocity larger than the
headway of the car behind it (see :mod:`nasch.goe`). The minimal Garden-of-Eden patterns are
therefore "a car, ``d`` empty cells, a car with velocity ``v > d``" for ``d = 0..vmax-1``
(:func:`goe_patterns`; for vmax=1 the paper's ``(0,1)`` and ``(1,1)``, for vmax=2 also
``x2`` and ``x.2`` of Fig. 5). The tests check this set against the image of the update on
every configuration of small rings, found by brute force.

The restricted measure
----------------------
pMF keeps MF's independent cells but conditions them on avoiding these patterns: cell weights
1 (empty) and ``x_v`` (car with velocity v), restricted to allowed configurations. The
constraint on a new cell depends only on ``s``, the number of empty cells since the last car
capped at ``vmax``, so the measure is the Markov chain of the transfer matrix

    M[s, min(s + 1, vmax)] = 1    (an empty cell)
    M[s, 0] = X_s = sum_{v <= s} x_v    (a car, allowed iff v <= s)

with Perron root ``lambda`` and eigenvectors ``l``, ``r``. A car leaves the chain in state 0,
so the headway in front of a car does not depend on its velocity:
``P(headway = k) = X_min(k, vmax) / lambda^(k + 1)``, ``P(headway >= u) = r_min(u, vmax) /
(lambda^u r_0)``, and ``c_v = x_v r_0 sum_{s >= v} l_s / (lambda l.r)``. pMF then applies
one MF step (R1-R4 with this headway law) and asks the velocity densities to reproduce
themselves: the density and ``c_v' = c_v`` (one of them redundant) plus the characteristic
equation of ``lambda``, for the unknowns ``ln x_v`` and ``ln(lambda - 1)``. The shared
Newton solver works on ``ln(c_v' / c_v)`` (rare velocities near a jam stay resolved); the
reported ``residual`` is the max-norm of the equations as stated.

For vmax = 1 this reproduces Eq. (GoEc1), the exact flow (tested to 1e-12); the paper's
pair renormalisation ``N = 1/(c_0 + d)`` happens to give the same flow there. For p = 0 and
p = 1 more configurations are Garden-of-Eden states (the rules become deterministic), so pMF
here needs ``0 < p < 1``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .._docstrings import fill_doc
from .._limits import MAX_VMAX_PMF
from .._ordering import after_acceleration
from ..goe import has_predecessor
from ..params import Braking, ParameterError, check_braking, check_ordering, check_vmax
from ._densities import Walk, continuation, linear_extrapolation
from ._law import by_velocity
from ._markov import geometric_tail
from ._mean_field import mean_field
from ._paradisical_pairs import pairs_pmf
from ._result import TheoryResult
from ._solve import solve

__all__ = ["goe_patterns", "has_predecessor", "paradisical_mean_field"]


def goe_patterns(vmax: int) -> list[str]:
    """Return the minimal Garden-of-Eden windows for ``0 < p < 1`` (ordering R1234).

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.

    Returns
    -------
    list of str
        ``"a" + "." * d + "v"`` for every front velocity ``v > d``, ``d = 0..vmax-1`` and
        rear velocity ``a``; a configuration is GoE iff it contains one of them.

    Raises
    ------
    ParameterError
        If ``vmax`` is not an integer ``>= 1``.

    Examples
    --------
    >>> goe_patterns(1)
    ['01', '11']
    """
    vmax = check_vmax(vmax)
    return [
        f"{a}{'.' * d}{v}"
        for d in range(vmax)
        for v in range(d + 1, vmax + 1)
        for a in range(vmax + 1)
    ]


#: The Garden-of-Eden sets pMF can exclude (``goe=``): states without a predecessor, or every
#: state that cannot recur (no two-step predecessor; iterating further adds nothing).
GOE_SETS = ("one-step", "n-step")

#: Continuation: cold at c = 1/2, then along the rungs of nasch.theory._densities.Walk, with
#: a secant predictor in the unknowns (logarithms, so it is the geometric one in the
#: weights; 50 densities 0.02..0.98 for vmax 1, 3, 5 and p 0.01, 0.5, 0.99 took ~20% fewer
#: Newton steps than from the previous solution), each density interpolated between the two
#: rungs around it. Where Newton does not converge (near a jam at small p the first step is
#: tiny), approach the density through midpoints.
WALK = Walk(max_depth=12, extrapolate=linear_extrapolation, interpolate=linear_extrapolation)


class _Measure:
    """The restricted measure for weights ``x`` (shape (vmax + 1,)) and Perron root ``lam``.

    ``lam`` is an unknown of the solver (with the characteristic equation below), because
    the eigenvectors then follow in closed form, accurate where the weights differ by
    orders of magnitude (near a jam): ``l_t = l_0 lam^-t`` (t < vmax),
    ``l_vmax = l_(vmax-1) / (lam - 1)``, ``r_vmax = X_vmax r_0 / (lam - 1)`` and
    ``r_s = (r_(s+1) + X_s r_0) / lam``; column 0 of ``l M = lam l`` is the equation.
    """

    def __init__(self, x: np.ndarray, lam: float) -> None:
        vmax = x.size - 1
        self.x, self.vmax, self.lam = x, vmax, lam
        self.big_x = np.cumsum(x)
        self.l = lam ** -np.arange(vmax + 1.0)
        self.l[vmax] = lam ** -(vmax - 1.0) / (lam - 1.0)
        self.r = np.empty(vmax + 1)
        self.r[vmax] = self.big_x[vmax] / (lam - 1.0)
        for t in range(vmax - 1, -1, -1):
            self.r[t] = (self.r[t + 1] + self.big_x[t]) / lam
        self.r /= self.r[0]
        # Characteristic equation (column 0 of l M = lam l), divided by lam l_0.
        self.char = float(self.l @ self.big_x) / lam - 1.0
        self.norm = float(self.l @ self.r)
        tail = np.cumsum(self.l[::-1])[::-1]  # sum_{s >= v} l_s
        self.c_v = x * self.r[0] * tail / (lam * self.norm)

    @property
    def matrix(self) -> np.ndarray:
        """The transfer matrix ``M`` (shape (vmax + 1, vmax + 1))."""
        vmax = self.vmax
        m = np.zeros((vmax + 1, vmax + 1))
        for s in range(vmax + 1):
            m[s, min(s + 1, vmax)] += 1.0
            m[s, 0] += self.big_x[s]
        return m

    def headway(self, k: int) -> float:
        """``P(headway = k | car)``."""
        return self.big_x[min(k, self.vmax)] / self.lam ** (k + 1)

    def headway_at_least(self, u: int) -> float:
        return self.r[min(u, self.vmax)] / (self.lam**u * self.r[0])

    def step(self, p: float | np.ndarray) -> np.ndarray:
        """Velocity densities after one update with this headway law (R1-R4).

        ``p`` is a number or the braking law ``p_v`` (shape (vmax + 1,)): a car of velocity
        ``v`` (the state, R1234) brakes with ``p_v[v]``.
        """
        vmax = self.vmax
        new = np.zeros(vmax + 1)
        for v in range(vmax + 1):
            brake = p if np.ndim(p) == 0 else float(p[v])
            u = min(v + 1, vmax)
            limits = [(k, self.headway(k)) for k in range(u)] + [(u, self.headway_at_least(u))]
            for v2, prob in limits:
                if v2 == 0:
                    new[0] += self.c_v[v] * prob
                else:
                    new[v2] += self.c_v[v] * prob * (1.0 - brake)
                    new[v2 - 1] += self.c_v[v] * prob * brake
        return new

    def occupation3(self) -> dict[str, float]:
        """``P(n_j, n_(j+1), n_(j+2))`` by summing the chain over cell types."""
        vmax, out = self.vmax, {}
        for occ in itertools.product((0, 1), repeat=3):
            total = 0.0
            for s0 in range(vmax + 1):
                states = {s0: self.l[s0]}
                for o in occ:
                    nxt: dict[int, float] = {}
                    for s, w in states.items():
                        if o == 0:
                            t = min(s + 1, vmax)
                            nxt[t] = nxt.get(t, 0.0) + w
                        else:
                            nxt[0] = nxt.get(0, 0.0) + w * self.big_x[s]
                    states = nxt
                total += sum(w * self.r[s] for s, w in states.items())
            out["".join(map(str, occ))] = total / (self.lam**3 * self.norm)
        return out


def _limit(vmax, p, c, ordering) -> TheoryResult | None:
    """No neighbours (c = 0) or a full jam (c = 1): nothing is excluded, MF is exact."""
    if c not in (0.0, 1.0):
        return None
    r = mean_field(vmax, p, c)
    velocity = r.velocity_distribution if ordering == "R1234" else after_acceleration(r.g)
    return TheoryResult(
        method="pmf", vmax=vmax, p=p, density=c, flow=r.flow, g=r.g,
        velocity_distribution=velocity, ordering=ordering, residual=r.residual,
        headway_distribution=r.headway_distribution, jam_sizes=r.jam_sizes,
        cluster3_occupation=r.cluster3_occupation,
    )  # fmt: skip


def _cold_guess(vmax, p, c) -> np.ndarray:
    """Start from MF: x_v ~ c_v / d, divided by d^v.

    ``d^v`` is the MF chance of the v empty cells that a car of velocity v needs behind it
    (without it, Newton can end up at a weight of 0 for vmax >= 4).
    """
    cv = np.clip(mean_field(vmax, p, c).extra["c_v"], 1e-12, None)
    x0 = cv / (1.0 - c) ** (np.arange(vmax + 1) + 1.0)
    m = _Measure(x0, 2.0).matrix
    return np.append(np.log(x0), np.log(max(np.max(np.linalg.eigvals(m).real) - 1.0, 1e-9)))


def _solve(vmax, p, c, ordering, y0) -> tuple[TheoryResult, np.ndarray]:
    """Newton at density ``c`` from ``y0`` (unknowns ``ln x_v`` and ``ln(lambda - 1)``)."""
    brake = by_velocity(p, vmax) if isinstance(p, tuple) else p

    def measure(y: np.ndarray) -> _Measure | None:
        if np.max(np.abs(y)) > 200.0:
            return None
        with np.errstate(all="ignore"):
            return _Measure(np.exp(y[:-1]), 1.0 + np.exp(y[-1]))

    def equations(y: np.ndarray) -> np.ndarray:
        """Return the stationary equations as stated (reported): lambda, density, c_v' - c_v."""
        meas = measure(y)
        return np.concatenate([[meas.char, meas.c_v.sum() - c], meas.step(brake) - meas.c_v])

    def residual(y: np.ndarray) -> np.ndarray:
        # Solver form: ln(c_v' / c_v). Near a jam c_vmax is ~1e-10, and absolute equations
        # would leave its weight undetermined (Newton then drives it to 0). One equation is
        # redundant (the step conserves the density); the solver takes least squares.
        out = np.full(vmax + 3, np.inf)  # a trial step out of range: the solver halves it
        meas = measure(y)
        if meas is None:
            return out
        with np.errstate(all="ignore"):
            res = np.concatenate(
                [[meas.char, meas.c_v.sum() / c - 1.0], np.log(meas.step(brake) / meas.c_v)]
            )
        return res if np.all(np.isfinite(res)) else out

    def jacobian(y: np.ndarray) -> np.ndarray:
        # Central differences: the system is ill-conditioned near a jam at small p, where the
        # solver's forward differences (error ~1e-8) stall Newton above 1e-10.
        h = 1e-5
        cols = [(residual(y + h * e) - residual(y - h * e)) / (2 * h) for e in np.eye(y.size)]
        return np.array(cols).T

    # Newton goes on below 1e-10 towards round-off where a step still helps (to 1e-14: a
    # good guess from the rungs around c can stop a step earlier than a cold start, at a
    # residual near 1e-12 that the sum rules would show; one step more costs little).
    y, report = solve(
        residual, y0, jacobian=jacobian, polish_tol=1e-14, name="paradisical mean field"
    )
    meas = _Measure(np.exp(y[:-1]), 1.0 + np.exp(y[-1]))
    new = meas.step(brake)
    pi = meas.c_v / meas.c_v.sum()
    gaps = [meas.headway(k) for k in range(vmax)]
    tail = geometric_tail(meas.headway(vmax), 1.0 / meas.lam)  # geometric beyond vmax
    a = meas.x[0] / meas.lam  # after a car, the next cell holds a car (v = 0 only)
    result = TheoryResult(
        method="pmf",
        vmax=vmax,
        p=p,
        density=c,
        flow=float(np.arange(vmax + 1) @ new),
        g=new / new.sum(),
        velocity_distribution=pi if ordering == "R1234" else after_acceleration(pi),
        ordering=ordering,
        residual=float(np.max(np.abs(equations(y)))),
        iterations=report.iterations,
        headway_distribution=None if tail is None else np.concatenate([gaps, tail]),
        cluster3_occupation=meas.occupation3(),
        jam_sizes=geometric_tail(1 - a, a),
        extra={"c_v": meas.c_v, "weights": meas.x, "transfer_matrix": meas.matrix},
    )
    return result, y


@fill_doc(
    vmax="vmax : int\n    Maximum velocity, ``1 <= vmax <= MAX_VMAX_PMF`` (100).",
    p_open=(
        "p : float or sequence of float\n    Braking probability, ``0 < p < 1``; or a "
        "braking law ``p_v``, ``v = 0..vmax``,\n    each ``0 < p_v < 1`` (the state is the "
        "velocity after the move, so it sees ``v``)."
    ),
)
def paradisical_mean_field(
    vmax: int,
    p: Braking | Sequence[float],
    density,
    *,
    ordering: str = "R1234",
    goe: str = "one-step",
) -> TheoryResult | list[TheoryResult]:
    """Compute mean-field theory on the configurations that the dynamics can reach.

    Parameters
    ----------
    {{vmax, p_open, density}}
    ordering : {"R1234", "R2341"}
        Ordering of ``velocity_distribution`` (the theory itself lives in R1234).
    goe : {"one-step", "n-step"}
        Which Garden-of-Eden states the measure excludes: ``"one-step"`` those without a
        predecessor (the paper's pMF); ``"n-step"`` also those without a two-step
        predecessor, which is every state that cannot recur within a pair of cars
        (:mod:`nasch.theory._paradisical_pairs`; ``vmax <= MAX_VMAX_NSTEP`` (3), constant
        ``p`` only). The same for vmax = 1.

    Returns
    -------
    TheoryResult or list of TheoryResult
        ``extra``: ``c_v`` (shape (vmax + 1,)), the cell ``weights`` and the
        ``transfer_matrix`` of the restricted measure; with ``goe="n-step"`` also
        ``forbidden_pairs`` (``bad[a, d, v]``, see
        :func:`nasch.theory._paradisical_pairs.excluded_pairs`).

    Raises
    ------
    ParameterError
        Invalid ``vmax`` (also above ``MAX_VMAX_PMF``), ``density``, ``ordering`` or ``goe``,
        a ``p`` or ``p_v`` outside (0, 1), or ``goe="n-step"`` with a braking law or with
        ``vmax > MAX_VMAX_NSTEP``.
    ConvergenceError
        If Newton does not converge at a density.

    References
    ----------
    Eqs. (pmf10), (pmf11), (GoEc1); Fig. 5.

    Examples
    --------
    >>> r = paradisical_mean_field(1, 0.5, 0.5)
    >>> round(r.flow, 12)   # exact: (1 - sqrt(p)) / 2
    0.146446609407
    >>> round(paradisical_mean_field(2, 0.5, 0.5, goe="n-step").flow, 4)  # one-step: 0.1905
    0.1924
    """
    vmax, ordering = check_vmax(vmax), check_ordering(ordering)
    p = check_braking(p, vmax)
    if vmax > MAX_VMAX_PMF:
        raise ParameterError(
            f"vmax must be <= {MAX_VMAX_PMF} for paradisical mean field (a Newton step costs "
            f"~vmax^3 operations), got {vmax}"
        )
    law = by_velocity(p, vmax)
    if not np.all((law > 0.0) & (law < 1.0)):
        # A p_v of 0 or 1 makes more configurations Garden-of-Eden states (cruise control:
        # a free car at vmax never slows down), so the excluded set would be wrong.
        given = list(p) if isinstance(p, tuple) else p
        raise ParameterError(
            f"p must be in (0, 1) for paradisical mean field (its Garden-of-Eden set), "
            f"every p_v of a braking law too, got {given}"
        )
    if goe not in GOE_SETS:
        raise ParameterError(f"goe must be one of {', '.join(GOE_SETS)}, got {goe!r}")
    if goe != "one-step":
        if isinstance(p, tuple):
            raise ParameterError(
                f"goe={goe!r} is implemented for a constant p only (its pair tables are "
                f"NaSch's), got the braking law p={list(p)}; use goe='one-step'"
            )
        return pairs_pmf(
            vmax, p, density, ordering, goe,
            limit=lambda c: _limit(vmax, p, c, ordering), cold_guess=_cold_guess,
        )  # fmt: skip
    return continuation(
        density,
        lambda c, y0: _solve(vmax, p, c, ordering, y0),
        lambda c: _solve(vmax, p, c, ordering, _cold_guess(vmax, p, c)),
        limit=lambda c: _limit(vmax, p, c, ordering),
        walk=WALK,
        key=("pmf", vmax, p, ordering, goe),
    )
