"""Space-time diagrams, p=1 metastable states, the correlation length, a Garden of Eden.

Space-time diagrams, the p=1 metastable states, the correlation length and the
Garden-of-Eden configuration (Secs. 3.4, 4.3, 5.1-5.2; Fig. 5).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from .._results import column
from ._style import new_figure, select, sim_errorbar, unrelaxed_mask
from .spacetime import draw_spacetime

__all__ = ["fig11_goe", "fig_correlation_length", "fig_p1", "fig_spacetime"]


#: The column of the correlation length, in sweep tables and in the exact ``theory`` table.
XI = column("correlation_length")


def fig_spacetime(diagrams: Mapping[float, np.ndarray], *, vmax: int, density: float) -> Figure:
    """Draw space-time diagrams, one panel per braking probability.

    Parameters
    ----------
    diagrams : mapping p -> ndarray of int, shape (time, cell)
        ``-1`` for an empty cell, else the car's velocity (as from
        :func:`nasch.simulate.spacetime`). Time runs downwards, cars move to the right.
    vmax : int
        Maximum velocity of the rings (the grey scale: dark stopped, light fast).
    density : float
        Car density of the rings, for the title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per ``p``, in increasing order.
    """
    fig, axes = new_figure(len(diagrams), width=2.6, height=4.2)
    for k, (ax, (p, grid)) in enumerate(zip(axes.ravel(), sorted(diagrams.items()), strict=True)):
        draw_spacetime(ax, grid, vmax=vmax)
        ax.set_title(f"$p={p:g}$")
        if k > 0:
            ax.set_ylabel("")  # the panels share the time axis' meaning: label it once
    fig.suptitle(f"Space-time diagrams, $v_{{max}}={vmax}$, $c={density:g}$ (dark: stopped)")
    return fig


def fig_p1(series: pd.DataFrame, table: pd.DataFrame) -> Figure:
    """Draw Sec. 5.2, p=1: metastable states (left) and the stationary flow (right).

    The stationary flow is that from random starts.

    Parameters
    ----------
    series : DataFrame with columns ``time``, ``label``, ``flow``
        Flow per step of each started configuration (e.g. ``..1..1..1..`` and the same ring
        with one car stopped).
    table : sweep table
        Simulation rows at p=1 from random starts (``flow``), and optional rows
        ``kind == "deterministic"`` with the flow of the metastable branch.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels.
    """
    fig, axes = new_figure(2)
    ax = axes[0, 0]
    for name, rows in series.groupby("label", sort=False):
        ax.plot(rows["time"], rows["flow"], drawstyle="steps-post", label=name)
    ax.set_xlabel("time step")
    ax.set_ylabel("flow (cars per bond and step)")
    ax.set_ylim(-0.02, 0.4)
    ax.set_title("p = 1, $v_{max}=2$, $c=1/3$")
    ax.legend(fontsize="small")
    ax = axes[0, 1]
    theory = select(table, kind="deterministic")
    if not theory.empty:
        ax.plot(theory["density"], theory["flow"], "k--", label="metastable branch")
    sim = select(table, kind="simulate")
    if not sim.empty:
        sim_errorbar(
            ax,
            sim["density"],
            sim["flow"],
            sim.get("flow_stderr"),
            label="simulation, random start",
            unrelaxed=unrelaxed_mask(sim),
        )
    ax.set_xlabel("density $c$")
    ax.set_ylabel("flow $f$")
    ax.set_xlim(0, 1)
    ax.set_title("p = 1: stationary flow")
    ax.legend(fontsize="small")
    return fig


def fig_correlation_length(theory: pd.DataFrame, sim: pd.DataFrame | None = None) -> Figure:
    """Draw Sec. 4.3: the correlation length ``xi(p)`` at ``c = 1/2``, vmax=1, log-log.

    With the ``p^{-1/2}`` law drawn through the theory point of smallest ``p``.

    Parameters
    ----------
    theory : DataFrame with columns ``p``, ``correlation_length``
        The exact 2-cluster correlation length, Eq. (corrlength).
    sim : DataFrame with columns ``p``, ``correlation_length``, ``correlation_length_stderr``
        Simulated points, optional; those that failed the drift check get a red ring.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.
    """
    fig, axes = new_figure()
    ax = axes[0, 0]
    th = theory.sort_values("p")
    ax.plot(th["p"], th[XI], "k-", label="2-cluster (exact), Eq. (corrlength)")
    if not th.empty:
        p0, xi0 = float(th["p"].iloc[0]), float(th[XI].iloc[0])
        ps = np.geomspace(th["p"].min(), th["p"].max(), 50)
        ax.plot(ps, xi0 * np.sqrt(p0 / ps), "r:", lw=2, label=r"$\propto p^{-1/2}$")
    if sim is not None and not sim.empty:
        s = sim.sort_values("p")
        sim_errorbar(ax, s["p"], s[XI], s.get(f"{XI}_stderr"), unrelaxed=unrelaxed_mask(s))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("braking probability $p$")
    ax.set_ylabel(r"correlation length $\xi$ (cells)")
    ax.set_title(r"$\xi(c=1/2)$, $v_{max}=1$")
    ax.legend(fontsize="small")
    return fig


def fig11_goe(config: str, *, vmax: int, has_predecessor: bool) -> Figure:
    """Draw Fig. 5 (fig_GoEconf): a configuration as cells with the cars' velocities.

    The figure is labelled with the result of the Garden-of-Eden test.

    Parameters
    ----------
    config : str
        ``"."`` empty, a digit the velocity of a car (as :func:`nasch.parse_configuration`).
    vmax : int
        Maximum velocity, for the title.
    has_predecessor : bool
        The test's result: whether the configuration on a ring has a predecessor (if not,
        it is a Garden-of-Eden state).

    Returns
    -------
    matplotlib.figure.Figure
        One row of cells, sized to the configuration.
    """
    fig = Figure(figsize=(max(4.0, 0.45 * len(config)), 1.7), layout="constrained")
    ax = fig.add_subplot()
    for i, ch in enumerate(config):
        ax.add_patch(Rectangle((i, 0), 1, 1, fill=ch != ".", fc="0.85", ec="k"))
        if ch != ".":
            ax.text(i + 0.5, 0.45, "car", ha="center", va="center", fontsize=7)
            ax.text(i + 0.92, 0.92, ch, ha="right", va="top", fontsize=9, weight="bold")
    ax.set_xlim(-0.2, len(config) + 0.2)
    ax.set_ylim(-0.1, 1.1)
    ax.set_aspect("equal")
    ax.axis("off")
    verdict = "has a predecessor" if has_predecessor else "no predecessor: Garden of Eden"
    ax.set_title(f"Fig. 5: {config!s} on a ring, $v_{{max}}={vmax}$ ({verdict})", fontsize=9)
    return fig
