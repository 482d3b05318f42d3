"""What the claims read: theory rows at the simulation densities, and only relaxed points.

Two rules keep a verdict honest about its data:

- The figures draw every theory on a fine density grid (``SweepSpec.curves``); the claims
  compare theory with simulation at the simulation densities, so :func:`claims_view`
  removes the curve-only theory rows before any claim reads a table.
- A simulation point whose flow drifts between the halves of its measurement by more than
  :data:`~nasch.observables.result.DRIFT_LIMIT` standard errors has not relaxed. A verdict
  must not rest on it: :func:`guard_relaxation` evaluates the claim again without such
  points, sweep by sweep, and where the row changes, the verdict becomes
  ``"not relaxed: ..."`` with the points and their drifts (the row computed with them
  stays, so a reader sees what it would have said).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pandas as pd

from ..figures import unrelaxed_mask
from ..observables.result import DRIFT_LIMIT
from ._compare import NOT_RELAXED, Claim
from ._data import ReportData

__all__ = ["DRIFT_COLUMN", "claims_view", "guard_relaxation", "unrelaxed"]

#: The drift check of a simulation row (sweep tables, :mod:`nasch.sweeps`).
DRIFT_COLUMN = "drift_flow"


def unrelaxed(table: pd.DataFrame) -> pd.Series:
    """Return a boolean mask of the simulation rows of ``table`` that failed the drift check.

    The rule is the one the figures ring them by (:func:`nasch.figures.unrelaxed_mask`).

    Parameters
    ----------
    table : DataFrame
        A sweep table.

    Returns
    -------
    Series of bool
        Aligned with ``table``'s index; all False when the table has no ``kind`` column.
    """
    if "kind" not in table.columns:
        return pd.Series(False, index=table.index)
    return pd.Series(unrelaxed_mask(table), index=table.index) & (table["kind"] == "simulate")


def _copy(data: ReportData, tables: dict[str, pd.DataFrame]) -> ReportData:
    return replace(data, tables=tables)


def claims_view(data: ReportData) -> ReportData:
    """Return ``data`` without the theory rows at each sweep's curve-only densities.

    Parameters
    ----------
    data : ReportData
        The report's data; ``data.curves`` names each sweep's curve-only densities.

    Returns
    -------
    ReportData
        A copy with new tables; simulation rows and the other theory rows are kept.
    """
    tables = {}
    for name, table in data.tables.items():
        curve = np.asarray(data.curves.get(name, ()), float)
        if curve.size and "density" in table.columns and "kind" in table.columns:
            c = table["density"].to_numpy(float)
            on_curve = np.isclose(c[:, None], curve[None, :], rtol=0, atol=1e-9).any(axis=1)
            table = table[~(on_curve & (table["kind"] != "simulate").to_numpy())]
        tables[name] = table
    return _copy(data, tables)


def _describe(table: pd.DataFrame, mask: pd.Series) -> str:
    rows = table[mask]
    parts = []
    for _, row in rows.iterrows():
        where = [f"{k}={row[k]:g}" for k in ("vmax", "p", "density") if k in row]
        parts.append(f"{', '.join(where)}: drift {row[DRIFT_COLUMN]:.1f} s.e.")
    return "; ".join(parts)


def guard_relaxation(evaluate: Callable[[ReportData], Claim], data: ReportData) -> Claim:
    """Evaluate a claim, marking its row when it depends on a point that failed the drift check.

    The result is ``evaluate(data)``, unless its row depends on a simulation point that
    failed the drift check: then the same row with the verdict
    ``"not relaxed: <sweep> <point>: drift z s.e. (limit 4 s.e.); with them: <verdict>"``
    (the limit is :data:`~nasch.observables.result.DRIFT_LIMIT`; several sweeps are joined
    by ``" | "``).

    A point counts when removing the unrelaxed points of its sweep changes the row (its
    numbers, its criterion text or its verdict); one the claim does not read changes
    nothing, so a claim is never marked for a point it does not use.

    Parameters
    ----------
    evaluate : callable
        The claim: ``ReportData -> Claim``, called once with ``data`` and once more per
        sweep that has unrelaxed points.
    data : ReportData
        The report's data.

    Returns
    -------
    Claim
        The claim's row, its verdict replaced as above where it rests on unrelaxed points.
    """
    claim = evaluate(data)
    used = []
    for name, table in data.tables.items():
        mask = unrelaxed(table)
        if not mask.any():
            continue
        without = _copy(data, {**data.tables, name: table[~mask]})
        if evaluate(without) != claim:
            used.append(f"{name} {_describe(table, mask)}")
    if not used:
        return claim
    return replace(
        claim,
        verdict=f"{NOT_RELAXED}: {' | '.join(used)} (limit {DRIFT_LIMIT:g} s.e.); "
        f"with them: {claim.verdict}",
    )
