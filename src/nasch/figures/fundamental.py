"""Fundamental diagrams, theory and simulation on the same axes (Figs. 3, 4, 6, 8; Sec. 5.1).

Every function takes a sweep table (:func:`nasch.sweeps.run_sweep`): simulation rows have
``kind == "simulate"`` with ``flow`` and ``flow_stderr``; theory rows have the method name as
``kind`` (cluster rows also a column ``n``) and ``flow``.
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from ._style import STYLES, new_figure, select, sim_errorbar, theory_line, unrelaxed_mask

__all__ = ["fig3_vmax1", "fig4_fund2", "fig5_goe", "fig7_smallp", "fig_p0"]


def _panel(ax, table: pd.DataFrame, methods: list[tuple], title: str) -> None:
    """Draw simulation and theory flows on ``ax``.

    A method is ``(kind, where)`` or ``(kind, where, style)`` (a ``where`` of ``None``
    takes ``table`` as it is: rows chosen by the caller).
    """
    sim = select(table, kind="simulate")
    for i, (kind, where, *style) in enumerate(methods):
        rows = select(table, kind=kind, **where) if where is not None else table
        theory_line(ax, rows, "flow", index=i, **(style[0] if style else {}))
    if not sim.empty:
        sim_errorbar(ax, sim["density"], sim["flow"], sim.get("flow_stderr"),
                     unrelaxed=unrelaxed_mask(sim))  # fmt: skip
    ax.set_xlabel("density $c$")
    ax.set_ylabel("flow $f$")
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=0)
    ax.set_title(title)
    ax.legend(fontsize="small")


def _params(table: pd.DataFrame) -> str:
    vm = sorted(set(table["vmax"])) if "vmax" in table else []
    ps = sorted(set(table["p"])) if "p" in table else []
    return ", ".join([*(f"$v_{{max}}={v}$" for v in vm), *(f"$p={q:g}$" for q in ps)])


def fig3_vmax1(table: pd.DataFrame) -> Figure:
    """Draw Fig. 3 (fig_vmax1): the vmax=1 fundamental diagram; simulation, exact solution, MF.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows at vmax=1: simulations, ``exact`` and ``mf`` rows.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.

    References
    ----------
    Eq. (v1flow) (exact) and the vmax=1 mean-field flow ``f = q c (1 - c)``.
    """
    fig, axes = new_figure()
    _panel(axes[0, 0], table, [("exact", {}), ("mf", {})], f"Fig. 3: {_params(table)}")
    return fig


def fig4_fund2(table: pd.DataFrame, clusters: tuple[int, ...] = (1, 2, 3, 4, 5)) -> Figure:
    """Draw Fig. 4 (fig_fund2): vmax=2, p=1/2; simulation and the n-cluster curves.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows: simulations and ``cluster`` rows with a column ``n``.
    clusters : tuple of int
        The cluster sizes ``n`` drawn.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.
    """
    fig, axes = new_figure()
    methods = [("cluster", {"n": n}) for n in clusters]
    _panel(axes[0, 0], table, methods, f"Fig. 4: {_params(table)}")
    return fig


#: The n-step pMF curve (``goe="n-step"``): its own colour and dash pattern.
PMF_NSTEP_STYLE = dict(color="tab:blue", ls=(0, (1, 1.5)), lw=2.0, label="pMF, n-step GoE")


def fig5_goe(table: pd.DataFrame) -> Figure:
    """Draw Fig. 6 (fig_GoE): vmax=2; simulation, mean-field and paradisical mean-field.

    pMF excludes the one-step Garden-of-Eden states (the paper's) and, where the table has
    rows with ``goe == "n-step"``, every state that cannot recur; then a second panel shows
    both pMF curves' distance to the simulation, with its 2 s.e. band.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows: simulations, ``mf`` and ``pmf`` rows (perhaps with a column ``goe``).

    Returns
    -------
    matplotlib.figure.Figure
        One panel, or two (the second below) with n-step pMF rows.
    """
    pmf = select(table, kind="pmf")
    goe = pmf["goe"] if "goe" in pmf.columns else pd.Series("one-step", index=pmf.index)
    nstep = pmf[goe == "n-step"]
    if nstep.empty:
        fig, axes = new_figure()
        _panel(axes[0, 0], table, [("mf", {}), ("pmf", {})], f"Fig. 6: {_params(table)}")
        return fig
    fig, axes = new_figure(1, 2, height=3.2)
    rest = table.drop(nstep.index)
    one = select(rest, kind="pmf")
    _panel(
        axes[0, 0], rest, [("mf", {}), ("pmf", {}, dict(label="pMF, one-step GoE"))],
        f"Fig. 6: {_params(table)}",
    )  # fmt: skip
    theory_line(axes[0, 0], nstep, "flow", **PMF_NSTEP_STYLE)
    axes[0, 0].legend(fontsize="small")
    ax = axes[1, 0]
    sim = select(table, kind="simulate")
    s = sim.set_index(sim["density"].round(9))
    for rows, style in [(one, dict(STYLES["pmf"], label="pMF, one-step GoE")),
                        (nstep, PMF_NSTEP_STYLE)]:  # fmt: skip
        t = rows.set_index(rows["density"].round(9))
        common = s.index.intersection(t.index)
        ax.plot(common, t.loc[common, "flow"] - s.loc[common, "flow"], **style)
    if "flow_stderr" in s.columns:
        err = 2 * s["flow_stderr"].to_numpy(float)
        ax.fill_between(s.index, -err, err, color="0.8", label="simulation ± 2 s.e.")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlim(0, 1)
    ax.set_xlabel("density $c$")
    ax.set_ylabel("$f - f_{sim}$")
    ax.set_title("distance to the simulation")
    ax.legend(fontsize="small")
    return fig


def fig7_smallp(table: pd.DataFrame) -> Figure:
    """Draw Fig. 8 (fig_smallp): vmax=2, p=0.1; simulation vs 2-/3-cluster (left), COMF (right).

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows: simulations, ``cluster`` rows with ``n`` 2 and 3, and ``comf`` rows.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels (the 2-cluster curve dotted, the 3-cluster full, as in the paper).
    """
    fig, axes = new_figure(2)
    # The paper: 2-cluster dotted, 3-cluster full.
    left = [("cluster", {"n": 2}, {"ls": ":"}), ("cluster", {"n": 3})]
    _panel(axes[0, 0], table, left, f"Fig. 8 left: {_params(table)}")
    _panel(axes[0, 1], table, [("comf", {})], "Fig. 8 right: COMF")
    return fig


def fig_p0(table: pd.DataFrame) -> Figure:
    """Draw Sec. 5.1: the deterministic limit p=0 from random and homogeneous starts.

    With the flow ``f = min(vmax c, 1 - c)``.

    Parameters
    ----------
    table : pandas.DataFrame
        Simulation rows with a column ``init`` (``"random"``, ``"homogeneous"``) and
        theory rows ``kind == "deterministic"`` with ``flow``.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.
    """
    fig, axes = new_figure()
    ax = axes[0, 0]
    theory = select(table, kind="deterministic")
    if not theory.empty:
        ax.plot(theory["density"], theory["flow"], "k-", label=r"$\min(v_{max}c,\,1-c)$")
    markers = {"random": ("o", "tab:blue"), "homogeneous": ("s", "tab:red")}
    sim = select(table, kind="simulate")
    for init, rows in sim.groupby("init") if "init" in sim else []:
        marker, color = markers.get(init, ("^", "tab:gray"))
        sim_errorbar(
            ax,
            rows["density"],
            rows["flow"],
            rows.get("flow_stderr"),
            fmt=marker,
            color=color,
            mfc="none" if init == "homogeneous" else color,
            label=f"simulation, {init} start",
            unrelaxed=unrelaxed_mask(rows),
        )
    ax.set_xlabel("density $c$")
    ax.set_ylabel("flow $f$")
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=0)
    ax.set_title(f"p = 0: {_params(table)}")
    ax.legend(fontsize="small")
    return fig
