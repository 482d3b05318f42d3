"""Exact stationary state for vmax = 1 (Sec. 3.2, 3.3 and 4 of the paper).

In the ordering R2-R3-R4-R1 every car has velocity 1, and the exact stationary measure of
the infinite ring is the 2-cluster (Markov) measure of Eq. (2clustsol1): with
``y = P(1,0) = P(0,1)``, ``P(1,1) = c - y`` and ``P(0,0) = d - y``, where ``y`` solves
``q y^2 - y + c d = 0``. We use the root in the form ``y = 2 c d / (1 + sqrt(1 - 4 q c d))``,
equal to the printed one for ``q > 0`` and regular at ``p = 1``.

Everything else follows from the Markov chain of occupations with transition matrix
``M = [[P00/d, P01/d], [P10/c, P11/c]]``, whose second eigenvalue is
``lambda = 1 - y / (c d)``:

* headway distribution ``P_0 = 1 - y/c``, ``P_n = (y/c)(y/d)(1 - y/d)^(n-1)``; this equals
  the printed Eq. (gapdist) for ``p > 0`` (checked algebraically with ``q y^2 - y + cd = 0``,
  and in the tests to 1e-14) and stays finite at ``p = 0`` where the printed ``P_0/p`` is not;
* jam sizes ``C_n = (1 - a) a^(n-1)`` with ``a = P(1,1)/c``;
* ``<n_j n_(j+r)> - c^2 = c d lambda^r`` and ``xi = -1 / ln|lambda|``.

Corrections to Sec. 4.3 and 4.4 (each checked in ``tests/test_theory_exact.py``):

* the transfer matrix ``P~(z)`` of Eq. (corrlength) gives the Markov measure of density
  ``c`` for ``z = (1 - c)/c``: then ``P~ / d`` is similar to ``M``, so ``lambda_+ = d``. This
  ``z`` satisfies the printed relation ``c lambda_+ = B (P10^2 + B P11) / (P10^2 + B^2/z)``
  (correct as printed) and gives ``z = 1`` at ``c = 1/2`` as stated;
* ``lambda_pm = [A +- sqrt(A^2 + 4 q z P10^2)] / 2`` holds with ``A = P(0,0) + z P(1,1)``
  (the trace of ``P~``), not ``A = P(0,0) + z P(1,0)`` as printed;
* ``xi^-1 = ln|lambda_+ / lambda_-|`` (the printed ratio is inverted, giving ``xi < 0``);
* ``<n_1 n_r> = Tr(Q P~^(r-2) Q P~^(L-r)) / Tr P~^L``: each ``Q`` carries one factor of
  ``P~``, so the printed ``Tr(Q P~^(r-1) Q P~^(L-r+1))`` has ``L + 2`` factors;
* the 2-cluster jam-size distribution ``C_n = P(1|1)^(n-1) P(0|1)`` (conditional
  probabilities of the next cell): the printed prefactor ``1/N_J`` leaves a sum
  ``sum_n C_n = c/(1 - c)``, normalised only at ``c = 1/2``.

At ``c = 1/2`` one gets ``xi = 1 / (2 artanh sqrt(p)) ~ p^(-1/2) / 2`` as ``p -> 0``.
"""

from __future__ import annotations

import time

import numpy as np

from .._docstrings import fill_doc
from ..params import ParameterError, check_density, check_int, check_ordering, check_p, check_vmax
from ._densities import map_densities
from ._markov import geometric_tail
from ._result import TheoryResult
from ._solve import solve

__all__ = ["correlation_function", "correlation_length", "exact_vmax1", "pair_probabilities"]


def pair_probabilities(p: float, density: float) -> dict[str, float]:
    """Return the exact 2-cluster probabilities ``P(n_j, n_(j+1))`` for vmax = 1.

    These are Eq. (2clustsol1), with ``y`` in the form regular at ``p = 1`` (see the module
    docstring).

    Parameters
    ----------
    p : float
        Braking probability in [0, 1].
    density : float
        Car density ``c`` in [0, 1].

    Returns
    -------
    dict
        Keys ``"00"``, ``"01"``, ``"10"``, ``"11"`` (occupation numbers).

    Raises
    ------
    ParameterError
        If ``p`` or ``density`` is not a number in [0, 1].
    """
    p, c = check_p(p), check_density(density)
    d, q = 1.0 - c, 1.0 - p
    y = 2.0 * c * d / (1.0 + np.sqrt(max(1.0 - 4.0 * q * c * d, 0.0)))
    y = float(y)
    return {"00": d - y, "01": y, "10": y, "11": c - y}


def _cluster2_map(pair: dict[str, float], p: float) -> dict[str, float]:
    """One step of the exact 2-cluster master equation (vmax = 1, R2341), pairs factorised.

    The new state of cells (j, j+1) depends on cells j-1..j+2; the 4-cell probability is
    ``P(a,b) P(b,e) P(e,f) / (P(b) P(e))``. Evaluated literally from rules R2-R4.
    """
    single = {0: pair["00"] + pair["01"], 1: pair["10"] + pair["11"]}
    new = dict.fromkeys(pair, 0.0)
    for w in range(16):
        cells = [(w >> k) & 1 for k in (3, 2, 1, 0)]
        a, b, e, f = cells
        den = single[b] * single[e]
        if den <= 0.0:
            continue
        prob = pair[f"{a}{b}"] * pair[f"{b}{e}"] * pair[f"{e}{f}"] / den
        if prob == 0.0:
            continue
        movers = [i for i in range(3) if cells[i] == 1 and cells[i + 1] == 0]
        for brakes in range(1 << len(movers)):
            weight = prob
            moved = set()
            for k, i in enumerate(movers):
                if (brakes >> k) & 1:
                    weight *= p
                else:
                    weight *= 1.0 - p
                    moved.add(i)
            after = [
                int((cells[i] and i not in moved) or (i > 0 and (i - 1) in moved)) for i in (1, 2)
            ]
            new[f"{after[0]}{after[1]}"] += weight
    return new


def _point(p: float, c: float, ordering: str) -> TheoryResult:
    start = time.perf_counter()
    q, d = 1.0 - p, 1.0 - c
    pair = pair_probabilities(p, c)
    y = pair["10"]
    new = _cluster2_map(pair, p)
    residual = max(abs(new[k] - pair[k]) for k in pair)
    # P(gap >= 1 | car) = y/c, finite as c -> 0 (y/c -> 2d / (1 + sqrt(...)) = 1).
    free = 2.0 * d / (1.0 + np.sqrt(max(1.0 - 4.0 * q * c * d, 0.0)))
    g = np.array([1.0 - q * free, q * free])
    velocity = g.copy() if ordering == "R1234" else np.array([0.0, 1.0])
    gap = jams = None
    if 0.0 < c < 1.0:
        tail = geometric_tail((y / c) * (y / d), 1.0 - y / d)
        gap = np.concatenate([[1.0 - y / c], tail])
        a = pair["11"] / c
        jams = geometric_tail(1.0 - a, a)
    elif c == 1.0:
        gap = np.array([1.0])
    occ = None
    if 0.0 < c < 1.0:
        single = {0: d, 1: c}
        occ = {
            f"{i}{j}{k}": pair[f"{i}{j}"] * pair[f"{j}{k}"] / single[j]
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        }
    extra: dict = {"pair_probabilities": pair}
    if 0.0 < c < 1.0:
        lam = 1.0 - y / (c * d)
        extra.update(
            fugacity=d / c,
            lambda_plus=d,
            lambda_minus=float(d * lam),
            correlation_length=_xi(lam),
        )
    return TheoryResult(
        method="exact",
        vmax=1,
        p=p,
        density=c,
        flow=q * y,
        g=g,
        velocity_distribution=velocity,
        ordering=ordering,
        residual=float(residual),
        iterations=0,
        seconds=time.perf_counter() - start,
        headway_distribution=gap,
        cluster3_occupation=occ,
        jam_sizes=jams,
        extra=extra,
    )


def _xi(lam: float) -> float:
    lam = abs(lam)
    if lam == 0.0:
        return 0.0
    if lam >= 1.0:
        return float("inf")
    return -1.0 / float(np.log(lam))


@fill_doc()
def exact_vmax1(
    vmax: int, p: float, density, *, ordering: str = "R2341"
) -> TheoryResult | list[TheoryResult]:
    """Compute the exact stationary state of the infinite ring for vmax = 1.

    Parameters
    ----------
    vmax : int
        Must be 1 (the method interface keeps the argument).
    {{p, density}}
    ordering : {"R2341", "R1234"}
        ``velocity_distribution`` after acceleration (``[0, 1]``) or after the move (``g``).

    Returns
    -------
    TheoryResult or list of TheoryResult
        ``flow`` Eq. (v1flow); ``headway_distribution`` Eq. (gapdist); ``jam_sizes`` from the
        2-cluster measure; ``cluster3_occupation`` of the Markov measure; ``extra``:
        ``pair_probabilities`` (Eq. 2clustsol1), ``fugacity``, ``lambda_plus``,
        ``lambda_minus``, ``correlation_length``. ``residual``: max-norm of one step of the
        2-cluster master equation minus the identity at the closed form.

    Raises
    ------
    ParameterError
        If ``vmax`` is not 1, or ``p``, ``density`` or ``ordering`` is invalid.

    References
    ----------
    Eqs. (2clustsol1), (v1flow), (gapdist), (corrlength), Sec. 4.4.

    Examples
    --------
    >>> round(exact_vmax1(1, 0.5, 0.5).flow, 12)   # (1 - sqrt(p)) / 2
    0.146446609407
    """
    if check_vmax(vmax) != 1:
        raise ParameterError(f"vmax must be 1 for the exact solution, got {vmax}")
    p = check_p(p, vmax=1, what="the exact vmax=1 solution")
    ordering = check_ordering(ordering)
    return map_densities(density, lambda c, _: (_point(p, c, ordering), None))


def correlation_length(p: float, density: float) -> float:
    """Return the correlation length ``xi`` of the occupation numbers for vmax = 1 (cells).

    ``<n_j n_(j+r)> - c^2 = c d lambda^r`` with ``lambda = lambda_- / lambda_+``, so
    ``xi = 1 / ln|lambda_+ / lambda_-|`` (``inf`` at p = 0, c = 1/2; 0 at c = 0 or 1).

    Parameters
    ----------
    p : float
        Braking probability in [0, 1].
    density : float
        Car density ``c`` in [0, 1].

    Returns
    -------
    float
        ``xi`` in cells, ``>= 0`` (``inf`` where ``|lambda| = 1``).

    Raises
    ------
    ParameterError
        If ``p`` or ``density`` is not a number in [0, 1].

    References
    ----------
    Sec. 4.3 (corrected sign of the printed ``xi^-1``).

    Examples
    --------
    >>> xi = correlation_length(1e-4, 0.5)   # ~ 1 / (2 sqrt(p))
    >>> round(xi, 3)
    49.998
    """
    p, c = check_p(p), check_density(density)
    if c in (0.0, 1.0):
        return 0.0
    y = pair_probabilities(p, c)["10"]
    return _xi(1.0 - y / (c * (1.0 - c)))


def _transfer(pair: dict[str, float], z: float) -> np.ndarray:
    rz = np.sqrt(z)
    return np.array([[pair["00"], rz * pair["01"]], [rz * pair["10"], z * pair["11"]]])


def correlation_function(
    p: float, density: float, distance, *, length: int | None = None
) -> np.ndarray | float:
    """Return the density-density correlation ``<n_j n_(j+r)>`` for vmax = 1.

    Parameters
    ----------
    p, density : float
        Braking probability and car density ``c``, each in [0, 1].
    distance : int or array of int
        ``r >= 0`` cells (the paper's ``<n_1 n_r>`` is ``distance = r - 1``).
    length : int, optional
        Ring length ``L``: evaluate the grand-canonical trace formula of Eq. (corrlength)
        (corrected: ``Tr(Q P~^(r-1) Q P~^(L-r-1)) / Tr P~^L``) with the fugacity solved so
        that ``<n_j> = c`` on that ring. Default: the infinite system, ``c^2 + c d lambda^r``.

    Returns
    -------
    float or ndarray
        Same shape as ``distance``.

    Raises
    ------
    ParameterError
        Invalid ``p`` or ``density``, a ``distance`` that is not integers ``>= 0`` (or not
        ``< length`` on a ring), or ``length < 2``.
    ConvergenceError
        If the fugacity of the finite ring is not found.

    References
    ----------
    Eqs. (corrdef)-(corrlength).
    """
    p, c = check_p(p), check_density(density)
    r = np.asarray(distance)
    if r.dtype.kind not in "iu" or np.any(r < 0):
        raise ParameterError(f"distance must be integers >= 0, got {distance!r}")
    if c in (0.0, 1.0):
        return np.full(r.shape, c)[()]
    pair = pair_probabilities(p, c)
    if length is None:
        lam = 1.0 - pair["10"] / (c * (1.0 - c))
        return (c * c + c * (1.0 - c) * lam ** r.astype(float))[()]
    length = check_int("length", length, low=2)
    if np.any(r >= length):
        raise ParameterError(f"distance must be < length={length}, got {distance!r}")
    occ = np.diag([0.0, 1.0])

    def density_of(z: float) -> float:
        t = _transfer(pair, z)
        t_l = np.linalg.matrix_power(t / np.max(np.abs(np.linalg.eigvalsh(t))), length)
        return float(np.trace(occ @ t_l) / np.trace(t_l))

    # Unknown log z; the infinite-system value z = d/c is the start.
    x, _ = solve(
        lambda x: np.array([density_of(float(np.exp(x[0]))) - c]),
        np.array([np.log((1.0 - c) / c)]),
        name="fugacity",
    )
    t = _transfer(pair, float(np.exp(x[0])))
    t = t / np.max(np.abs(np.linalg.eigvalsh(t)))  # avoid under/overflow of powers
    quad = occ @ t
    z_gc = np.trace(np.linalg.matrix_power(t, length))
    out = np.empty(r.shape)
    for idx, rr in np.ndenumerate(r):
        if rr == 0:
            out[idx] = np.trace(quad @ np.linalg.matrix_power(t, length - 1)) / z_gc
        else:
            out[idx] = (
                np.trace(
                    quad
                    @ np.linalg.matrix_power(t, rr - 1)
                    @ quad
                    @ np.linalg.matrix_power(t, length - rr - 1)
                )
                / z_gc
            )
    return out[()]
