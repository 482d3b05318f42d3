"""Sec. 4.3's correlation length at c = 1/(vmax+1): its table and its slope.

The points are the sweeps' kind ``xi_envelope`` (:mod:`nasch.sweeps._correlation`: groups
of simulations, the package's fit and the envelope of the peaks, jackknife errors over the
groups); here the table the claims and the figure read, and the weighted log-log slope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .._results import column
from ..figures import select
from ..observables.result import DRIFT_LIMIT
from ..sweeps import XI_ENV, XI_KIND
from ._data import ReportData

__all__ = [
    "XI_ENV",
    "XI_FIT_PMAX",
    "Slope",
    "fit_rows",
    "loglog_slope",
    "weighted_slope",
    "xi_rows",
]

XI = column("correlation_length")
#: The fit range of the slopes: p <= 0.02, where the exact vmax = 1 local slope
#: d ln xi / d ln p = -sqrt(p) / (2 (1 - p) artanh sqrt(p)) is within 0.007 of -1/2.
XI_FIT_PMAX = 0.02


@dataclass(frozen=True)
class Slope:
    """A weighted least-squares line ``y = intercept + slope x``.

    The slope, its standard error from the given point errors, chi^2, the degrees of
    freedom and the intercept.
    """

    slope: float
    stderr: float
    chi2: float
    dof: int
    intercept: float


def weighted_slope(x, y, sigma) -> Slope:
    """Weighted least-squares slope of ``y`` against ``x`` with known errors ``sigma``.

    The standard error is ``sqrt((X^T W X)^-1)_11`` with ``W = diag(sigma^-2)``: it comes
    from the points' errors alone (not scaled by chi^2, which is reported beside it, so that
    a poor fit shows as a large chi^2/dof rather than a larger error bar).

    Parameters
    ----------
    x, y : array_like
        The points.
    sigma : array_like
        The standard error of each ``y``.

    Returns
    -------
    Slope
        The fit; ``dof`` is the number of points minus 2.

    Raises
    ------
    ValueError
        If there are fewer than two distinct ``x`` values, or an error is not positive and
        finite.

    Examples
    --------
    >>> s = weighted_slope([0.0, 1.0, 2.0], [1.0, 0.5, 0.0], [0.1, 0.1, 0.1])
    >>> round(s.slope, 12), round(s.stderr, 6), s.dof
    (-0.5, 0.070711, 1)
    """
    x, y, sigma = (np.asarray(a, dtype=float) for a in (x, y, sigma))
    if x.size < 2 or np.ptp(x) == 0:
        raise ValueError("a slope needs two distinct x values")
    if not np.all(np.isfinite(sigma) & (sigma > 0)):
        raise ValueError("every point needs a positive finite error")
    w = sigma**-2
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx**2
    slope = (sw * sxy - sx * sy) / det
    intercept = (sy - slope * sx) / sw
    chi2 = float((w * (y - intercept - slope * x) ** 2).sum())
    return Slope(float(slope), float(np.sqrt(sw / det)), chi2, int(x.size - 2), float(intercept))


def xi_rows(data: ReportData, vmax: int) -> pd.DataFrame:
    """Return the rows of the ``xi_vmax`` sweep at ``vmax``, sorted by p.

    With ``relaxed`` (every group's flow drift within the drift limit) and
    ``xi``/``xi_stderr``: the envelope estimate for vmax > 1; for vmax = 1 the package's fit
    over every r, whose |C(r)| is one exponential there (the envelope uses only even r and
    loses p = 0.5, where C(4) is not resolved).

    Parameters
    ----------
    data : ReportData
        The report's data.
    vmax : int
        Maximum velocity.

    Returns
    -------
    DataFrame
        The rows, with a fresh index.

    Raises
    ------
    LookupError
        If the sweep did not run or has no point at ``vmax``.
    """
    t = select(data.table("xi_vmax"), kind=XI_KIND, vmax=vmax).sort_values("p")
    if t.empty:
        raise LookupError(f"no correlation-length points at vmax={vmax}")
    stem = XI if vmax == 1 else XI_ENV
    t = t.assign(
        xi=t[stem],
        xi_stderr=t[f"{stem}_stderr"],
        relaxed=np.abs(t["drift_flow"].to_numpy(float)) <= DRIFT_LIMIT,
    )
    return t.reset_index(drop=True)


def fit_rows(rows: pd.DataFrame) -> pd.DataFrame:
    """Return the rows a slope is fitted to.

    Those with p <= :data:`XI_FIT_PMAX`, relaxed, with a finite positive xi and error.

    Parameters
    ----------
    rows : DataFrame
        Rows of :func:`xi_rows`.

    Returns
    -------
    DataFrame
        The selected rows.
    """
    ok = (
        (rows["p"] <= XI_FIT_PMAX + 1e-12)
        & rows["relaxed"]
        & np.isfinite(rows["xi"])
        & (rows["xi"] > 0)
        & np.isfinite(rows["xi_stderr"])
        & (rows["xi_stderr"] > 0)
    )
    return rows[ok]


def loglog_slope(rows: pd.DataFrame) -> Slope:
    """Fit the weighted slope of ln xi against ln p over ``rows`` (error of ln xi: se / xi).

    Parameters
    ----------
    rows : DataFrame
        Rows with ``p``, ``xi`` and ``xi_stderr`` (:func:`fit_rows`).

    Returns
    -------
    Slope
        The fit (:func:`weighted_slope`).

    Raises
    ------
    ValueError
        As :func:`weighted_slope` (fewer than two distinct p, an error not positive).
    """
    return weighted_slope(np.log(rows["p"]), np.log(rows["xi"]), rows["xi_stderr"] / rows["xi"])


def xi_fits(data: ReportData, vmaxes=(1, 2, 5)) -> pd.DataFrame:
    """Fit the slope of every vmax with points in the fit range.

    Parameters
    ----------
    data : ReportData
        The report's data.
    vmaxes : iterable of int, default (1, 2, 5)
        Maximum velocities.

    Returns
    -------
    DataFrame
        One row per vmax: ``vmax``, ``slope``, ``stderr``, ``chi2``, ``dof``,
        ``intercept``, the fit range ``p_min``, ``p_max`` and ``points``; a vmax without
        rows or without two distinct p in the fit range is left out.
    """
    out = []
    for vmax in vmaxes:
        try:
            rows = fit_rows(xi_rows(data, vmax))
        except LookupError:
            continue
        if rows["p"].nunique() < 2:
            continue
        s = loglog_slope(rows)
        out.append(dict(vmax=vmax, slope=s.slope, stderr=s.stderr, chi2=s.chi2, dof=s.dof,
                        intercept=s.intercept, p_min=rows["p"].min(), p_max=rows["p"].max(),
                        points=len(rows)))  # fmt: skip
    return pd.DataFrame(out)
