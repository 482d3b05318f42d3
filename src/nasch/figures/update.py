"""Fundamental diagrams under parallel and random-sequential update (Secs. 3.1, 3.4, 4.1)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ._style import STYLES, new_figure, select, sim_errorbar, unrelaxed_mask

__all__ = ["fig_update"]

#: Marker and colour of each update's simulation points.
_SIM = {
    "parallel": dict(fmt="o", color="k", label="simulation, parallel"),
    "random-sequential": dict(fmt="s", color="tab:blue", mfc="none",
                              label="simulation, random-sequential"),
}  # fmt: skip


def _updates(sim: pd.DataFrame) -> pd.Series:
    # Parallel points carry no ``update`` value: it is the default, left out of their keys.
    if "update" not in sim.columns:
        return pd.Series("parallel", index=sim.index)
    return sim["update"].fillna("parallel")


def fig_update(table: pd.DataFrame, *, vmax: tuple[int, ...] = (1, 2)) -> Figure:
    """Draw flow vs density under both updates, one panel per ``vmax``, with the theories.

    The theories are mean-field theory and, at vmax = 1, the exact flows.

    At vmax = 1 the MF flow ``(1 - p) c (1 - c)`` is also the exact random-sequential flow
    of the infinite ring (uniform stationary measure); the simulated ring's exact flow is
    larger by ``L/(L - 1)``, too little to show.

    Parameters
    ----------
    table : pandas.DataFrame
        Simulation rows (``kind == "simulate"``, ``flow``, ``flow_stderr`` and ``update``:
        ``"random-sequential"`` or empty for parallel) and theory rows ``mf`` and, at
        vmax = 1, ``exact`` (Eq. (v1flow), equal to pMF).
    vmax : tuple of int
        The maximum velocities, one panel each.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per ``vmax``.

    References
    ----------
    Eq. (v1flow); the vmax = 1 mean-field flow (Sec. 3.1).
    """
    fig, axes = new_figure(len(vmax))
    for ax, v in zip(axes[0], vmax, strict=True):
        rows = table[np.isclose(table["vmax"].astype(float), v)]
        mf = select(rows, kind="mf")
        if v == 1:
            exact = select(rows, kind="exact")
            if not exact.empty:
                ax.plot(exact["density"], exact["flow"], **STYLES["exact"],
                        label="parallel exact (= pMF)")  # fmt: skip
            mf_label = "MF = random-sequential exact"
        else:
            mf_label = "MF"
        if not mf.empty:
            ax.plot(mf["density"], mf["flow"], **STYLES["mf"], label=mf_label)
        sim = select(rows, kind="simulate")
        updates = _updates(sim)
        for update, style in _SIM.items():
            pts = sim[updates == update]
            if not pts.empty:
                sim_errorbar(ax, pts["density"], pts["flow"], pts.get("flow_stderr"),
                             unrelaxed=unrelaxed_mask(pts), **style)  # fmt: skip
        ps = sorted(set(rows["p"])) if "p" in rows else []
        p_text = ", ".join(f"$p={q:g}$" for q in ps)
        ax.set_title(f"$v_{{max}}={v}$" + (f", {p_text}" if p_text else ""))
        ax.set_xlabel("density $c$")
        ax.set_ylabel("flow $f$")
        ax.set_xlim(0, 1)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize="small")
    return fig
