"""Sec. 4.3: the simulated correlation length at c = 1/(vmax+1) against p, with fitted lines."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ._style import new_figure, sim_errorbar

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["fig_xi_vmax"]

_MARKERS = {1: ("o", "k"), 2: ("s", "tab:blue"), 5: ("^", "tab:red")}


def fig_xi_vmax(sim: pd.DataFrame, fits: pd.DataFrame, exact: pd.DataFrame) -> Figure:
    """Draw the simulated xi(p) at c = 1/(vmax+1) per vmax, the fitted and the exact lines.

    The simulated points are markers with standard errors (open where the drift check
    failed), the fitted power laws broken lines over their fit ranges, and the exact
    vmax = 1 curve full, log-log.

    Parameters
    ----------
    sim : DataFrame with columns ``vmax``, ``p``, ``xi``, ``xi_stderr``, ``relaxed``
        The simulated correlation lengths, one row per vmax and p.
    fits : DataFrame
        One fit per vmax, with the columns ``vmax``, ``slope``, ``stderr``, ``intercept``,
        ``p_min``, ``p_max``: the line is ``exp(intercept) p^slope`` over ``p_min..p_max``.
    exact : DataFrame with columns ``p``, ``xi``
        The exact curve at vmax = 1, c = 1/2.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.
    """
    fig, axes = new_figure()
    ax = axes[0, 0]
    if not exact.empty:
        ex = exact.sort_values("p")
        ax.plot(ex["p"], ex["xi"], "k-", lw=1, label=r"exact $v_{max}=1$, Eq. (corrlength)")
    for vmax, rows in sim.groupby("vmax"):
        marker, color = _MARKERS.get(int(vmax), ("D", "tab:green"))
        rows = rows.sort_values("p")
        ok = rows["relaxed"].astype(bool)
        name = f"$v_{{max}}={vmax}$"
        sim_errorbar(ax, rows["p"][ok], rows["xi"][ok], rows["xi_stderr"][ok], fmt=marker,
                     color=color, label=f"simulation {name}, $c=1/{vmax + 1}$")  # fmt: skip
        if (~ok).any():
            ax.plot(rows["p"][~ok], rows["xi"][~ok], marker, color=color, mfc="none",
                    label=f"{name}: not relaxed (drift check)")  # fmt: skip
        fit = fits[fits["vmax"] == vmax]
        if not fit.empty:
            f = fit.iloc[0]
            ps = np.geomspace(f["p_min"], f["p_max"], 20)
            text = f"fit {name}: slope {f['slope']:.3f} ± {f['stderr']:.3f}"
            ax.plot(ps, np.exp(f["intercept"]) * ps ** f["slope"], "--", color=color, lw=1.5,
                    label=text)  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("braking probability $p$")
    ax.set_ylabel(r"correlation length $\xi$ (cells)")
    ax.set_title(r"$\xi$ at $c=1/(v_{max}+1)$")
    ax.legend(fontsize="x-small")
    return fig
