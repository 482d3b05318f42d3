"""Sec. 4.5: the time headway at a fixed bond and the distance between jams.

"For the calculation of the distribution of gaps between jams one defines every vehicle
with velocity 0 to be jammed. The distance between two jams is then given by the distance
between a car with velocity 0 and the next car with velocity 0", and the time headway
``P(t)`` is "the time interval between the passing of consecutive cars" at a detector.
The theory of both (:mod:`nasch.theory._headways`): the distance from the car-oriented
measure, exact for vmax=1; the time headway as COMF's first passage, an approximation.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd

from .._results import column
from ..figures import array_columns, select
from ..sweeps import MAX_ARRAY
from ..theory import jam_distances, time_headway
from ._compare import FAILS, HOLDS, PARTLY, Claim, fmt
from ._data import ReportData
from ._plan import HEADWAY_TIME

__all__ = ["SWEEP", "c_jam_distance_exact_vmax1", "c_time_headway_comf", "theory_rows"]

SWEEP = "headway_time"
#: Standard errors allowed between an exact theory and the simulation.
K = 4.0
#: Entries compared (distances d = 1..SHOWN, time headways t = 1..SHOWN).
SHOWN = 30
TIME_HEADWAY, JAM_DISTANCE = (column(q) for q in ("time_headway", "jam_distances"))


@cache
def _theory(vmax: int, p: float, density: float) -> tuple[np.ndarray, np.ndarray]:
    headway, _ = time_headway(vmax, p, density, t_max=MAX_ARRAY)
    return headway, jam_distances(vmax, p, density, d_max=MAX_ARRAY)


def theory_rows(p: float = 0.5) -> pd.DataFrame:
    """Return the theory rows of the sweep ``headway_time``, one per (vmax, density).

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.

    Returns
    -------
    DataFrame
        Columns ``kind`` (``"theory"``), ``vmax``, ``p``, ``density``, COMF's time headway
        ``time_headway_t`` and the distance between stopped cars ``jam_distance_d`` (exact
        at vmax=1, else COMF), for t, d = 1..``MAX_ARRAY``.
    """
    rows = []
    for vmax, densities in HEADWAY_TIME.items():
        for c in densities:
            headway, dist = _theory(vmax, p, c)
            row = {"kind": "theory", "vmax": vmax, "p": p, "density": c}
            row.update({f"{TIME_HEADWAY}_{t + 1}": x for t, x in enumerate(headway)})
            row.update({f"{JAM_DISTANCE}_{d + 1}": x for d, x in enumerate(dist)})
            rows.append(row)
    return pd.DataFrame(rows)


def _z(row: pd.Series, stem: str, theory: np.ndarray) -> tuple[float, float, int]:
    """Return (max |sim - theory| / s.e., max |sim - theory|, entries) over t or d = 1..SHOWN.

    Only entries with a nonzero standard error count (entries that never occur have none).
    """
    cols = [c for i, c in array_columns(row.to_frame().T, stem) if i <= SHOWN]
    value = row[cols].to_numpy(float)
    err = row[[f"{c}_stderr" for c in cols]].to_numpy(float)
    diff = value - theory[: len(cols)]
    keep = np.isfinite(diff) & (err > 0)
    if not keep.any():
        return float("nan"), float("nan"), 0
    return (
        float(np.abs(diff[keep] / err[keep]).max()),
        float(np.abs(diff[keep]).max()),
        int(keep.sum()),
    )


def _rows(data: ReportData, vmax: int) -> list[tuple[float, pd.Series]]:
    table = select(data.table(SWEEP), kind="simulate", vmax=vmax)
    if table.empty:
        raise LookupError(f"no vmax={vmax} simulation in sweep {SWEEP}")
    return [(float(r["density"]), r) for _, r in table.iterrows()]


@cache
def _ring(p: float, density: float, length: int) -> np.ndarray:
    return jam_distances(1, p, density, d_max=SHOWN, length=length)


def c_jam_distance_exact_vmax1(data: ReportData) -> Claim:
    """Evaluate Sec. 4.5: at vmax=1 the distance between jams follows from the exact measure.

    The distance from a car with v=0 to the next car with v=0, d = 1..``SHOWN``, p=0.5, against
    the exact one of a ring of the simulated size; criterion: |z| <= K at every d and density.
    The infinite ring and COMF's construction at vmax=5 are given for comparison.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``headway_time``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no vmax=1 or vmax=5 simulation
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    parts, ok = [], []
    for c, row in _rows(data, 1):
        length = int(row["length"])
        z, dev, n = _z(row, JAM_DISTANCE, _ring(0.5, c, length))
        z_inf, dev_inf, _ = _z(row, JAM_DISTANCE, _theory(1, 0.5, c)[1])
        ok.append(z <= K)
        parts.append(
            f"c={fmt(c)}, L={length}: max |z| = {fmt(z)} over {n} distances (max |Δ| "
            f"{fmt(dev)}); vs the infinite ring {fmt(z_inf)} s.e. ({fmt(dev_inf)})"
        )
    for c, row in _rows(data, 5):
        z, dev, n = _z(row, JAM_DISTANCE, _theory(5, 0.5, c)[1])
        parts.append(f"vmax=5 COMF c={fmt(c)}: max |z| = {fmt(z)} (max |Δ| {fmt(dev)})")
    return Claim(
        "4.5",
        "vmax=1: the distance between jams (car with v=0 to the next car with v=0) follows "
        "from the exact stationary measure",
        "simulated distance distribution at vmax=1, p=0.5 against the exact one of a ring of "
        "the simulated size (the product measure of nasch.exact.ring_vmax1) and of the "
        "infinite ring (independent headways of Eq. (gapdist); a car stops for sure behind "
        f"headway 0, else with probability p), d = 1..{SHOWN}; criterion (finite ring) "
        f"|z| <= {K:g} s.e. at every d. The same construction "
        "with COMF's P_n(v) at vmax=5 for comparison (an approximation: it ignores that "
        "stopped cars stand in jams)",
        "; ".join(parts),
        HOLDS if all(ok) else FAILS,
    )


def c_time_headway_comf(data: ReportData) -> Claim:
    """Evaluate Sec. 4.5: COMF's time headway P(t) agrees at vmax=1, not at vmax=5.

    P(t) of cars crossing one bond against COMF's first passage of the follower, t =
    1..``SHOWN``, p=0.5; holds when every |z| <= K at vmax=1 and some |z| > K at vmax=5, at
    every density (partly: at some).

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``headway_time``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no vmax=1 or vmax=5 simulation
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    parts, ok = [], []
    for vmax in (1, 5):
        for c, row in _rows(data, vmax):
            theory = _theory(vmax, 0.5, c)[0]
            z, dev, _ = _z(row, TIME_HEADWAY, theory)
            ok.append(z <= K if vmax == 1 else z > K)
            first = f"{TIME_HEADWAY}_1" if vmax == 5 else f"{TIME_HEADWAY}_2"
            t = 1 if vmax == 5 else 2
            parts.append(
                f"vmax={vmax} c={fmt(c)}: max |z| = {fmt(z)}, max |Δ| = {fmt(dev)}; P({t}) "
                f"sim {fmt(row[first])} ± {fmt(row[f'{first}_stderr'])}, COMF "
                f"{fmt(theory[t - 1])}"
            )
    verdict = HOLDS if all(ok) else (PARTLY if any(ok) else FAILS)
    return Claim(
        "4.5",
        "time headway P(t) at a detector: COMF's first-passage result agrees at vmax=1, "
        "not at vmax=5",
        "P(t) of the simulation (cars crossing one bond) against COMF's first passage of the "
        f"follower, t = 1..{SHOWN}, p=0.5; holds when every |z| <= {K:g} at vmax=1 (not "
        f"derived as exact there) and some |z| > {K:g} at vmax=5",
        "; ".join(parts),
        verdict,
    )
