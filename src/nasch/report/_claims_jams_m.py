"""Sec. 4.4: jam sizes of the m-cluster approximation.

"For the m-cluster approximation the maximum of the jam-size distribution can lie between
n = 1 and n = m, and C_n decays exponentially for n > m." Read at vmax=2, p=0.75 (jams
dominate) for m = 2 and 3 at every density of the sweep: where the maximum lies, and whether
the ratio C_(n+1)/C_n is constant for n >= m (exponential decay), and from which n on.
"""

from __future__ import annotations

import numpy as np

from .._results import column
from ..figures import array_columns, select
from ._compare import FAILS, HOLDS, PARTLY, Claim, fmt
from ._data import ReportData

__all__ = ["c_mcluster_jams", "jam_shape"]

SWEEP = "vmax2_p0.75"
#: Ratios C_(n+1)/C_n counted as constant: relative spread below this (float round-off of
#: the table values is ~1e-15; a sum of two exponentials differs at the percent level).
CONSTANT = 1e-8
#: Ratios looked at beyond n = m.
TAIL = 6


def jam_shape(sizes: np.ndarray, m: int) -> tuple[int, bool, int]:
    """Return where a jam-size distribution peaks and from which n it decays exponentially.

    Ratios are taken where C_n > 1e-13 (below that the table's values are round-off); a
    ratio counts as constant over ``TAIL`` ratios within the relative spread ``CONSTANT``.

    Parameters
    ----------
    sizes : ndarray
        ``sizes[k]`` is C_(k+1); non-finite entries are dropped.
    m : int
        The cluster size.

    Returns
    -------
    tuple of (int, bool, int)
        ``(argmax n, exponential for n >= m, first n from which the ratio is constant)``;
        the last is 0 when it is constant from no n <= m.
    """
    c = np.asarray(sizes, float)
    c = c[np.isfinite(c)]
    top = int(np.argmax(c)) + 1
    alive = np.flatnonzero(c > 1e-13)
    c = c[: alive[-1] + 1] if alive.size else c[:0]
    ratio = c[1:] / c[:-1]  # ratio[k] = C_(k+2) / C_(k+1)

    def constant_from(n: int) -> bool:
        r = ratio[n - 1 : n - 1 + TAIL]
        return r.size >= 2 and float(np.ptp(r)) <= CONSTANT * float(r.max())

    first = next((n for n in range(1, m + 1) if constant_from(n)), 0)
    return top, constant_from(m), first


def c_mcluster_jams(data: ReportData) -> Claim:
    """Evaluate Sec. 4.4: m-cluster jam sizes peak at n <= m, decay exponentially beyond.

    C_n of the 2- and 3-cluster approximations at vmax=2, p=0.75, every density 0 < c < 1
    (:func:`jam_shape`); criterion for each m: the argmax lies in 1..m and C_(n+1)/C_n is
    constant for n >= m at every density (relative spread <= ``CONSTANT``); holds if both m do,
    partly if one does.

    Parameters
    ----------
    data : ReportData
        The report's data; reads sweep ``vmax2_p0.75``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If the sweep did not run or has no 2- or 3-cluster jam sizes
        (:func:`~nasch.report.evaluate_claims` makes the row "not available").
    """
    table = data.table(SWEEP)
    parts, checks = [], []
    for m in (2, 3):
        rows = select(table, kind="cluster", n=m)
        rows = rows[(rows["density"] > 0) & (rows["density"] < 1)]
        if rows.empty:
            continue
        cols = [c for _, c in array_columns(rows, column("jam_sizes"))]
        shapes = [jam_shape(r[cols].to_numpy(float), m) for _, r in rows.iterrows()]
        tops = sorted({s[0] for s in shapes})
        exponential = sum(s[1] for s in shapes)
        firsts = sorted({s[2] for s in shapes})
        inside = all(1 <= t <= m for t in tops)
        checks.append(inside and exponential == len(shapes))
        ratios = ", ".join(
            fmt(float(r[cols[m]] / r[cols[m - 1]]))
            for _, r in rows.iloc[[0, len(rows) // 2, -1]].iterrows()
        )
        parts.append(
            f"{m}-cluster: argmax n in {tops} at {len(shapes)} densities; C_(n+1)/C_n "
            f"constant for n >= {m} at {exponential}/{len(shapes)} (constant from n = "
            f"{'/'.join(str(f) for f in firsts)}); C_({m + 1})/C_{m} at c = "
            f"{fmt(rows['density'].iloc[0])}, {fmt(rows['density'].iloc[len(rows) // 2])}, "
            f"{fmt(rows['density'].iloc[-1])}: {ratios}"
        )
    if not checks:
        raise LookupError(f"no 2- or 3-cluster jam sizes in sweep {SWEEP}")
    verdict = HOLDS if all(checks) and len(checks) == 2 else (PARTLY if any(checks) else FAILS)
    return Claim(
        "4.4",
        "m-cluster approximation: the jam-size maximum lies between n=1 and n=m, and C_n "
        "decays exponentially for n > m",
        "C_n of the 2- and 3-cluster approximations at vmax=2, p=0.75, every density: the "
        f"argmax, and C_(n+1)/C_n constant (relative spread <= {CONSTANT:g}) over n = m.."
        f"m+{TAIL - 1}",
        "; ".join(parts),
        verdict,
    )
