"""Distributions: headways, g_alpha, 3-cluster occupations and jam sizes.

Headways (Fig. 7), g_alpha (Fig. 9), 3-cluster occupations (Figs. 10, 11) and jam sizes
(Sec. 4.4). Inputs are sweep tables (see :mod:`nasch.figures.fundamental`).
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .._results import CLUSTER3_KEYS, column
from ._style import (
    CLUSTER_COLORS,
    label,
    mark_unrelaxed,
    new_figure,
    select,
    sim_errorbar,
    theory_line,
    unrelaxed_mask,
)

__all__ = ["OCCUPATIONS", "array_columns", "fig6_headways", "fig8_g", "fig9_p3", "fig_jam_sizes"]

#: The six distinct 3-cluster probabilities (P(001)=P(100) and P(011)=P(110) by symmetry).
OCCUPATIONS = tuple(k for k in CLUSTER3_KEYS if k <= k[::-1])

#: Column stems of the quantities drawn here (sweep tables, :mod:`nasch.sweeps`).
HEADWAY, JAM_SIZE, G, CLUSTER3 = (
    column(name) for name in ("headway_distribution", "jam_sizes", "g", "cluster3_occupation")
)


def array_columns(table: pd.DataFrame, stem: str) -> list[tuple[int, str]]:
    """Return the array columns ``stem_i`` of ``table`` with their indices ``i``.

    Parameters
    ----------
    table : pandas.DataFrame
        A sweep table.
    stem : str
        The array's column stem (``"headway"``, ``"jam_size"``, ...).

    Returns
    -------
    list of (int, str)
        ``[(i, "stem_i"), ...]`` of the columns present, sorted by ``i``; the ``_stderr``
        columns are not among them.
    """
    pattern = re.compile(rf"^{stem}_(\d+)$")
    found = [(int(m.group(1)), c) for c in table.columns if (m := pattern.match(c))]
    return sorted(found)


def _array(row: pd.Series, stem: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (index, value, stderr) of one row's array ``stem``, NaN-padded columns dropped."""
    cols = array_columns(row.to_frame().T, stem)
    idx = np.array([i for i, _ in cols], dtype=int)
    val = np.array([row[c] for _, c in cols], dtype=float)
    err = np.array([row.get(f"{c}_stderr", np.nan) for _, c in cols], dtype=float)
    keep = np.isfinite(val)
    return idx[keep], val[keep], err[keep]


def _headway_panel(ax, table: pd.DataFrame, theory: str, nmax: int, title: str) -> None:
    sim = select(table, kind="simulate")
    colors = {
        c: CLUSTER_COLORS[i % len(CLUSTER_COLORS)]
        for i, c in enumerate(sorted(set(table["density"])))
    }
    for _, row in select(table, kind=theory).iterrows():
        n, v, _ = _array(row, HEADWAY)
        sel = n <= nmax
        ax.plot(
            n[sel],
            v[sel],
            "--",
            color=colors[row["density"]],
            label=f"{label(theory)} c={row['density']:g}",
        )
    for bad, (_, row) in zip(unrelaxed_mask(sim), sim.iterrows(), strict=True):
        n, v, e = _array(row, HEADWAY)
        sel = n <= nmax
        sim_errorbar(
            ax,
            n[sel],
            v[sel],
            e[sel],
            fmt="o-",
            color=colors[row["density"]],
            lw=0.8,
            label=f"simulation c={row['density']:g}",
            unrelaxed=bool(bad),
        )
    ax.set_xlabel("headway $n$ (empty cells in front)")
    ax.set_ylabel("$P_n$")
    ax.set_xlim(-0.5, nmax + 0.5)
    ax.set_ylim(bottom=0)
    ax.set_title(title)
    ax.legend(fontsize="x-small", ncol=2)


def fig6_headways(left: pd.DataFrame, right: pd.DataFrame, *, nmax: int = 20) -> Figure:
    """Draw Fig. 7 (fig_COMF): headway distributions ``P_n`` for several densities.

    Left: vmax=1, p=0.5, simulation and the exact (COMF) result. Right: vmax=5, p=0.5,
    simulation, COMF dashed where available.

    Parameters
    ----------
    left : pandas.DataFrame
        Sweep rows at vmax=1: simulations and ``comf`` rows (else ``exact`` rows) with the
        columns ``headway_n``.
    right : pandas.DataFrame
        Sweep rows at vmax=5: simulations and ``comf`` rows.
    nmax : int
        Largest headway drawn, in empty cells.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels, one colour per density.

    References
    ----------
    Eq. (gapdist).
    """
    fig, axes = new_figure(2)
    theory_left = "comf" if not select(left, kind="comf").empty else "exact"
    _headway_panel(axes[0, 0], left, theory_left, nmax, "Fig. 7 left: $v_{max}=1$, $p=0.5$")
    _headway_panel(axes[0, 1], right, "comf", nmax, "Fig. 7 right: $v_{max}=5$, $p=0.5$")
    return fig


def fig8_g(table: pd.DataFrame) -> Figure:
    """Draw Fig. 9 (fig_g1g2): ``g_alpha``, the fraction of cars moving alpha cells.

    At vmax=2 p=0.1; simulation (full, with a band of ±2 s.e.) vs COMF (dotted), with
    ``g_0 = 1 - g_1 - g_2``.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows: simulations and ``comf`` rows with the columns ``g_0``, ``g_1``,
        ``g_2`` (and ``_stderr`` for the simulations).

    Returns
    -------
    matplotlib.figure.Figure
        One panel.
    """
    fig, axes = new_figure()
    ax = axes[0, 0]
    sim = select(table, kind="simulate")
    comf = select(table, kind="comf")
    for alpha, color in zip(range(3), ["tab:gray", "tab:blue", "tab:red"], strict=True):
        col = f"{G}_{alpha}"
        if col in sim:
            ax.plot(sim["density"], sim[col], "-", color=color, label=f"$g_{alpha}$ simulation")
            mark_unrelaxed(ax, sim["density"], sim[col], unrelaxed_mask(sim))
            err = sim.get(f"{col}_stderr")
            if err is not None and np.isfinite(err).any():
                ax.fill_between(
                    sim["density"],
                    sim[col] - 2 * err,
                    sim[col] + 2 * err,
                    color=color,
                    alpha=0.25,
                    lw=0,
                )
        theory_line(ax, comf, col, color=color, ls=":", lw=2, label=f"$g_{alpha}$ COMF")
    ax.set_xlabel("density $c$")
    ax.set_ylabel(r"$g_\alpha$")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_title("Fig. 9: $v_{max}=2$, $p=0.1$ (band: ±2 s.e.)")
    ax.legend(fontsize="x-small", ncol=2)
    return fig


def fig9_p3(table: pd.DataFrame, *, title: str = "Fig. 10") -> Figure:
    """Draw Figs. 10/11 (fig_P3, fig_P3_75): the six 3-cluster probabilities vs density.

    The probabilities ``P(n_j, n_{j+1}, n_{j+2})`` (:data:`OCCUPATIONS`); simulation
    (full) vs 3-cluster approximation (dotted), one curve per observation ordering the
    table holds (``R1234`` dashed).

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows: simulations and ``cluster`` rows with ``n == 3`` (and perhaps a column
        ``ordering``), with the columns ``cluster3_<occupation>``.
    title : str
        The start of the figure's title (``"Fig. 10"``, ``"Fig. 11"``).

    Returns
    -------
    matplotlib.figure.Figure
        Six panels, one per probability.
    """
    fig, axes = new_figure(3, 2, width=3.6, height=2.8)
    sim = select(table, kind="simulate")
    # One curve per observation ordering the table holds (the cluster factorisation differs).
    orderings = (
        sorted(set(select(table, kind="cluster", n=3)["ordering"].dropna()))
        if "ordering" in table
        else []
    )
    theories = {o: select(table, kind="cluster", n=3, ordering=o) for o in orderings} or {
        "": select(table, kind="cluster", n=3)
    }
    styles = {"R1234": dict(color="tab:orange", ls="--"), "": dict(color="tab:blue", ls=":")}
    for ax, occ in zip(axes.ravel(), OCCUPATIONS, strict=True):
        col = f"{CLUSTER3}_{occ}"
        if col in sim:
            sim_errorbar(
                ax,
                sim["density"],
                sim[col],
                sim.get(f"{col}_stderr"),
                fmt="-",
                lw=1.2,
                label="simulation",
                unrelaxed=unrelaxed_mask(sim),
            )
        for o, theory in theories.items():
            name = f"3-cluster {o}".strip()
            theory_line(ax, theory, col, lw=2, label=name, **styles.get(o, styles[""]))
        ax.set_title(f"$P({','.join(occ)})$", fontsize="medium")
        ax.set_xlim(0, 1)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("density $c$")
    axes[0, 0].legend(fontsize="x-small")
    params = sorted(set(table["p"])) if "p" in table else []
    fig.suptitle(f"{title}: $v_{{max}}=2$, " + ", ".join(f"$p={q:g}$" for q in params))
    return fig


def fig_jam_sizes(table: pd.DataFrame, *, nmax: int = 15) -> Figure:
    """Draw Sec. 4.4: the jam-size distribution ``C_n`` (n consecutive occupied cells).

    Simulation vs COMF (purely exponential) vs cluster approximations, log scale.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep rows at one vmax, p and density: a simulation, ``comf`` and ``cluster`` rows
        (one per ``n``) with the columns ``jam_size_n``; the first row of each method is
        drawn.
    nmax : int
        Largest jam size drawn.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.

    References
    ----------
    Eq. (COMFjamdist) and the 2-cluster ``C_n^{(2)}`` of Sec. 4.4.
    """
    fig, axes = new_figure()
    ax = axes[0, 0]
    styles = {"comf": dict(color="tab:purple", ls="--", marker="s", mfc="none")}
    for i, ((kind, n), rows) in enumerate(_by_method(table)):
        row = rows.iloc[0]
        idx, val, err = _array(row, JAM_SIZE)
        sel = (idx <= nmax) & (val > 0)
        if kind == "simulate":
            sim_errorbar(ax, idx[sel], val[sel], err[sel], fmt="o", label="simulation",
                         unrelaxed=bool(unrelaxed_mask(rows.iloc[:1])[0]))  # fmt: skip
            continue
        style = styles.get(
            kind,
            dict(color=CLUSTER_COLORS[i % len(CLUSTER_COLORS)], ls="-", marker="^", mfc="none"),
        )
        ax.plot(idx[sel], val[sel], label=label(kind, n), ms=4, **style)
    ax.set_yscale("log")
    # Theory tails fall far below anything a simulation can see; keep the plot readable.
    ax.set_ylim(bottom=max(ax.get_ylim()[0], 1e-9))
    ax.set_xlabel("jam size $n$")
    ax.set_ylabel("$C_n$")
    desc = ", ".join(
        f"{name}={sorted(set(table[col]))[0]:g}"
        for name, col in [("$v_{max}$", "vmax"), ("$p$", "p"), ("$c$", "density")]
        if col in table
    )
    ax.set_title(f"Jam sizes: {desc}")
    ax.legend(fontsize="small")
    return fig


def _by_method(table: pd.DataFrame):
    n = table["n"] if "n" in table else pd.Series(np.nan, index=table.index)
    keys = list(zip(table["kind"], n, strict=True))
    seen: dict = {}
    for key, (_, row) in zip(keys, table.iterrows(), strict=True):
        k = (key[0], None if pd.isna(key[1]) else key[1])
        seen.setdefault(k, []).append(row)
    return [(k, pd.DataFrame(rows)) for k, rows in seen.items()]
