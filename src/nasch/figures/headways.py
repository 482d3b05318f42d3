"""Sec. 4.5: time headways at a fixed bond and distances between jams (stopped cars)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .._results import column
from ._style import CLUSTER_COLORS, new_figure, select, sim_errorbar
from .distributions import _array

__all__ = ["fig_time_headways"]

TIME_HEADWAY, JAM_DISTANCE = (column(q) for q in ("time_headway", "jam_distances"))


def _panel(ax, table: pd.DataFrame, vmax: int, stem: str, xmax: int, theory_label) -> None:
    rows = table[table["vmax"] == vmax]
    lowest = np.inf
    for i, density in enumerate(sorted(set(rows["density"]))):
        color = CLUSTER_COLORS[i % len(CLUSTER_COLORS)]
        for _, row in select(rows, kind="simulate", density=density).iterrows():
            x, y, e = _array(row, stem)
            sel = (x <= xmax) & (y > 0)
            lowest = min(lowest, float(y[sel].min())) if sel.any() else lowest
            e = np.minimum(e, 0.9 * y)  # a log axis: error bars end above zero
            sim_errorbar(ax, x[sel], y[sel], e[sel], color=color, label=f"simulation c={density:g}")
        for _, row in rows[
            (rows["kind"] != "simulate") & np.isclose(rows["density"], density)
        ].iterrows():
            x, y, _ = _array(row, stem)
            sel = (x <= xmax) & (y > 1e-12)
            ax.plot(x[sel], y[sel], "--", color=color, label=f"{theory_label(vmax)} c={density:g}")
    ax.set_yscale("log")
    if np.isfinite(lowest):
        # The axis spans the simulated values; a theory far below them leaves the panel.
        ax.set_ylim(bottom=lowest / 5)
    ax.set_xlim(0, xmax + 0.5)
    ax.legend(fontsize="x-small")


def fig_time_headways(table: pd.DataFrame, *, tmax: int = 40, dmax: int = 60) -> Figure:
    """Draw the time-headway distribution P(t) (top) and distance between jams (bottom).

    At vmax=1 (left) and vmax=5 (right): simulation with error bars, theory dashed.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows (``kind == "simulate"``) and theory rows (any other kind) with the
        columns ``time_headway_t`` and ``jam_distance_d``.
    tmax : int
        Largest time headway drawn, in steps.
    dmax : int
        Largest distance drawn, in cells.

    Returns
    -------
    matplotlib.figure.Figure
        Four panels, log scale, one colour per density.

    References
    ----------
    Sec. 4.5 of the paper.
    """
    fig, axes = new_figure(2, 2, height=3.4)
    for j, vmax in enumerate((1, 5)):
        top, bottom = axes[0, j], axes[1, j]
        _panel(top, table, vmax, TIME_HEADWAY, tmax, lambda v: "COMF")
        _panel(bottom, table, vmax, JAM_DISTANCE, dmax, lambda v: "exact" if v == 1 else "COMF")
        top.set_title(f"time headway, $v_{{max}}={vmax}$, $p=0.5$")
        top.set_xlabel("time headway $t$ (steps)")
        top.set_ylabel("$P(t)$")
        bottom.set_title(f"distance between stopped cars, $v_{{max}}={vmax}$")
        bottom.set_xlabel("distance $d$ (cells)")
        bottom.set_ylabel("$P(d)$")
    return fig
