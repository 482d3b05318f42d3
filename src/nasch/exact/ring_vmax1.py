r"""vmax = 1 on a finite ring of any size, exactly.

The stationary measure
----------------------
For ``vmax = 1`` the rules reduce to "a car with a non-empty cell in front moves with
probability ``q = 1 - p``"; the velocity (ordering R1234) only records whether the car moved.
Let gap ``d_i`` lie in front of car ``i`` and ``v_{i+1}`` be the velocity of the car ahead of
that gap. On a ring of ``L`` cells with ``N`` cars the stationary probability of a
configuration is the product over gaps

.. math::  P(d, v) \propto \prod_{i=1}^N \varphi(d_i, v_{i+1}),\qquad
           \varphi(d, 0) = p,\quad \varphi(0, 1) = 0,\quad \varphi(d \ge 1, 1) = q .

So given the gaps, the car ahead of a non-zero gap has moved with probability ``q``
independently of everything else, the car ahead of a zero gap has not (the Garden-of-Eden
rule of Sec. 3.4), and the gaps alone are distributed as ``prod_i h(d_i)`` with
``h(0) = p``, ``h(n >= 1) = 1``, restricted to ``sum_i d_i = L - N``. This product form was
found by fitting candidate forms to :func:`nasch.exact.exact_stationary` on small rings;
the tests check it against the enumeration on every small ring tried. The canonical
constraint makes the gaps dependent: on a finite ring the gap distribution is not the
geometric law of Eq. (gapdist) but

.. math::  P_n = h(n)\, Z_{N-1}(M - n) / Z_N(M),\qquad
           Z_K(m) = [x^m] \Big(\frac{p + q x}{1 - x}\Big)^K ,\quad M = L - N,

and the flow is ``f = q (N / L) (1 - P_0)``. The coefficients follow from
``(p + q x)(1 - x) G' = K G`` (``G`` the generating function): a three-term recurrence,
evaluated here in exact integer arithmetic (``p = a / b``), so the results are exact
rationals, converted to floats only at the end (correctly rounded).

References
----------
Eq. (v1flow) and Eq. (gapdist) of the paper (the limit ``L -> infinity``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from numbers import Rational, Real
from typing import Any

import numpy as np
import scipy.signal

from .._limits import check_count, check_memory
from .._results import StationaryResult
from ..params import (
    ParameterError,
    Params,
    check_bool,
    check_density,
    check_int,
    check_int_array,
    check_ordering,
    check_p,
)

#: Longest headway distribution returned (``L - N + 1`` entries); larger rings give ``None``
#: and the flow from two sums in logarithms (:func:`_p_zero_log`).
MAX_HEADWAYS = 10**6
#: Longest exact-rational distribution (the recurrence's integers grow with every entry).
MAX_FRACTION_HEADWAYS = 10**5
#: Largest ``K * M`` convolved directly; above it, by FFT.
DIRECT_WORK = 10**8

__all__ = [
    "MAX_HEADWAYS",
    "RingVmax1Result",
    "finite_size_deviation",
    "flow_infinite",
    "ring_vmax1",
    "stationary_weight",
]


@dataclass(frozen=True)
class RingVmax1Result(StationaryResult):
    """Closed-form stationary state of a ``vmax = 1`` ring.

    Attributes
    ----------
    params : Params
        The ring: ``vmax = 1``, ``p``, ``length`` ``L`` and ``cars`` ``N``.
    flow : float or Fraction
        Cars passing a bond per step, ``q (N / L) (1 - P_0)``.
    mean_velocity : float or Fraction
        ``g[1] = flow / density``.
    g : list, length 2
        Probability that a car moves 0 or 1 cells in a step.
    velocity_distribution : list, length 2
        In the ``ordering`` asked for (R2341: every car has velocity 1 after R1).
    headway_distribution : list, length L - N + 1, or None
        ``P_n``, the probability that a car has ``n`` empty cells in front; ``None`` for a
        ring with more than ``MAX_HEADWAYS`` (10^6) possible headways.
    ordering : str
        ``"R1234"`` or ``"R2341"``: the observation time of ``velocity_distribution``.
    seconds : float
        Wall time.
    """

    params: Params
    flow: float | Fraction
    mean_velocity: float | Fraction
    g: list
    velocity_distribution: list
    headway_distribution: list | None
    ordering: str
    seconds: float

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict (simulator key names); a Fraction is written as ``"a/b"``.

        Returns
        -------
        dict
            The parameters' own keys and every field, numbers as floats or ``"a/b"`` strings.
        """

        def num(x):
            return str(x) if isinstance(x, Fraction) else float(x)

        return {
            "method": "exact-vmax1",
            **self.params.to_dict(),
            "ordering": self.ordering,
            "flow": num(self.flow),
            "mean_velocity": num(self.mean_velocity),
            "g": [num(x) for x in self.g],
            "velocity_distribution": [num(x) for x in self.velocity_distribution],
            "headway_distribution": None
            if self.headway_distribution is None
            else [num(x) for x in self.headway_distribution],
            "seconds": float(self.seconds),
        }


def _as_fraction(p: object) -> Fraction:
    """Return ``p`` as an exact rational in (0, 1); a float is read as the decimal it prints as."""
    if isinstance(p, bool) or not isinstance(p, Real):
        raise ParameterError(f"p must be a number in (0, 1) for the vmax=1 closed form, got {p!r}")
    frac = Fraction(p) if isinstance(p, Rational) else Fraction(repr(float(p)))
    if not 0 < frac < 1:
        raise ParameterError(
            f"p must be in (0, 1) for the vmax=1 closed form, got {float(frac)}; at p=0 and "
            "p=1 the stationary state depends on the start (use exact_stationary with initial)"
        )
    return frac


def stationary_weight(gaps: np.ndarray, velocities: np.ndarray, p: float | Fraction):
    """Return the unnormalised stationary weight ``prod_i phi(d_i, v_{i+1})`` of one configuration.

    Parameters
    ----------
    gaps, velocities : array of int, shape (N,)
        Gap in front of car ``i`` and its velocity (ordering R1234), cars in road order.
    p : float or Fraction
        Braking probability in [0, 1].

    Returns
    -------
    float or Fraction
        Of the same type as ``p``; 0 for a Garden-of-Eden configuration.

    Raises
    ------
    ParameterError
        If ``p`` is not in [0, 1], ``gaps`` and ``velocities`` are not integer arrays of one
        length, a gap is negative or a velocity is not 0 or 1.

    Examples
    --------
    >>> from fractions import Fraction
    >>> stationary_weight([1, 0], [1, 0], Fraction(1, 4))  # phi(1, 0) * phi(0, 1)
    Fraction(0, 1)
    """
    if not isinstance(p, Fraction):
        p = check_p(p)
    elif not 0 <= p <= 1:
        raise ParameterError(f"p must be a number in [0, 1], got {p}")
    gaps, velocities = check_int_array("gaps", gaps), check_int_array("velocities", velocities)
    if gaps.shape != velocities.shape:
        raise ParameterError(
            f"gaps and velocities must have the same length, got {gaps.size} and {velocities.size}"
        )
    if gaps.size and (gaps.min() < 0 or velocities.min() < 0 or velocities.max() > 1):
        raise ParameterError(
            f"gaps must be >= 0 and velocities in [0, 1] (vmax=1), got {gaps.tolist()} and "
            f"{velocities.tolist()}"
        )
    q = 1 - p
    weight = p**0
    for d, v_ahead in zip(np.asarray(gaps).tolist(), np.roll(velocities, -1).tolist(), strict=True):
        weight *= p if v_ahead == 0 else (q if d >= 1 else 0 * p)
    return weight


def _coefficients(k: int, m_max: int, a: int, b: int) -> list[int]:
    """Return ``c_m = [x^m] (a + c x)^k (1 - x)^(-k)`` for ``m = 0..m_max`` (``c = b - a``).

    From ``(a + c x)(1 - x) G' = k b G``:
    ``a (m + 1) c_{m+1} = (k b - (c - a) m) c_m + c (m - 1) c_{m-1}``; the division is exact.
    """
    c = b - a
    out = [a**k]
    prev, cur = 0, out[0]
    for m in range(m_max):
        num = (k * b - (c - a) * m) * cur + c * (m - 1) * prev
        nxt, rem = divmod(num, a * (m + 1))
        assert rem == 0, "the coefficient recurrence must divide exactly"
        out.append(nxt)
        prev, cur = cur, nxt
    return out


def ring_vmax1(
    p: float | Fraction,
    *,
    length: int,
    cars: int,
    fraction: bool = False,
    ordering: str = "R1234",
) -> RingVmax1Result:
    """Compute the exact flow and headway distribution of a ``vmax = 1`` ring of any size.

    Parameters
    ----------
    p : float or Fraction
        Braking probability in (0, 1). With ``fraction=True`` a float is read as the decimal
        it prints as (``0.1`` means 1/10); the exact arithmetic is cheap for short decimals
        and slow for long ones (``0.1 + 0.2``), so pass a ``Fraction`` there.
    length, cars : int
        ``L >= 1`` and ``1 <= N <= L``.
    fraction : bool, default False
        Return ``fractions.Fraction`` values instead of floats.
    ordering : {"R1234", "R2341"}
        Observation time of ``velocity_distribution`` (R2341: every car has velocity 1).

    Returns
    -------
    RingVmax1Result
        The closed form, as floats or (``fraction=True``) exact rationals.

    Raises
    ------
    ParameterError
        Invalid ``p`` (also 0 or 1: the stationary state then depends on the start),
        ``length``, ``cars`` (also 0), ``fraction`` or ``ordering``; with ``fraction=True``
        more headways than the exact rationals allow, else a ring whose arrays do not fit
        in memory.

    References
    ----------
    Eq. (v1flow), Eq. (gapdist) (their ``L -> infinity`` limits).

    Examples
    --------
    >>> ring_vmax1(0.5, length=4, cars=2, fraction=True).flow
    Fraction(3, 16)
    """
    start = time.perf_counter()
    pf = _as_fraction(p)
    fraction = check_bool("fraction", fraction)
    params = Params(vmax=1, p=float(pf), length=length, cars=cars)
    ordering = check_ordering(ordering)
    if params.cars == 0:
        raise ParameterError("cars must be an integer >= 1, got 0")
    n, m = params.cars, params.length - params.cars
    if fraction:
        # The exact recurrence runs over every headway with integers of ~N log L digits.
        check_count("headways (L - N + 1) of the exact rationals", m + 1, MAX_FRACTION_HEADWAYS)
        headway = _headway_exact(n, m, pf)
        g1 = (1 - pf) * (1 - headway[0])
        flow = g1 * Fraction(n, params.length)
        g = [1 - g1, g1]
        vel = g if ordering == "R1234" else [Fraction(0), Fraction(1)]
    else:
        pflt = params.p if isinstance(p, float) else float(pf)
        if m + 1 <= MAX_HEADWAYS:
            # Arrays of K + M floats and their convolution (a few copies each).
            check_memory(f"the closed form for length={params.length}", 64.0 * (n + m))
            headway = _headway_float(n, m, pflt).tolist()
            p_zero = headway[0]
        else:
            headway, p_zero = None, _p_zero_log(n, m, pflt)
        g1 = (1.0 - pflt) * (1.0 - p_zero)
        flow = g1 * n / params.length
        g = [1.0 - g1, g1]
        vel = g if ordering == "R1234" else [0.0, 1.0]
    return RingVmax1Result(
        params=params,
        flow=flow,
        mean_velocity=g1,
        g=g,
        velocity_distribution=vel,
        headway_distribution=headway,
        ordering=ordering,
        seconds=time.perf_counter() - start,
    )


def _headway_exact(n: int, m: int, p: Fraction) -> list[Fraction]:
    """``P_k = h(k) Z_{N-1}(M - k) / Z_N(M)`` in exact integer arithmetic."""
    a, b = p.numerator, p.denominator
    coef = _coefficients(n - 1, m, a, b)
    # h scaled by b: H(0) = a, H(k >= 1) = b; the scale cancels in the ratio.
    weights = [(a if k == 0 else b) * coef[m - k] for k in range(m + 1)]
    total = sum(weights)
    return [Fraction(w, total) for w in weights]


def _headway_float(n: int, m: int, p: float) -> np.ndarray:
    """Compute the same in floating point, without huge numbers, for any ``p`` in (0, 1).

    With a tilt ``t`` in (0, 1), ``t^m Z_K(m)`` is proportional to ``P(X + Y = m)`` for
    independent ``X ~ Binomial(K, s)``, ``s = q t / (p + q t)``, and ``Y ~ NegBin(K, t)``
    (expand ``((p + q t x)/(1 - t x))^K``), so ``P_k`` is proportional to
    ``h(k) t^k P(X + Y = M - k)`` for every ``t``. ``t`` is chosen so that
    ``E[X + Y] = M``: the convolution of the two mass functions is then largest near
    ``M - k`` for the small ``k`` that carry the mass, and nothing overflows.
    """
    k_cars = n - 1
    if m == 0:
        return np.ones(1)
    if k_cars == 0:
        out = np.zeros(m + 1)
        out[m] = 1.0
        return out
    q = 1.0 - p
    lo, hi = 0.0, 1.0
    for _ in range(200):  # bisection: the mean of X + Y grows with t
        t = 0.5 * (lo + hi)
        if k_cars * (q * t / (p + q * t) + t / (1.0 - t)) > m:
            hi = t
        else:
            lo = t
    t = 0.5 * (lo + hi)
    s = q * t / (p + q * t)
    j = np.arange(k_cars, dtype=np.float64)
    binom = _unnormalised(np.log(k_cars - j) - np.log(j + 1) + math.log(s / (1.0 - s)))
    r = np.arange(m, dtype=np.float64)
    negbin = _unnormalised(np.log(r + k_cars) - np.log(r + 1) + math.log(t))
    if binom.size * negbin.size <= DIRECT_WORK:
        conv = np.convolve(binom, negbin)[: m + 1]
    else:
        # Direct convolution is O(K M); the FFT's absolute error (~1e-16 of the largest
        # term) is far below the headway probabilities that carry the mass.
        conv = np.clip(scipy.signal.fftconvolve(binom, negbin)[: m + 1], 0.0, None)
    k = np.arange(m + 1)
    with np.errstate(divide="ignore"):
        logw = np.where(k == 0, math.log(p), 0.0) + k * math.log(t) + np.log(conv[m - k])
    w = np.exp(logw - logw.max())
    return w / w.sum()


def _p_zero_log(n: int, m: int, p: float) -> float:
    """``P_0 = p Z_{N-1}(M) / Z_N(M)`` for rings too large for the whole distribution.

    With ``K = N - 1``: ``Z_K(M) = p^K C(M + K - 1, K - 1) S(K, K, M)`` and
    ``C(M + K - 1, K - 1) / C(M + K, K) = K / (M + K)``, so
    ``P_0 = K / (M + K) * S(K, K, M) / S(N, N, M)``, where ``S(K, R, m)`` is the sum over
    ``j`` of the terms ``C(K, j) (q/p)^j C(m - j + R - 1, R - 1) / C(m + R - 1, R - 1)``
    (the expansion of ``(p + q x)^K (1 - x)^-R``) divided by its first. Every term is a
    product of ratios near 1, summed in logarithms: no huge binomial is ever formed, and
    the work is ``min(N, M)`` terms in chunks of bounded memory.
    """
    if n == 1:
        return 1.0 if m == 0 else 0.0
    k = n - 1
    return k / (m + k) * math.exp(_log_sum(k, k, m, p) - _log_sum(n, n, m, p))


def _log_sum(k: int, r: int, m: int, p: float, chunk: int = 2**20) -> float:
    """``log S(K, R, m)`` (see :func:`_p_zero_log`), streamed over ``j`` in chunks."""
    log_odds = math.log((1.0 - p) / p)
    top = min(k, m)
    offset, best, total = 0.0, 0.0, 1.0  # log of term j, the largest log, the scaled sum
    for lo in range(0, top, chunk):
        i = np.arange(lo, min(lo + chunk, top), dtype=np.float64)
        ratios = np.log((k - i) / (i + 1.0)) + log_odds - np.log1p((r - 1.0) / (m - i))
        logs = offset + np.cumsum(ratios)
        offset = float(logs[-1])
        peak = float(logs.max())
        if peak > best:
            total *= math.exp(best - peak)
            best = peak
        total += float(np.exp(logs - best).sum())
    return best + math.log(total)


def _unnormalised(log_ratio: np.ndarray) -> np.ndarray:
    """Return a mass function up to a constant from ``log(f[i + 1] / f[i])``, 1 at its mode.

    The logarithms are summed outward from the mode, so the large terms carry only the
    rounding of a few short sums (summing from one end would add ``eps * |log f|``).
    """
    mode = int(np.argmax(log_ratio < 0)) if np.any(log_ratio < 0) else len(log_ratio)
    logf = np.zeros(len(log_ratio) + 1)
    logf[mode + 1 :] = np.cumsum(log_ratio[mode:])
    logf[:mode] = -np.cumsum(log_ratio[:mode][::-1])[::-1]
    return np.exp(logf)


def flow_infinite(p: float, density: float) -> float:
    """Return the flow of the infinite ring, ``(1 - sqrt(1 - 4 q c (1 - c))) / 2``: Eq. (v1flow).

    Parameters
    ----------
    p : float
        Braking probability in [0, 1].
    density : float
        In [0, 1].

    Returns
    -------
    float
        Cars passing a bond per step.

    Raises
    ------
    ParameterError
        If ``p`` or ``density`` is not a number in [0, 1].

    Examples
    --------
    >>> flow_infinite(0.0, 0.5)
    0.5
    """
    p, density = check_p(p), check_density(density)
    q = 1.0 - p
    return 0.5 * (1.0 - math.sqrt(1.0 - 4.0 * q * density * (1.0 - density)))


def finite_size_deviation(p: float, density: float, lengths) -> np.ndarray:
    """Return ``f(L) - f(infinity)`` at the density ``N / L`` actually realised, ``N = round(c L)``.

    Parameters
    ----------
    p : float
        Braking probability in (0, 1) (the finite ring's closed form, :func:`ring_vmax1`).
    density : float
        Car density ``c`` in [0, 1]; each ring holds ``N = max(1, round(c L))`` cars.
    lengths : sequence of int
        Ring lengths ``L >= 1``.

    Returns
    -------
    ndarray of float64, shape (len(lengths),)
        The flow of each finite ring minus :func:`flow_infinite` at its own ``N / L``.

    Raises
    ------
    ParameterError
        Invalid ``p`` or ``density``, or ``lengths`` not a sequence of integers ``>= 1``.
    """
    p, density = check_p(p), check_density(density)
    if isinstance(lengths, str) or not hasattr(lengths, "__iter__"):
        raise ParameterError(f"lengths must be a sequence of integers >= 1, got {lengths!r}")
    out = []
    for length in lengths:
        length = check_int("lengths", length, low=1)
        cars = max(1, round(density * length))
        exact = ring_vmax1(p, length=length, cars=cars).flow
        out.append(exact - flow_infinite(p, cars / length))
    return np.array(out, dtype=np.float64)
