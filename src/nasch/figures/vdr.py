"""Beyond the paper: metastability and hysteresis of the VDR model (slow-to-start rule)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ._style import new_figure, select, sim_errorbar, theory_line

__all__ = ["fig_vdr_hysteresis", "law_of", "vdr_rows"]

#: Marker and colour of each start's simulation points.
_BRANCHES = {
    "free-flow": dict(fmt="^", color="tab:blue", label="VDR from free flow (upper branch)"),
    "megajam": dict(fmt="v", color="tab:red", label="VDR from a megajam (lower branch)"),
}


def law_of(value) -> tuple[float, ...] | None:
    """Return the braking law of a table cell.

    Parameters
    ----------
    value : object
        The cell of the column ``braking``: a list or tuple (in memory, from the cache) or
        its text (from a CSV file), or anything else (NaN, ``None``) for a point without
        one.

    Returns
    -------
    tuple of float or None
        The law ``p_0..p_vmax``; ``None`` for a point without one (NaSch).
    """
    if isinstance(value, str) and value.strip().startswith("["):
        value = json.loads(value)
    return tuple(float(x) for x in value) if isinstance(value, list | tuple) else None


def _has_law(rows: pd.DataFrame) -> np.ndarray:
    if "braking" not in rows.columns:
        return np.zeros(len(rows), dtype=bool)
    return rows["braking"].map(lambda x: law_of(x) is not None).to_numpy(bool)


def vdr_rows(table: pd.DataFrame, kind: str, *, law: bool, init: str | None = None):
    """Return the rows of a VDR sweep of one kind, with or without a braking law.

    Parameters
    ----------
    table : pandas.DataFrame
        A sweep table (the hysteresis sweep, or another with option ``braking``).
    kind : str
        The rows' kind.
    law : bool
        Rows with a braking law (true) or without one (false).
    init : str, optional
        Only the rows from the start ``init`` (``None``: any; none without a column
        ``init``).

    Returns
    -------
    pandas.DataFrame
        The rows, sorted by density.
    """
    rows = select(table, kind=kind)
    rows = rows[_has_law(rows) == law]
    if init is not None:
        rows = rows[rows["init"] == init] if "init" in rows.columns else rows.iloc[0:0]
    return rows


def fig_vdr_hysteresis(table: pd.DataFrame) -> Figure:
    """Draw the flow of both VDR branches (left) and the free-flow lifetime (right).

    The flow of both branches is drawn with NaSch at the same p and the VDR theories. A
    density where every replica's free flow outlived the run is drawn as an open marker at
    the run length: the lifetime is longer.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep ``vdr_hysteresis``: simulations with option ``braking`` and ``init``
        ``free-flow`` or ``megajam``, NaSch simulations (no law), ``mf`` and ``comf`` rows
        with the law (drawn where present) and ``lifetime`` rows (``lifetime``,
        ``lifetime_stderr``, ``lifetime_censored``, ``lifetime_steps``).

    Returns
    -------
    matplotlib.figure.Figure
        The two panels.

    References
    ----------
    R. Barlovic, L. Santen, A. Schadschneider, M. Schreckenberg, Eur. Phys. J. B 5, 793
    (1998), Fig. 2 (hysteresis) and the lifetime of the metastable state.
    """
    fig, axes = new_figure(2, width=5.2)
    ax, bx = axes[0]
    nasch = vdr_rows(table, "simulate", law=False)
    if not nasch.empty:
        ax.plot(nasch["density"], nasch["flow"], color="0.45", ls=":",
                label=f"NaSch, p={nasch['p'].iloc[0]:g}")  # fmt: skip
    for kind in ("mf", "comf"):
        theory_line(ax, vdr_rows(table, kind, law=True), "flow", label=f"{kind.upper()} (VDR)")
    title = "VDR"
    for init, style in _BRANCHES.items():
        rows = vdr_rows(table, "simulate", law=True, init=init)
        if rows.empty:
            continue
        sim_errorbar(ax, rows["density"], rows["flow"], rows.get("flow_stderr"), ms=4, **style)
        law = law_of(rows["braking"].iloc[0])
        title = f"VDR $v_{{max}}={len(law) - 1}$, $p_0={law[0]:g}$, $p={law[1]:g}$"
    ax.set_title(title)
    ax.set_xlabel("density $c$")
    ax.set_ylabel("flow $f$")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize="small")

    life = vdr_rows(table, "lifetime", law=True)
    if not life.empty:
        censored = life["lifetime_censored"].to_numpy(float) >= 1.0
        seen = life[~censored & np.isfinite(life["lifetime"].to_numpy(float))]
        seen = seen[seen["lifetime"] > 0]
        if not seen.empty:
            sim_errorbar(bx, seen["density"], seen["lifetime"], seen["lifetime_stderr"],
                         color="tab:blue", label="mean lifetime")  # fmt: skip
        alive = life[censored]
        if not alive.empty:
            bx.plot(alive["density"], alive["lifetime_steps"], "^", color="tab:blue",
                    mfc="none", label="no stopped car within the run (> run length)")  # fmt: skip
        bx.set_yscale("log")
    bx.axvline(1 / 6, color="0.6", lw=0.8, ls="--", label="c = 1/6 (gap = vmax)")
    bx.set_title("lifetime of the free-flow state")
    bx.set_xlabel("density $c$")
    bx.set_ylabel("steps until the first stopped car")
    bx.legend(fontsize="small")
    return fig
