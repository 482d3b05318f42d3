"""Claims about the update scheme: parallel vs random-sequential (Secs. 3.1, 3.4, 4.1).

Both read the sweep ``update``: simulations at vmax = 1 and 2, p = 1/2, under both updates on
rings of the report's size, and the MF, pMF and exact flows at the same densities.

Exactness is judged against the exact flow of the simulated ring, not of the infinite one:
at vmax = 1 the random-sequential stationary measure is uniform over the ring's
configurations, so ``f_L = (1 - p) N (L - N) / (L (L - 1))`` (mean field times ``L/(L-1)``;
the tests check it against :func:`nasch.exact.exact_stationary`), and under parallel update
:func:`nasch.exact.ring_vmax1` gives it for any ring. A theory is "not exact" where it
differs from the simulation by more than ``K`` standard errors and by more than ``1/L``, a
bound on the ring's finite-size effects (which are ``O(f/L)``, ``f <= 1``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..exact.ring_vmax1 import ring_vmax1
from ..figures import select
from ._compare import FAILS, HOLDS, NOT_RESOLVED, Claim, K, fmt, nanmax, unresolved, zscore
from ._data import ReportData

__all__ = ["c_update_mf_vmax2", "c_update_vmax1", "ring_flow_random_sequential", "sims"]

SWEEP = "update"
PARALLEL, RANDOM_SEQUENTIAL = "parallel", "random-sequential"


def ring_flow_random_sequential(p: float, length: int, cars) -> np.ndarray:
    """Return the exact vmax = 1 flow per step (N elementary updates) of a random-sequential ring.

    ``(1 - p) N (L - N) / (L (L - 1))``: the stationary measure is uniform.

    Parameters
    ----------
    p : float
        Braking probability.
    length : int
        Ring length L.
    cars : int or array_like of int
        Number of cars N.

    Returns
    -------
    ndarray
        The flow per number of cars.
    """
    n = np.asarray(cars, float)
    return (1 - p) * n * (length - n) / (length * (length - 1))


def sims(table: pd.DataFrame, vmax: int, update: str) -> pd.DataFrame:
    """Return the simulation rows of one vmax and update, indexed by density.

    Parallel rows have no ``update`` value: it is the default, left out of their points.

    Parameters
    ----------
    table : DataFrame
        The sweep ``update``.
    vmax : int
        Maximum velocity.
    update : {"parallel", "random-sequential"}
        The update scheme.

    Returns
    -------
    DataFrame
        The rows, indexed by density rounded to 9 decimals (index name ``c``).

    Raises
    ------
    LookupError
        If there is no such row.
    """
    rows = select(table, kind="simulate", vmax=vmax)
    if "update" in rows.columns:
        scheme = rows["update"].fillna(PARALLEL)
    else:
        scheme = pd.Series(PARALLEL, index=rows.index)
    rows = rows[scheme == update]
    if rows.empty:
        raise LookupError(f"no {update} simulation at vmax={vmax} in sweep {SWEEP}")
    return rows.set_index(rows["density"].round(9).rename("c"))


def _theory(table: pd.DataFrame, kind: str, vmax: int, at: pd.Index) -> np.ndarray:
    rows = select(table, kind=kind, vmax=vmax)
    rows = rows.set_index(rows["density"].round(9).rename("c"))["flow"]
    missing = at.difference(rows.index)
    if len(missing):
        raise LookupError(f"no {kind} flow at vmax={vmax}, c={missing[0]:g} in sweep {SWEEP}")
    return rows.loc[at].to_numpy(float)


def _ring(rows: pd.DataFrame) -> tuple[int, np.ndarray]:
    """Ring length and car numbers of simulation rows (all on one ring length)."""
    length = int(rows["length"].iloc[0])
    used = rows["density_used"] if "density_used" in rows else rows.index.to_series()
    return length, np.rint(np.asarray(used, float) * length).astype(int)


def _unresolved(d: np.ndarray, err, length: int) -> str | None:
    """Return ``None`` where resolved as different, else the "not resolved at this size" verdict.

    Resolved: beyond K s.e. and beyond 1/L at one density at least.
    """
    return unresolved(d, np.asarray(err, float), floor=1.0 / length, floor_name="1/L")


def c_update_vmax1(data: ReportData) -> Claim:
    """Evaluate Secs. 3.1, 3.4, 4.1: vmax=1 MF is exact under random-sequential update.

    And pMF under parallel update: the correlations come from the parallel update. Judged
    against the exact flow of the simulated ring (module docstring); criterion: |f_sim -
    f_exact| <= K standard errors under both updates, and MF off under parallel update (> K s.e.
    and > 1/L at some density; else "not resolved at this size").

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``update``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks a simulation, MF or pMF flow
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table(SWEEP)
    p = float(table["p"].iloc[0])
    rs, par = sims(table, 1, RANDOM_SEQUENTIAL), sims(table, 1, PARALLEL)
    length, cars = _ring(rs)
    f_l = ring_flow_random_sequential(p, length, cars)
    d_rs = np.abs(rs["flow"].to_numpy(float) - f_l)
    z_rs = nanmax(zscore(d_rs, rs["flow_stderr"]))
    d_rs_mf = np.abs(rs["flow"].to_numpy(float) - _theory(table, "mf", 1, rs.index))
    z_rs_mf = nanmax(zscore(d_rs_mf, rs["flow_stderr"]))

    length_p, cars_p = _ring(par)
    f_par = par["flow"].to_numpy(float)
    ring = np.array([ring_vmax1(p, length=length_p, cars=int(n)).flow for n in cars_p])
    d_par = np.abs(f_par - ring)
    z_par = nanmax(zscore(d_par, par["flow_stderr"]))
    d_pmf = np.abs(f_par - _theory(table, "pmf", 1, par.index))
    z_pmf = nanmax(zscore(d_pmf, par["flow_stderr"]))
    d_mf = np.abs(f_par - _theory(table, "mf", 1, par.index))
    zs_mf = zscore(d_mf, par["flow_stderr"])
    mf_unres = _unresolved(d_mf, par["flow_stderr"], length_p)

    exact = z_rs <= K and z_par <= K
    verdict = (mf_unres or HOLDS) if exact else FAILS
    numbers = (
        f"random-sequential ({len(rs)} densities): vs f_L max|Δf| = {fmt(d_rs.max())} = "
        f"{fmt(z_rs)} s.e. (vs MF, L→∞: {fmt(z_rs_mf)} s.e.); parallel ({len(par)} "
        f"densities): vs exact ring max|Δf| = {fmt(d_par.max())} = {fmt(z_par)} s.e. (vs pMF, "
        f"L→∞: {fmt(z_pmf)} s.e.); parallel vs MF: max|Δf| = {fmt(d_mf.max())} = "
        f"{fmt(nanmax(zs_mf))} s.e."
    )
    return Claim(
        "3.1, 3.4, 4.1",
        "For vmax=1 MF is exact under random-sequential update and pMF under parallel update "
        "(the correlations come from the parallel update)",
        f"vmax=1, p={p:g}, rings of L={length}: |f_sim - f_exact| of the simulated ring, "
        f"random-sequential f_L = (1-p)N(L-N)/(L(L-1)) (MF times L/(L-1)), parallel "
        f"nasch.exact.ring_vmax1 (pMF for L→∞); criterion ≤ {K:g} s.e. for both, and MF off "
        f"under parallel update (> {K:g} s.e. and > 1/L at some density; else not resolved)",
        numbers,
        verdict,
    )


def c_update_mf_vmax2(data: ReportData) -> Claim:
    """Evaluate Secs. 3.1, 4.1: for vmax>1 MF is not exact under either update.

    vmax=2: |f_sim - f_MF| under each update; criterion: > K standard errors and > 1/L at some
    density, under both updates (else "not resolved at this size").

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``update``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or lacks a simulation or MF flow
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table(SWEEP)
    p = float(table["p"].iloc[0])
    parts, unres = [], []
    for update in (PARALLEL, RANDOM_SEQUENTIAL):
        rows = sims(table, 2, update)
        length, _ = _ring(rows)
        d = np.abs(rows["flow"].to_numpy(float) - _theory(table, "mf", 2, rows.index))
        z = zscore(d, rows["flow_stderr"])
        u = _unresolved(d, rows["flow_stderr"], length)
        if u:
            unres.append(f"{update} {u.split(': ', 1)[1]}")
        worst = rows.index[int(np.nanargmax(z))] if np.isfinite(z).any() else np.nan
        parts.append(f"{update}: max|Δf| = {fmt(d.max())}, max {fmt(nanmax(z))} s.e. "
                     f"(c={worst:g}), {len(rows)} densities")  # fmt: skip
    # "Not exact" fails only where the simulation cannot show it: then it is not resolved.
    verdict = f"{NOT_RESOLVED}: {'; '.join(unres)}" if unres else HOLDS
    return Claim(
        "3.1, 4.1",
        "For vmax>1 MF is not exact under either update",
        f"vmax=2, p={p:g}, rings of L={length}: |f_sim - f_MF| under each update; "
        f"criterion > {K:g} s.e. and > 1/L at some density, under both updates "
        "(else not resolved at this size)",
        "; ".join(parts),
        verdict,
    )
