"""Beyond the paper: the VDR theories, the phase-separated VDR state and cruise control.

The VDR theories at vmax = 2, time headways and distances between stopped cars in the
phase-separated VDR state, and cruise control against NaSch.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .._results import column
from ._style import CLUSTER_COLORS, new_figure, sim_errorbar, theory_line, unrelaxed_mask
from .distributions import _array
from .vdr import law_of, vdr_rows

__all__ = ["fig_cruise_control", "fig_vdr_distributions", "fig_vdr_theories"]

TIME_HEADWAY, JAM_DISTANCE = (column(q) for q in ("time_headway", "jam_distances"))


def _law_title(law: tuple[float, ...] | None, p: float) -> str:
    if law is None:
        return f"NaSch, $p={p:g}$"
    return f"$v_{{max}}={len(law) - 1}$, $p_v=({', '.join(f'{x:g}' for x in law)})$"


def fig_vdr_theories(table: pd.DataFrame) -> Figure:
    """Draw VDR fundamental diagrams (one panel per p) with the theories drawn with the law.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep ``vdr_vmax2``: simulations and theory rows (``mf``, ``pmf``, ``comf``
        where present, ``cluster`` with ``n``), every row with option ``braking``.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per ``p`` of the simulations with a law.
    """
    ps = sorted(set(vdr_rows(table, "simulate", law=True)["p"].astype(float)))
    fig, axes = new_figure(max(len(ps), 1), width=4.8)
    for ax, p in zip(axes[0], ps, strict=False):
        rows = table[np.isclose(table["p"].astype(float), p)]
        for kind in ("mf", "pmf", "comf"):
            theory_line(ax, vdr_rows(rows, kind, law=True), "flow")
        clusters = vdr_rows(rows, "cluster", law=True)
        for i, n in enumerate(sorted(set(clusters["n"].dropna().astype(int)))):
            theory_line(ax, clusters[clusters["n"] == n], "flow", index=i)
        sim = vdr_rows(rows, "simulate", law=True)
        sim_errorbar(ax, sim["density"], sim["flow"], sim.get("flow_stderr"),
                     unrelaxed=unrelaxed_mask(sim))  # fmt: skip
        ax.set_title("VDR " + _law_title(law_of(sim["braking"].iloc[0]), p))
        ax.set_xlabel("density $c$")
        ax.set_ylabel("flow $f$")
        ax.set_xlim(0, 1)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize="small")
    return fig


def _distribution(ax, rows: pd.DataFrame, stem: str, xmax: int) -> None:
    styles = [dict(fmt="o", color="tab:red"), dict(fmt="s", color="0.3", mfc="none")]
    lowest = np.inf
    for style, (_, row) in zip(styles, rows.iterrows(), strict=False):
        x, y, e = _array(row, stem)
        sel = (x <= xmax) & (y > 0)
        lowest = min(lowest, float(y[sel].min())) if sel.any() else lowest
        e = np.minimum(e, 0.9 * y)  # a log axis: error bars end above zero
        law = law_of(row.get("braking"))
        name = (f"VDR, $p_0={law[0]:g}$, $p={law[1]:g}$, from a megajam" if law is not None
                else f"NaSch, $p={row['p']:g}$")  # fmt: skip
        sim_errorbar(ax, x[sel], y[sel], e[sel], label=name, **style)
    ax.set_yscale("log")
    if np.isfinite(lowest):
        ax.set_ylim(bottom=lowest / 5, top=1.5)
    ax.set_xlim(0, xmax + 0.5)
    ax.legend(fontsize="small", loc="upper right")


def fig_vdr_distributions(table: pd.DataFrame, *, tmax: int = 40, dmax: int = 60) -> Figure:
    """Draw the time headway P(t) (left) and distance between stopped cars P(d) (right).

    Both on a log scale: the phase-separated VDR state against NaSch at the same density
    and p.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep ``vdr_phase_separated``: two simulation rows (VDR with option ``braking``
        from ``init`` megajam, NaSch without), columns ``time_headway_t`` and
        ``jam_distance_d`` with their ``_stderr``.
    tmax : int
        Largest time headway drawn, in steps.
    dmax : int
        Largest distance drawn, in cells.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, VDR filled and NaSch open markers.
    """
    # VDR first (filled), then NaSch (open).
    rows = pd.concat([vdr_rows(table, "simulate", law=law) for law in (True, False)])
    fig, axes = new_figure(2, width=5.0)
    left, right = axes[0]
    _distribution(left, rows, TIME_HEADWAY, tmax)
    _distribution(right, rows, JAM_DISTANCE, dmax)
    c = float(rows["density"].iloc[0]) if len(rows) else np.nan
    left.set_title(f"time headway at a fixed bond, $c={c:g}$")
    left.set_xlabel("time headway $t$ (steps)")
    left.set_ylabel("$P(t)$")
    right.set_title(f"distance between stopped cars, $c={c:g}$")
    right.set_xlabel("distance $d$ (cells)")
    right.set_ylabel("$P(d)$")
    return fig


def fig_cruise_control(table: pd.DataFrame) -> Figure:
    """Draw cruise control against NaSch: fundamental diagrams and the flow gain.

    Both fundamental diagrams with MF (left) and the flow gain of cruise control over
    NaSch, simulated (±1 s.e.) and MF's (right).

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep ``cruise_control``: simulations and ``mf`` rows with (cruise control) and
        without (NaSch) option ``braking``.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels.
    """
    fig, axes = new_figure(2, width=5.0)
    ax, bx = axes[0]
    styles = {False: dict(fmt="s", color="0.3", mfc="none", label="NaSch simulation"),
              True: dict(fmt="o", color="tab:blue", label="cruise control simulation")}  # fmt: skip
    lines = {False: dict(color="0.3", ls="--", label="MF, NaSch"),
             True: dict(color="tab:blue", ls="-", label="MF, cruise control")}  # fmt: skip
    sims, mfs = {}, {}
    for law in (False, True):
        sims[law] = sim = vdr_rows(table, "simulate", law=law)
        mfs[law] = mf = vdr_rows(table, "mf", law=law)
        theory_line(ax, mf, "flow", **lines[law])
        sim_errorbar(ax, sim["density"], sim["flow"], sim.get("flow_stderr"),
                     unrelaxed=unrelaxed_mask(sim), **styles[law])  # fmt: skip
    cc = sims[True]
    title = "cruise control"
    if not cc.empty:
        law = law_of(cc["braking"].iloc[0])
        title = f"cruise control {_law_title(law, cc['p'].iloc[0])}"
        c = np.linspace(0, 0.1, 20)  # the free flow of cruise control, f = vmax c
        ax.plot(c, (len(law) - 1) * c, color="0.6", lw=0.8, ls=":", label="$v_{max} c$")
    ax.set_title(title)
    ax.set_xlabel("density $c$")
    ax.set_ylabel("flow $f$")
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize="small")

    def by_density(rows: pd.DataFrame) -> pd.DataFrame:
        return rows.set_index(rows["density"].astype(float).round(9))

    a, b = by_density(sims[False]), by_density(sims[True])
    common = a.index.intersection(b.index).sort_values()
    if len(common):
        gain = b.loc[common, "flow"] - a.loc[common, "flow"]
        se = np.hypot(a.loc[common, "flow_stderr"], b.loc[common, "flow_stderr"])
        sim_errorbar(bx, common, gain, se, color="tab:blue", label="simulation, ±1 s.e.")
    ma, mb = by_density(mfs[False]), by_density(mfs[True])
    both = ma.index.intersection(mb.index).sort_values()
    if len(both):
        bx.plot(both, mb.loc[both, "flow"] - ma.loc[both, "flow"], color=CLUSTER_COLORS[1],
                ls="--", label="MF")  # fmt: skip
    bx.axhline(0, color="0.6", lw=0.8)
    bx.set_xlim(0, 0.5)
    bx.set_title("flow gain of cruise control")
    bx.set_xlabel("density $c$")
    bx.set_ylabel("$f_{cc} - f_{NaSch}$")
    bx.legend(fontsize="small")
    return fig
