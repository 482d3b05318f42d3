"""Correlation length of a density correlation that oscillates with a period.

For vmax > 1 near c = 1/(vmax+1) the cars order into the p = 0 pattern ``1..1..1..`` (period
vmax + 1 cells): C(r) is positive at r = k (vmax + 1) and changes sign in between, with a
shape inside the period that is not an exponential. The fit of ln|C(r)| over every r of
:func:`~nasch.observables.estimators.correlation_length` then measures that shape, not the
decay (at vmax = 5, p = 0.01 it returns no length at all). The decay is the envelope: the
peaks C(k P), k = 1, 2, ..., which fall off as exp(-k P / xi).
"""

from __future__ import annotations

import numpy as np

from ..estimates import Estimate

__all__ = ["envelope_correlation_length"]


def _fit_envelope(corr: np.ndarray, stderr: np.ndarray, period: int) -> tuple[float, int]:
    """Fit ``ln C(k period) = a - k period / xi``, weighted, and return ``(xi, r_last)``.

    The fit runs over the leading run of ``k >= 1`` with ``C > 3 se``; NaN and 0 with fewer
    than two such peaks.
    """
    r = np.arange(period, corr.shape[0], period)
    ok = np.isfinite(corr[r]) & (corr[r] > 3.0 * stderr[r])
    stop = int(np.argmin(ok)) if not ok.all() else r.size
    r = r[:stop]
    if r.size < 2:
        return float("nan"), 0
    c, se = corr[r], stderr[r]
    # polyfit's w multiplies the residuals: 1 / sd(ln C) = C / se.
    w = c / se if np.all(se > 0) else None
    slope = np.polyfit(r, np.log(c), 1, w=w)[0]
    return (float(-1.0 / slope), int(r[-1])) if slope < 0 else (float("nan"), 0)


def envelope_correlation_length(corr_samples: np.ndarray, period: int) -> tuple[Estimate, int]:
    """Estimate the decay length of the peaks of C(r) at multiples of ``period``.

    The estimate comes with its standard error.

    Parameters
    ----------
    corr_samples : ndarray, shape (samples, R + 1)
        Independent samples of C(r) = <n_j n_{j+r}> - c^2, r = 0..R (e.g. the mean C(r) of
        independent groups of replicas).
    period : int
        Period of the oscillation in cells (vmax + 1 at c = 1/(vmax + 1); 1 fits every r,
        which for a C(r) of one sign is the fit of ``correlation_length``).

    Returns
    -------
    xi : Estimate
        The fit to the sample mean; standard error the jackknife over samples (NaN with
        fewer than three samples or where a leave-one-out fit fails).
    r_last : int
        The largest distance in the fit (the fit range is ``period..r_last`` in steps of
        ``period``); 0 where no fit was possible.

    Raises
    ------
    ValueError
        If ``period < 1``.

    Examples
    --------
    >>> r = np.arange(31)
    >>> c = 0.1 * np.exp(-r / 6.0) * np.where(r % 3 == 0, 1.0, -0.5)
    >>> rng = np.random.default_rng(1)
    >>> xi, last = envelope_correlation_length(c + 1e-4 * rng.standard_normal((8, 31)), 3)
    >>> bool(abs(xi.value - 6.0) < 4 * xi.stderr), last
    (True, 30)
    """
    corr_samples = np.asarray(corr_samples, dtype=float)
    if period < 1:
        raise ValueError(f"period must be >= 1, got {period}")
    est = Estimate.from_samples(corr_samples, axis=0)
    value, last = _fit_envelope(np.asarray(est.value), np.asarray(est.stderr), period)
    k = corr_samples.shape[0]
    if k < 3 or not np.isfinite(value):
        return Estimate(value, float("nan")), last
    jack = []
    for i in range(k):
        rest = Estimate.from_samples(np.delete(corr_samples, i, axis=0), axis=0)
        jack.append(_fit_envelope(np.asarray(rest.value), np.asarray(rest.stderr), period)[0])
    jack = np.asarray(jack)
    if not np.all(np.isfinite(jack)):
        return Estimate(value, float("nan")), last
    se = float(np.sqrt((k - 1) / k * np.sum((jack - jack.mean()) ** 2)))
    return Estimate(value, se), last
