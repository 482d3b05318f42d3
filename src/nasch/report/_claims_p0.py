"""Sec. 5.4: the three stable structures of the p = 0 stationary state, as numbers.

For vmax = 2 the paper names ``00000`` (jam), ``.1.1.1.`` and ``..2..2....2...2...`` (every
car at vmax with at least vmax empty cells in front), and says that a large system is mostly
made up of them, with small transition regions. A car belongs to a structure when its own
velocity and headway are those of the structure: (0, 0), (1, 1) or (vmax, >= vmax); every
other car (``.10``: stopping behind a jam, ``0.1``: leaving one, ``2.1`` ...) is in a
transition region. Measured on one stationary snapshot per density from a random start:
at p = 0 the pattern is frozen once relaxed (for c > 1/3 it moves back rigidly by one cell
per step), so one snapshot is the stationary state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..simulate import spacetime
from ._compare import FAILS, HOLDS, PARTLY, Claim, fmt
from ._data import ReportData
from ._spec import Size

__all__ = ["P0_STRUCTURE_DENSITIES", "c_p0_structures", "p0_structures", "structure_of_cars"]

P0_STRUCTURE_VMAX = 2
#: Densities above 1/(vmax + 1), where more than the free structure is needed.
P0_STRUCTURE_DENSITIES = (0.4, 0.5, 0.6, 0.75)
#: The structures in the order of the paper; "transition" for every other car.
STRUCTURES = ("jam", "slow", "free")
#: Headways 0, 1, 2, ... shown; the last bin collects the longer ones.
GAP_BINS = 4


def structure_of_cars(row: np.ndarray, vmax: int) -> tuple[np.ndarray, np.ndarray]:
    """Headway and structure of every car of one snapshot of a ring.

    Parameters
    ----------
    row : ndarray of int, shape (L,)
        Cells as :func:`nasch.simulate.spacetime` gives them (``-1`` empty, else velocity).
    vmax : int
        Maximum velocity (the velocity of the free structure).

    Returns
    -------
    gaps : ndarray of int, shape (N,)
        Empty cells in front of each car.
    labels : ndarray of str, shape (N,)
        ``"jam"`` (v = 0, gap 0), ``"slow"`` (v = 1, gap 1), ``"free"`` (v = vmax,
        gap >= vmax) or ``"transition"``.
    """
    length = row.size
    pos = np.flatnonzero(row >= 0)
    vel = row[pos]
    gaps = (np.roll(pos, -1) - pos - 1) % length
    if pos.size == 1:
        gaps = np.array([length - 1])
    labels = np.full(pos.size, "transition", dtype=object)
    labels[(vel == 0) & (gaps == 0)] = "jam"
    labels[(vel == 1) & (gaps == 1)] = "slow"
    labels[(vel == vmax) & (gaps >= vmax)] = "free"
    return gaps, labels


def _histogram(gaps: np.ndarray) -> list[float]:
    counts = np.bincount(np.minimum(gaps, GAP_BINS - 1), minlength=GAP_BINS)
    return list(counts / max(gaps.size, 1))


def p0_structures(size: Size, seed: int) -> pd.DataFrame:
    """Measure the structures of the p = 0 stationary state, per density and structure.

    One snapshot at vmax = 2, p = 0 (random start, the report's ring length and its slow
    warm-up) per density of :data:`P0_STRUCTURE_DENSITIES`.

    Parameters
    ----------
    size : Size
        Report size (its ``length`` and ``slow_warmup``).
    seed : int
        Base seed; the k-th density uses ``seed + k``.

    Returns
    -------
    DataFrame
        One row per density and structure (``"all"``: the whole ring, ``"jam"``,
        ``"slow"``, ``"free"``, ``"transition"``): ``cars``, their ``fraction`` of all cars
        and their headway histogram (``gap_0`` .. ``gap_3``, the last bin ``>= 3``);
        ``relaxed``: the step before has the same headways and structure counts (the
        snapshot is the stationary state); ``mean_run`` (transition rows only): the mean
        length of the runs of consecutive transition cars.
    """
    rows = []
    for k, c in enumerate(P0_STRUCTURE_DENSITIES):
        grid = np.asarray(
            spacetime(P0_STRUCTURE_VMAX, 0.0, length=size.length, density=c, steps=2,
                      warmup=size.slow_warmup, seed=seed + k, init="random")
        )  # fmt: skip
        gaps, labels = structure_of_cars(grid[-1], P0_STRUCTURE_VMAX)
        # Relaxed: the step before has the same headways and structures (up to rotation).
        before_gaps, before = structure_of_cars(grid[0], P0_STRUCTURE_VMAX)
        relaxed = bool(
            np.array_equal(np.sort(before_gaps), np.sort(gaps))
            and all((before == s).sum() == (labels == s).sum() for s in STRUCTURES)
        )
        for name in ("all", *STRUCTURES, "transition"):
            sel = gaps if name == "all" else gaps[labels == name]
            row = {"density": c, "structure": name, "cars": int(sel.size),
                   "fraction": sel.size / gaps.size, "relaxed": relaxed}  # fmt: skip
            row.update({f"gap_{n}": h for n, h in enumerate(_histogram(sel))})
            if name == "transition":
                # Mean length of the runs of consecutive transition cars (around the ring).
                flag = labels == "transition"
                starts = flag & ~np.roll(flag, 1)
                row["mean_run"] = float(flag.sum() / starts.sum()) if starts.any() else 0.0
            rows.append(row)
    return pd.DataFrame(rows)


def c_p0_structures(data: ReportData) -> Claim:
    """Evaluate Sec. 5.4: at p=0, vmax=2 the three stable structures make up the state.

    00000, .1.1.1. and ..2..2...2.. with small transition regions (:func:`p0_structures`).
    Criterion: holds if at least 90 % of the cars are in structures at every density, does not
    hold if fewer than half are at every density, partly otherwise; "not relaxed" where a
    snapshot still changes from one step to the next.

    Parameters
    ----------
    data : ReportData
        The report's data; reads the extra data ``p0_structures``.

    Returns
    -------
    Claim
        The row: the statement, what was computed, the numbers and the verdict.

    Raises
    ------
    LookupError
        If they are missing (:func:`~nasch.report.evaluate_claims` makes the row "not
        available").
    """
    table = data.extra("p0_structures")
    gap_cols = [f"gap_{n}" for n in range(GAP_BINS)]
    parts, shares_in = [], []
    for c, rows in table.groupby("density"):
        by = rows.set_index("structure")
        inside = float(by.loc[list(STRUCTURES), "fraction"].sum())
        shares_in.append(inside)
        hist = "/".join(f"{by.loc['all', g]:.2f}" for g in gap_cols)
        shares = ", ".join(f"{s} {by.loc[s, 'fraction']:.2f}" for s in STRUCTURES)
        parts.append(
            f"c={c:g}: {shares} (in structures {inside:.2f}); transition "
            f"{by.loc['transition', 'fraction']:.2f} in runs of "
            f"{fmt(by.loc['transition', 'mean_run'])} cars; P_0/P_1/P_2/P_≥3 = {hist}"
        )
    # 'Small transition regions': at most 10 % of the cars outside the structures.
    if not table["relaxed"].all():
        verdict = "not relaxed: the snapshot still changes from one step to the next"
    elif min(shares_in) >= 0.9:
        verdict = HOLDS
    elif max(shares_in) < 0.5:
        verdict = FAILS
    else:
        verdict = PARTLY
    return Claim(
        "5.4",
        "p=0, vmax=2: the stationary state is mostly made up of the three stable structures "
        "00000, .1.1.1. and ..2..2...2.. with small transition regions",
        "one relaxed snapshot per density (random start, ring of "
        f"{data.size.length} cells, {data.size.slow_warmup} steps); a car is in a structure "
        "when (v, headway) is (0, 0), (1, 1) or (2, ≥ 2), the structures' headway "
        "histograms being P_0 = 1, P_1 = 1 and P_≥2 = 1; criterion: holds if at least 90 % of "
        "the cars are in structures at every density (small transition regions), does not "
        "hold if fewer than half are at every density, partly otherwise",
        "; ".join(parts),
        verdict,
    )
