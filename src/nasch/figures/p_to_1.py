"""Sec. 5.3, p -> 1: relative deviation of the n-cluster flows and COMF from the simulation."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.figure import Figure

from ._style import new_figure

__all__ = ["fig_p_to_1"]

#: One colour per p (left panel), one per cluster size (right panel).
_P_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


def fig_p_to_1(dev: pd.DataFrame) -> Figure:
    """Draw the relative deviation ``|f - f_sim| / f_sim`` vs cluster size ``n`` and vs ``1 - p``.

    Left: vs ``n``, one line per p, COMF as an open marker right of the largest n, the
    simulation's resolution as a band of the p's colour. Right: vs ``1 - p``, one line per
    n, COMF dashed.

    Parameters
    ----------
    dev : pandas.DataFrame
        The columns ``p``, ``method`` (``"cluster"`` or ``"comf"``), ``n`` (NaN for COMF),
        ``rel_dev`` and ``resolution`` (``K`` standard errors over ``f_sim``: a deviation
        inside the band is not resolved by the simulation), one row per p and method.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels, log scales.
    """
    fig, axes = new_figure(2)
    left, right = axes[0]
    cl, comf = dev[dev["method"] == "cluster"], dev[dev["method"] == "comf"]
    ps = sorted(set(dev["p"]))
    ns = sorted(set(cl["n"].dropna().astype(int)))
    x_comf = (max(ns) if ns else 0) + 1.5
    # The bands start at one common floor, the bottom of both panels.
    floor = float(np.nanmin(dev["resolution"])) / 3
    for k, p in enumerate(ps):
        color = _P_COLORS[k % len(_P_COLORS)]
        rows = cl[cl["p"] == p].sort_values("n")
        left.plot(rows["n"], rows["rel_dev"], "o-", color=color, ms=4, label=f"$p={p:g}$")
        res = float(dev[dev["p"] == p]["resolution"].max())
        if np.isfinite(res) and ns:
            left.fill_between([min(ns) - 0.3, x_comf + 0.3], floor, res, color=color,
                              alpha=0.12, lw=0)  # fmt: skip
        c = comf[comf["p"] == p]
        if not c.empty:
            left.plot([x_comf], c["rel_dev"], "D", color=color, mfc="none", ms=6)
    left.plot([], [], "D", color="gray", mfc="none", label="COMF")
    left.fill_between([], [], [], color="gray", alpha=0.25, label="below resolution (4 s.e.)")
    left.set_yscale("log")
    left.set_ylim(bottom=floor)
    left.set_xticks([*ns, x_comf], [*map(str, ns), "COMF"])
    left.set_xlabel("cluster size $n$")
    left.set_ylabel(r"$|f - f_{sim}| / f_{sim}$ (max over $c$)")
    left.set_title("$v_{max}=2$: deviation vs $n$")
    left.legend(fontsize="small")

    x = 1 - np.asarray(ps, float)
    shade = colormaps["viridis"]
    for k, n in enumerate(ns):
        rows = cl[cl["n"] == n].sort_values("p")
        color = shade(k / max(len(ns) - 1, 1))
        right.plot(1 - rows["p"], rows["rel_dev"], "o-", ms=3.5, color=color, label=f"{n}-cluster")
    if not comf.empty:
        c = comf.sort_values("p")
        right.plot(1 - c["p"], c["rel_dev"], "D--", color="tab:purple", mfc="none", label="COMF")
    res = dev.groupby("p")["resolution"].max().reindex(ps).to_numpy(float)
    right.fill_between(x, floor, res, color="gray", alpha=0.25, lw=0)
    right.set_xscale("log")
    right.set_yscale("log")
    right.set_ylim(bottom=floor)
    right.set_xlabel("$1 - p$")
    right.set_ylabel(r"$|f - f_{sim}| / f_{sim}$ (max over $c$)")
    right.set_title("deviation vs $1-p$")
    right.legend(fontsize="x-small", ncol=2)
    return fig
