"""Site-oriented mean-field theory (Sec. 3.1 of the paper) for any ``vmax``.

Derivation from R1-R4 with independent cells
---------------------------------------------
Every cell is independently empty (probability ``d = 1 - c``) or holds a car. The cells in
front of a car are then empty one after the other with probability ``d``, so a car whose
velocity after acceleration (R1) is ``u`` has headway ``k < u`` with probability ``c d^k``
and headway ``>= u`` with probability ``d^u``. Braking (R2) gives ``min(u, k)``, and R3
lowers a non-zero velocity by one with probability ``p``. Hence the distance moved ``w``,
given ``u``, is distributed as (``K`` below)::

    K(w | u) = q c d^w + p c d^(w+1)       for 1 <= w < u - 1  (q = 1 - p)
    K(u-1 | u) = q c d^(u-1) + p d^u       (the free car braking, u >= 2)
    K(u | u) = q d^u
    K(0 | u) = c + p c d                   (u >= 2; for u = 1: c + p d)

The density ``c`` is conserved and does not enter the car's own state, so the stationary
velocity distribution is the stationary vector of a linear Markov chain on the velocity:

* ordering R1-R2-R3-R4 (the paper's MF): ``v -> u = min(v + 1, vmax) -> w``, and
  ``c_w = c * sum_v pi_v K(w | min(v+1, vmax))``;
* ordering R2-R3-R4-R1 (the 1-cluster approximation): ``u -> w -> u' = min(w + 1, vmax)``.

For ``vmax = 1`` this is Eqs. (mf1)-(mf2), for ``vmax = 2`` Eqs. (mf2a)-(mf2c). Their printed
solution is right, and so are both printed flows: Sec. 3.1 says ``f = c_1 + 2 c_2`` and
Sec. 4.1 prints ``q (1 + q d^2) d c / (1 - p d^2)``; inserting the solution,
``c_1 + 2 c_2 = q d c [(1 - q d^2) + 2 q d^2] / (1 - p d^2)``, the same expression (the
tests check both to 1e-14). The equations are linear, so no iteration is needed: the
stationary vector is a direct linear solve and ``residual`` is the max-norm of the master
equation at it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from .._docstrings import fill_doc
from .._limits import MAX_VMAX_MEAN_FIELD
from ..params import Braking, ParameterError, check_braking, check_ordering, check_vmax
from ._densities import map_densities
from ._law import LAW_DOC, after_acceleration_law, by_velocity, distinct
from ._markov import geometric_tail, stationary_vector
from ._result import TheoryResult

__all__ = ["mean_field", "move_kernel"]


def move_kernel(vmax: int, p: float, density: float) -> np.ndarray:
    """Return the mean-field law of the distance moved given the velocity after acceleration.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float
        Braking probability in [0, 1].
    density : float
        ``c``; the headway is geometric, ``P(k) = c d^k``.

    Returns
    -------
    ndarray, shape (vmax + 1, vmax + 1)
        ``K[u, w]``: probability to move ``w`` cells for velocity ``u`` after R1 (row 0,
        ``u = 0``, is the standing car that moves 0).
    """
    c, d, q = density, 1.0 - density, 1.0 - p
    kern = np.zeros((vmax + 1, vmax + 1))
    kern[0, 0] = 1.0
    for u in range(1, vmax + 1):
        # Headway k < u (probability c d^k) limits the velocity to k; else it stays u.
        limits = [(k, c * d**k) for k in range(u)] + [(u, d**u)]
        for v2, prob in limits:
            if v2 == 0:
                kern[u, 0] += prob
            else:
                kern[u, v2] += q * prob
                kern[u, v2 - 1] += p * prob
    return kern


def _law_transitions(
    vmax: int, p: tuple[float, ...], c: float, ordering: str, up: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Transition matrix of the state and law of the next move, for a braking law.

    A car brakes with ``p_v``, ``v`` its velocity before R1: in R1234 the state itself, in
    R2341 read off ``tau`` (:func:`after_acceleration_law`). Row ``s`` of the move law is
    row ``u(s)`` of :func:`move_kernel` at the car's own braking probability; one kernel per
    distinct value of the law.

    Returns
    -------
    trans, moves : ndarray, shape (vmax + 1, vmax + 1)
        ``trans[s, s']`` from state to state; ``moves[s, w]`` the probability to move ``w``.
    """
    if ordering == "R1234":
        brake, rows = by_velocity(p, vmax), up  # state v, accelerates to up[v]
    else:
        brake, rows = after_acceleration_law(p, vmax, "mean field"), np.arange(vmax + 1)
    kernels = {x: move_kernel(vmax, x, c) for x in distinct(brake)}
    moves = np.array([kernels[float(brake[s])][rows[s]] for s in range(vmax + 1)])
    if ordering == "R1234":
        return moves, moves
    trans = np.zeros((vmax + 1, vmax + 1))
    for u in range(1, vmax + 1):
        for w in range(vmax + 1):
            trans[u, up[w]] += moves[u, w]
    trans[0, 1] = 1.0  # keep the matrix stochastic; state 0 is transient
    return trans, moves


def _point(vmax: int, p: Braking, c: float, ordering: str) -> TheoryResult:
    start = time.perf_counter()
    up = np.minimum(np.arange(vmax + 1) + 1, vmax)  # velocity after R1
    if isinstance(p, tuple):
        trans, kern_g = _law_transitions(vmax, p, c, ordering, up)
    else:
        kern = move_kernel(vmax, p, c)
        kern_g = kern[up, :] if ordering == "R1234" else kern
        if ordering == "R1234":
            # State: velocity after the move (0..vmax) = distance moved.
            trans = kern[up, :]
        else:
            # State: velocity after acceleration (1..vmax); row/column 0 unused.
            trans = np.zeros((vmax + 1, vmax + 1))
            for u in range(1, vmax + 1):
                for w in range(vmax + 1):
                    trans[u, up[w]] += kern[u, w]
            trans[0, 1] = 1.0  # keep the matrix stochastic; state 0 is transient
    try:
        pi = stationary_vector(trans)
    except np.linalg.LinAlgError:
        # Only p = 1 at c = 0: every velocity is frozen. Take the limit c -> 0+, where a
        # standing car never restarts, so all cars end at rest.
        pi = np.zeros(vmax + 1)
        pi[0 if ordering == "R1234" else 1] = 1.0
    pi = np.clip(pi, 0.0, None)
    pi /= pi.sum()
    g = pi @ kern_g
    residual = float(np.max(np.abs(c * (pi @ trans - pi))))
    flow = c * float(np.dot(np.arange(vmax + 1), g))
    d = 1.0 - c
    occ = {
        f"{a}{b}{e}": (c if a else d) * (c if b else d) * (c if e else d)
        for a in (0, 1)
        for b in (0, 1)
        for e in (0, 1)
    }
    return TheoryResult(
        method="mf",
        vmax=vmax,
        p=p,
        density=c,
        flow=flow,
        g=g,
        velocity_distribution=pi,
        ordering=ordering,
        residual=residual,
        iterations=0,
        seconds=time.perf_counter() - start,
        headway_distribution=geometric_tail(c, d),
        cluster3_occupation=occ,
        jam_sizes=geometric_tail(d, c),
        extra={"c_v": c * pi},
    )


@fill_doc(
    vmax="vmax : int\n    Maximum velocity, ``1 <= vmax <= MAX_VMAX_MEAN_FIELD`` (2000).",
    p=LAW_DOC,
)
def mean_field(
    vmax: int, p: Braking | Sequence[float], density, *, ordering: str = "R1234"
) -> TheoryResult | list[TheoryResult]:
    """Compute the mean-field stationary state (independent cells) at one or many densities.

    Parameters
    ----------
    {{vmax, p, density}}
    ordering : {"R1234", "R2341"}
        Observation ordering. ``"R1234"`` is the paper's MF (Sec. 3.1); ``"R2341"`` (state
        after acceleration) is the 1-cluster approximation of Sec. 3.2. A braking law
        runs in R1234 always and in R2341 where ``p_(vmax-1) = p_vmax`` (the state
        ``tau = min(v + 1, vmax)`` tells ``v`` only then; else ParameterError).

    Returns
    -------
    TheoryResult or list of TheoryResult
        ``extra["c_v"]``: densities ``c_v`` of cars with velocity ``v`` (shape (vmax + 1,)).
        ``headway_distribution``: ``c d^n``; ``jam_sizes``: ``d c^(n-1)``;
        ``cluster3_occupation``: products of ``c`` and ``d``.

    Raises
    ------
    ParameterError
        Invalid ``vmax`` (also above ``MAX_VMAX_MEAN_FIELD``), ``p``, ``density`` or
        ``ordering``, or a braking law that ordering R2341 cannot represent.

    References
    ----------
    Eqs. (mf1)-(mf2) for vmax=1, (mf2a)-(mf2c) and the solution below them for vmax=2.

    Examples
    --------
    >>> r = mean_field(1, 0.5, 0.5)
    >>> round(r.flow, 12)   # q c (1 - c)
    0.125
    """
    vmax = check_vmax(vmax)
    if vmax > MAX_VMAX_MEAN_FIELD:
        raise ParameterError(
            f"vmax must be <= {MAX_VMAX_MEAN_FIELD} for mean field (dense (vmax + 1)^2 "
            f"matrices built in Python loops), got {vmax}"
        )
    p = check_braking(p, vmax)
    ordering = check_ordering(ordering)
    if isinstance(p, tuple) and ordering == "R2341":
        after_acceleration_law(p, vmax, "mean field")  # refuse before the first density
    return map_densities(density, lambda c, _: (_point(vmax, p, c, ordering), None))
