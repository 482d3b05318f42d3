"""Distance between jams and time headway from the car-oriented measure (Sec. 4.5).

Both are built on COMF's stationary state of one car, ``P_n(v)`` after acceleration
(:func:`._comf.comf`), and on its one assumption: the cars' states are independent and the
car ahead moves ``alpha`` cells with probability ``g_alpha`` whatever the car behind does.
For ``vmax = 1`` that measure is the exact one (independent headways with the law of
Eq. (gapdist), the 2-cluster measure in R2341), so :func:`jam_distances` is exact there;
for ``vmax > 1``, and for :func:`time_headway` at every ``vmax``, it is an approximation
(see below for how good).

Distance between jams
---------------------
A car is stopped (jammed, Sec. 4.5) when it moved 0 cells in the last step. Two stopped
cars have the same distance before and after that step, so the distance from a stopped car
to the next stopped car ahead is a sum over the configuration before the step (after
acceleration). There car ``k`` (``k = 0, 1, ...`` counted forwards) has headway ``n_k`` and
velocity ``v_k``, and stops with probability ``s(n, v) = 1`` for ``min(v, n) = 0``, ``p``
for ``min(v, n) = 1`` and 0 otherwise (R2, R3). With independent cars, the distance is

    D = (n_0 + 1) + (n_1 + 1) + ... + (n_(K-1) + 1),

car 0 stopped (law ``P_n(v) s / pi``, ``pi = sum P s``), cars ``1 .. K-1`` moving (law
``P_n(v) (1 - s)`` each) and car ``K`` the first stopped one again (probability ``pi``):
``G_D(z) = A(z) pi / (1 - B(z))`` with ``A(z) = sum P s z^(n+1) / pi`` and
``B(z) = sum P (1 - s) z^(n+1)``, computed as the series ``a * (1 + b + b*b + ...) pi``.

Time headway
------------
The detector counts cars crossing the bond from cell ``L - 1`` to cell 0. When the leader
crosses (step ``s = 0``) it moves ``alpha_0`` cells, with probability ``alpha_0 g_alpha0 /
sum_alpha alpha g_alpha`` (a car moving ``alpha`` cells crosses a given bond with
probability ``alpha / L``), and ends ``j - 1`` cells past the bond, ``j`` uniform in
``1..alpha_0``. The follower, ``n`` empty cells behind, with velocity ``v`` (law
``P_n(v)``), then has ``k = n + 1 + j`` cells to go before it is past the bond. In each step
it moves ``beta`` (R2-R4 from ``(v, n)``), its headway becomes ``n - beta + alpha`` with
``alpha`` the leader's move (``alpha_0`` at ``s = 0``, then drawn from ``g``), ``k``
becomes ``k - beta`` and ``v`` becomes ``min(beta + 1, vmax)``; the time headway is the
first ``s`` with ``k <= 0``. That first-passage time is computed by propagating the
probability of ``(k, n, v)`` step by step. It treats the leader's moves after the
crossing as independent of its past. At ``vmax = 1`` the simulation resolves no deviation
from it (every entry within 2.5 standard errors of about 1e-4, c = 0.1, 0.3, 0.6, p = 0.5),
though we have not shown it exact; at ``vmax = 5`` it is off by far (too many short
headways: at c = 0.1, P(1) = 0.18 against 0.10). Its mean is ``1 / J`` of COMF exactly
(stationarity of the chain), a check the tests make.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from scipy.special import gammaln, logsumexp

from ..params import ParameterError, check_density, check_int, check_p, check_vmax
from ._comf import comf

__all__ = ["TAIL", "jam_distances", "time_headway"]

#: Stationary headway mass cut off in :func:`time_headway` (reported in its ``rest``).
TAIL = 1e-12


def _state(vmax: int, p: float, density: float) -> tuple[np.ndarray, np.ndarray]:
    """COMF's ``P_n(v)`` (shape (n_max + 1, vmax), v = 1..vmax after acceleration) and g."""
    res = comf(vmax, p, density)
    return np.asarray(res.extra["P_nv"], float), np.asarray(res.g, float)


def _check(vmax: int, p: float, density: float) -> None:
    check_vmax(vmax)
    check_p(p)
    check_density(density)
    if not (0.0 < p < 1.0 and 0.0 < density < 1.0):
        raise ParameterError(
            f"needs 0 < p < 1 and 0 < density < 1 (COMF's stationary state), got p={p}, "
            f"density={density}"
        )


def _stop_probability(vmax: int, p: float, n_max: int) -> np.ndarray:
    """``s[n, v - 1]``: probability that a car with headway n, velocity v moves 0 cells."""
    n = np.arange(n_max + 1)[:, None]
    v = np.arange(1, vmax + 1)[None, :]
    m = np.minimum(v, n)
    return np.where(m == 0, 1.0, np.where(m == 1, p, 0.0))


def jam_distances(
    vmax: int,
    p: float,
    density: float,
    *,
    d_max: int = 200,
    spacing: bool = False,
    length: int | None = None,
) -> np.ndarray:
    """Return the distribution of the distance from a stopped car to the next stopped car ahead.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float
        Braking probability, ``0 < p < 1``.
    density : float
        ``0 < density < 1``.
    d_max : int
        Largest distance returned.
    spacing : bool
        Return instead the distance between jams (maximal runs of stopped cars in adjacent
        cells; a simulation's ``jam_spacing``): the distribution restricted to ``d >= 2``
        and normalised again, shape ``(d_max - 1,)``, entry ``d - 2``.
    length : int, optional
        ``vmax = 1`` only: the exact result on a ring of ``length`` cells with
        ``round(density * length)`` cars (:func:`_ring_distances`) instead of the infinite
        ring's.

    Returns
    -------
    ndarray, shape (d_max,)
        Entry ``d - 1``: probability of distance ``d`` cells (``d >= 1``; ``d = 1`` is two
        stopped cars side by side). Exact for ``vmax = 1``; COMF's approximation above. The
        distances above ``d_max`` are left out (the entries sum to less than 1).

    Raises
    ------
    ParameterError
        Invalid ``vmax``, ``p`` or ``density`` (each of ``p``, ``density`` must lie in
        (0, 1)), ``d_max < 1`` (``< 2`` with ``spacing``), ``length < 2``, or a ``length``
        with ``vmax != 1``.
    ConvergenceError
        If COMF does not converge at ``density`` (not used with ``length``).

    References
    ----------
    Sec. 4.5 of the paper (distance between jams); Eq. (gapdist) for the vmax=1 headways.

    Examples
    --------
    >>> from nasch.theory import jam_distances
    >>> round(float(jam_distances(1, 0.5, 0.3)[0]), 4)
    0.2053
    """
    _check(vmax, p, density)
    check_int("d_max", d_max, low=2 if spacing else 1)
    if length is not None:
        if vmax != 1:
            raise ParameterError(f"the finite-ring result needs vmax=1, got vmax={vmax}")
        length = check_int("length", length, low=2)
        dist = np.zeros(d_max + 1)
        top = min(d_max, length)
        dist[1 : top + 1] = _ring_distances(p, length, round(density * length), top)
        return dist[2:] / (1.0 - dist[1]) if spacing else dist[1:]
    pnv, _ = _state(vmax, p, density)
    s = _stop_probability(vmax, p, pnv.shape[0] - 1)
    stop = (pnv * s).sum(axis=1)  # by headway n
    move = (pnv * (1.0 - s)).sum(axis=1)
    pi = float(stop.sum())
    a = np.zeros(d_max + 1)  # a[d]: car 0 stopped with n_0 + 1 = d
    b = np.zeros(d_max + 1)
    top = min(stop.size, d_max)
    a[1 : top + 1] = stop[:top] / pi
    b[1 : top + 1] = move[:top]
    # r = 1 + b + b*b + ... as a power series: r[d] = [d == 0] + sum_j b[j] r[d - j].
    r = np.zeros(d_max + 1)
    r[0] = 1.0
    for d in range(1, d_max + 1):
        r[d] = b[1 : d + 1] @ r[d - 1 :: -1][:d]
    dist = np.convolve(a, r)[: d_max + 1] * pi
    if spacing:
        # P(d | d >= 2); the mass beyond d_max is part of the normalisation.
        return dist[2:] / (1.0 - dist[1])
    return dist[1:]


def time_headway(
    vmax: int, p: float, density: float, *, t_max: int = 200
) -> tuple[np.ndarray, float]:
    """Return COMF's time-headway distribution at a fixed bond (first passage of the follower).

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float
        Braking probability, ``0 < p < 1``.
    density : float
        ``0 < density < 1``.
    t_max : int
        Largest time headway resolved.

    Returns
    -------
    distribution : ndarray, shape (t_max,)
        Entry ``t - 1``: probability of a time headway of ``t`` steps.
    rest : float
        Probability of a headway above ``t_max`` (the distribution sums to ``1 - rest``).

    Raises
    ------
    ParameterError
        Invalid ``vmax``, ``p`` or ``density`` (each of ``p``, ``density`` must lie in
        (0, 1)), or ``t_max < 1``.
    ConvergenceError
        If COMF does not converge at ``density``.

    References
    ----------
    Sec. 4.5 of the paper (time headway); COMF, Sec. 3.3.

    Examples
    --------
    >>> from nasch.theory import time_headway
    >>> dist, rest = time_headway(1, 0.5, 0.3, t_max=100)
    >>> float(dist[0])  # at vmax = 1 the follower needs two steps at least
    0.0
    """
    _check(vmax, p, density)
    check_int("t_max", t_max, low=1)
    pnv, g = _state(vmax, p, density)
    # Headways whose stationary mass beyond is below TAIL are cut (their mass is in rest).
    tail = np.cumsum(pnv.sum(axis=1)[::-1])[::-1]
    n_max = max(int(np.searchsorted(-tail, -TAIL)), vmax + 1)
    pnv = pnv[: n_max + 1]
    shape = (n_max + 2 + vmax, n_max + 1, vmax)  # (k, n, v); k = 0 collects the passed
    mean_move = float(np.arange(vmax + 1) @ g)
    n = np.arange(n_max + 1)
    out = np.zeros(t_max)
    # Step 0 depends on the leader's crossing move alpha_0: one chain per alpha_0, summed.
    x = np.zeros(int(np.prod(shape)))
    for a0 in range(1, vmax + 1):
        if g[a0] <= 0.0:
            continue
        start = np.zeros(shape)
        for j in range(1, a0 + 1):
            start[n + 1 + j, n, :] += pnv * (g[a0] / mean_move)
        # Nobody crosses at s = 0: the follower moves at most n < k cells.
        x += _transition(shape, np.eye(vmax + 1)[a0], p) @ start.ravel()
    step = _transition(shape, g, p)
    for t in range(1, t_max + 1):
        x = step @ x
        out[t - 1], x[0] = x[0], 0.0
    # Not yet passed after t_max steps, plus the cut headway tail.
    return out, max(1.0 - float(out.sum()), 0.0)


def _transition(shape: tuple[int, int, int], alpha: np.ndarray, p: float):
    """Sparse one-step matrix of the follower's ``(k, n, v)`` chain, leader moves ~ alpha.

    Every state with ``k - beta <= 0`` (past the bond) goes to the flat index 0. A headway
    above ``k + 1`` acts as ``k + 1`` until the follower has passed (it then moves
    ``min(v, n) - brake`` cells either way, or crosses either way) and ``n - k`` never
    decreases, so headways are kept at ``min(n, k + 1)``: the chain has only those states.
    """
    k_top, n_top, vmax = shape[0] - 1, shape[1] - 1, shape[2]
    k, n, v = np.meshgrid(
        np.arange(1, k_top + 1), np.arange(n_top + 1), np.arange(1, vmax + 1), indexing="ij"
    )
    live = (n <= k + 1).ravel()
    src = np.ravel_multi_index((k, n, v - 1), shape).ravel()[live]
    m = np.minimum(v, n).ravel()[live]
    k, n = k.ravel()[live], n.ravel()[live]
    rows, cols, vals = [], [], []
    for beta, weight in ((m, np.where(m > 0, 1.0 - p, 1.0)), (m - 1, np.where(m > 0, p, 0.0))):
        beta = np.maximum(beta, 0)
        v_new = np.minimum(beta + 1, vmax) - 1
        k_new = k - beta
        for a, ga in enumerate(alpha):
            w = weight * ga
            keep = w > 0.0
            n_new = np.minimum(np.minimum(n - beta + a, n_top), np.maximum(k_new, 0) + 1)
            dst = np.where(
                k_new > 0,
                np.ravel_multi_index((np.maximum(k_new, 0), n_new, v_new), shape),
                0,
            )
            rows.append(dst[keep])
            cols.append(src[keep])
            vals.append(w[keep])
    size = int(np.prod(shape))
    return scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)
    )


def _log_binomial(n, k):
    n, k = np.asarray(n, float), np.asarray(k, float)
    with np.errstate(invalid="ignore"):
        out = gammaln(n + 1) - gammaln(k + 1) - gammaln(n - k + 1)
    return np.where((k >= 0) & (k <= n), out, -np.inf)


def _ring_distances(p: float, length: int, cars: int, d_max: int) -> np.ndarray:
    """Return the exact vmax=1 distance distribution on a ring.

    Entry ``d - 1`` is for ``d = 1..d_max`` (``d_max <= length``).

    The stationary measure of the ring (:mod:`nasch.exact.ring_vmax1`) is a product over the
    gaps of ``phi(d, v)``, ``v`` the velocity of the car ahead of the gap: ``phi(d, 0) = p``,
    ``phi(0, 1) = 0``, ``phi(d >= 1, 1) = q``, restricted to ``sum d = M = L - N``. With
    the generating functions ``S = p / (1 - x)`` (a gap followed by a stopped car),
    ``V = q x / (1 - x)`` (by a moving one) and ``H = S + V``, a tagged stopped car whose
    next stopped car is the ``k``-th ahead at distance ``d`` has the weight
    ``[x^(d-k)] V^(k-1) S * [x^(M-d+k)] H^(N-1-k) S`` (the remaining gaps free, the one
    behind the tagged car followed by it, stopped); ``k = N`` (no other stopped car) is
    ``d = L`` with ``[x^M] V^(N-1) S``. The normalisation is ``[x^M] H^(N-1) S``. The
    coefficients are binomial sums, added in logarithms.
    """
    n, m = cars, length - cars
    q = 1.0 - p
    out = np.zeros(d_max)
    if n == 0:
        return out
    i = np.arange(n)[None, :]

    def log_rest(j: np.ndarray, r: np.ndarray) -> np.ndarray:
        # log [x^r] H^j S = log p + log sum_i C(j, i) q^i p^(j-i) C(r - i + j, j)
        j, r = j[:, None], r[:, None]
        terms = (
            _log_binomial(j, i) + i * np.log(q) + (j - i) * np.log(p) + _log_binomial(r - i + j, j)
        )
        terms = np.where((i <= j) & (i <= r), terms, -np.inf)
        return np.log(p) + logsumexp(terms, axis=1)

    log_norm = log_rest(np.array([n - 1]), np.array([m]))[0]
    for d in range(1, d_max + 1):
        k = np.arange(1, min(n - 1, (d + 1) // 2) + 1)  # d - k >= k - 1: k gaps, k - 1 >= 1
        k = k[m - d + k >= 0]
        if k.size:
            head = np.log(p) + (k - 1) * np.log(q) + _log_binomial(d - k, k - 1)
            out[d - 1] = np.exp(logsumexp(head + log_rest(n - 1 - k, m - d + k)) - log_norm)
    if d_max == length:  # the only stopped car: once round the ring
        lone = np.log(p) + (n - 1) * np.log(q) + float(_log_binomial(m, n - 1))
        out[length - 1] += np.exp(lone - log_norm)
    return out
