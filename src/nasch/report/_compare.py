"""Shared pieces of the claims: the row type, the verdict words and the comparisons.

Monte Carlo agreement uses ``K = 4`` standard errors for the maximum over all densities of a
figure (about 20 points: 4 s.e. keeps the chance of a false "does not hold" below 0.2 % per
claim for Gaussian errors). Systematic finite-size effects of the rings are O(1/length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..figures import select
from ._data import ReportData

__all__ = [
    "FAILS",
    "HOLDS",
    "NOT_RELAXED",
    "NOT_RESOLVED",
    "PARTLY",
    "Claim",
    "K",
    "dev",
    "fmt",
    "nanmax",
    "pair",
    "unresolved",
    "zscore",
]

K = 4.0
HOLDS, FAILS, PARTLY = "holds", "does not hold", "partly"
#: A claim whose verdict would rest on a simulation point that failed the drift check
#: (:func:`nasch.report._relaxed.guard_relaxation`), and one that says an approximation is
#: off where the simulation cannot tell it from exact (:func:`unresolved`).
NOT_RELAXED, NOT_RESOLVED = "not relaxed", "not resolved at this size"


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    section: str
    claim: str
    computed: str = ""
    numbers: str = ""
    verdict: str = ""


def fmt(x: float) -> str:
    """Format a number for a claim's text: three significant digits, or ``str`` if not finite.

    Parameters
    ----------
    x : float
        The number.

    Returns
    -------
    str
        ``f"{x:.3g}"``, or ``"nan"``, ``"inf"``, ``"-inf"`` for a value that is not finite.
    """
    return f"{x:.3g}" if np.isfinite(x) else str(x)


def pair(data: ReportData, sweep: str, kind: str, col: str = "flow", **where):
    """Return the simulation and theory values of ``col`` on their common densities.

    Densities are matched after rounding to 9 decimals.

    Parameters
    ----------
    data : ReportData
        The report's data.
    sweep : str
        Name of the sweep table.
    kind : str
        Theory kind of the rows compared with the simulation (``"exact"``, ``"mf"``, ...).
    col : str, default "flow"
        Column compared.
    **where
        Further column values that select the theory rows (``n=3``, ``ordering="R2341"``).

    Returns
    -------
    density, sim, sim_stderr, theory : ndarray
        The common densities, the simulated values, their standard errors (NaN where the
        table has no ``<col>_stderr`` column) and the theory values.

    Raises
    ------
    LookupError
        If the sweep did not run, or it has no such theory rows, no simulation rows, or
        either lacks ``col``.
    """
    table = data.table(sweep)
    sim = select(table, kind="simulate")
    th = select(table, kind=kind, **where)
    if sim.empty or th.empty or col not in th or col not in sim:
        raise LookupError(f"no {kind} {where or ''} or simulation {col} in sweep {sweep}")
    a = sim.set_index(sim["density"].round(9).rename("c"))
    b = th.set_index(th["density"].round(9).rename("c"))
    common = a.index.intersection(b.index)
    err = a.loc[common, f"{col}_stderr"] if f"{col}_stderr" in a else np.nan
    return (
        np.asarray(common, float),
        a.loc[common, col].to_numpy(float),
        np.asarray(err, float) * np.ones(len(common)),
        b.loc[common, col].to_numpy(float),
    )


def zscore(d, e) -> np.ndarray:
    """Return the deviations ``d`` in units of their standard errors ``e``: ``d / e``.

    A zero error means the value did not fluctuate in any sample (e.g. a probability that
    stayed 0): its true error is unknown, so the ratio is NaN (0 when ``d == 0``) and such
    points count only through ``|d|``. A NaN error gives NaN.

    Parameters
    ----------
    d, e : array_like
        Deviations and their standard errors, broadcast against each other.

    Returns
    -------
    ndarray
        The ratios, of the broadcast shape.
    """
    d, e = np.broadcast_arrays(np.asarray(d, float), np.asarray(e, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(e > 0, d / np.where(e > 0, e, 1.0), np.where(d == 0, 0.0, np.nan))
    return np.where(np.isnan(e), np.nan, z)


def nanmax(x) -> float:
    """Return the largest value of ``x`` ignoring NaNs; NaN (no warning) if all are NaN.

    Parameters
    ----------
    x : array_like
        Values.

    Returns
    -------
    float
        The maximum over the values that are not NaN, or NaN when there are none.
    """
    x = np.asarray(x, float)
    return float(np.nanmax(x)) if (~np.isnan(x)).any() else np.nan


def dev(data, sweep, kind, col="flow", **where) -> tuple[float, float]:
    """Return the largest deviation of a theory from the simulation over the densities.

    Parameters
    ----------
    data : ReportData
        The report's data.
    sweep, kind, col, **where
        As for :func:`pair`.

    Returns
    -------
    dev : float
        Max ``|sim - theory|`` over the common densities.
    z : float
        Max ``|sim - theory| / stderr`` over them (:func:`zscore`, :func:`nanmax`).

    Raises
    ------
    LookupError
        As :func:`pair`.
    """
    _, s, e, t = pair(data, sweep, kind, col, **where)
    d = np.abs(s - t)
    return float(d.max()), nanmax(zscore(d, e))


def unresolved(d, e, *, k: float = K, floor: float = 0.0, floor_name: str = "") -> str | None:
    """Return the verdict for "the approximation is not exact" where the data cannot show it.

    The difference is resolved where ``|d| > max(k e, floor)`` at one point at least; then
    ``None``. Otherwise the simulation of this size cannot tell the approximation from
    exact, and the verdict says so at the point closest to being resolved:
    ``"not resolved at this size: |Δ| = 0.0012 < 4 s.e. = 0.0016"``. A point with a zero
    error (a value that never fluctuated) is resolved by any nonzero ``|d|`` above ``floor``.
    Points where ``|d|`` or the bound is not finite are ignored; with none left the result
    is ``None``.

    Parameters
    ----------
    d : array_like
        The differences approximation - simulation (their magnitude is used).
    e : array_like
        Their standard errors (one per point).
    k : float, default K
        Standard errors a resolved difference must exceed.
    floor : float, default 0.0
        A bound on systematic effects (such as ``1/L``) a resolved difference must exceed too.
    floor_name : str, default ""
        The name of ``floor`` in the verdict, used where it is the larger bound.

    Returns
    -------
    str or None
        ``None`` where resolved, else the ``"not resolved at this size: ..."`` verdict.
    """
    d, e = np.broadcast_arrays(np.abs(np.asarray(d, float)), np.asarray(e, float))
    bound = np.maximum(k * e, floor)
    ok = np.isfinite(d) & np.isfinite(bound)
    if not ok.any() or np.any(d[ok] > bound[ok]):
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        closeness = np.where(bound > 0, d / np.where(bound > 0, bound, 1.0), 0.0)
    i = int(np.flatnonzero(ok)[np.argmax(closeness[ok])])
    name = floor_name if floor > k * e[i] and floor_name else f"{k:g} s.e."
    return f"{NOT_RESOLVED}: |Δ| = {fmt(d[i])} < {name} = {fmt(bound[i])}"
