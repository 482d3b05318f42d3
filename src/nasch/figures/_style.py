"""Shared figure helpers: a pyplot-free Figure, labels and line styles, atomic saving."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pandas as pd

# A bare Figure renders PNG with the Agg canvas and SVG with the SVG canvas; pyplot and its
# global state (current figure, interactive backend) are never touched.
from matplotlib.figure import Figure

from .._io import atomic_write
from ..observables.result import DRIFT_LIMIT

__all__ = [
    "UNRELAXED_LABEL",
    "label",
    "mark_unrelaxed",
    "new_figure",
    "save_figure",
    "select",
    "sim_errorbar",
    "theory_line",
    "unrelaxed_mask",
]

#: Legend text of the ring drawn around a simulation point that failed the drift check.
UNRELAXED_LABEL = f"not relaxed (|drift| > {DRIFT_LIMIT:g} s.e.)"

#: The paper's symbols for the simulation (bullets) and each method's line style.
STYLES = {
    "exact": dict(color="k", ls="-"),
    "mf": dict(color="tab:red", ls="--"),
    "pmf": dict(color="tab:green", ls="-."),
    "comf": dict(color="tab:purple", ls="-"),
}
CLUSTER_COLORS = ["tab:orange", "tab:blue", "tab:cyan", "tab:olive", "tab:brown", "tab:pink"]


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 5.0, height: float = 3.8):
    """Make a :class:`~matplotlib.figure.Figure` (no pyplot global state) and its axes array.

    Parameters
    ----------
    ncols, nrows : int
        Panels per row and rows of panels.
    width, height : float
        Size of one panel in inches; the figure is ``width * ncols`` by ``height * nrows``,
        with the constrained layout.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure, not attached to pyplot.
    axes : ndarray of matplotlib.axes.Axes, shape (nrows, ncols)
        Always two-dimensional, even for one panel.
    """
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def label(kind: str, n: float | None = None) -> str:
    """Return the legend text of a sweep kind (``"cluster"`` with ``n`` -> ``"3-cluster"``).

    Parameters
    ----------
    kind : str
        A sweep kind (``"simulate"``, ``"mf"``, ``"pmf"``, ``"comf"``, ``"cluster"``, ...).
    n : float, optional
        The cluster size of a ``"cluster"`` row; ``None`` or NaN: just ``"cluster"``.

    Returns
    -------
    str
        ``"simulation"``, ``"MF"``, ``"pMF"``, ``"COMF"``, ``"<n>-cluster"``, or ``kind``
        itself for any other kind.
    """
    if kind == "cluster":
        return f"{int(n)}-cluster" if n is not None and np.isfinite(n) else "cluster"
    return {"simulate": "simulation", "mf": "MF", "pmf": "pMF", "comf": "COMF"}.get(kind, kind)


def select(table: pd.DataFrame, **where) -> pd.DataFrame:
    """Return the rows of ``table`` whose columns equal the given values, sorted by density.

    Parameters
    ----------
    table : pandas.DataFrame
        A sweep table.
    **where
        Column name and value; numbers are compared to within 1e-12 (absolute), other
        values (strings, bools) exactly.

    Returns
    -------
    pandas.DataFrame
        The matching rows, sorted by ``density`` where the table has that column; no rows
        when a named column is missing.
    """
    mask = np.ones(len(table), dtype=bool)
    for col, value in where.items():
        if col not in table.columns:
            return table.iloc[0:0]
        column = table[col]
        if isinstance(value, float | int) and not isinstance(value, bool):
            mask &= np.isclose(column.astype(float), value, rtol=0, atol=1e-12)
        else:
            mask &= (column == value).to_numpy()
    out = table[mask]
    return out.sort_values("density") if "density" in out.columns else out


def unrelaxed_mask(rows: pd.DataFrame) -> np.ndarray:
    """Tell which simulation rows failed the drift check.

    A row fails when its flow drifts between the halves of the measurement by more than
    ``DRIFT_LIMIT`` standard errors (column ``drift_flow``; NaN, a check that could not be
    made, is no failure).

    Parameters
    ----------
    rows : pandas.DataFrame
        Simulation rows of a sweep table.

    Returns
    -------
    ndarray of bool, shape (len(rows),)
        True where the row failed; all false without a ``drift_flow`` column.
    """
    if "drift_flow" not in rows.columns:
        return np.zeros(len(rows), dtype=bool)
    drift = pd.to_numeric(rows["drift_flow"], errors="coerce").abs().to_numpy(float)
    return drift > DRIFT_LIMIT


def mark_unrelaxed(ax, x, y, mask) -> None:
    """Draw a red ring around each point of ``(x, y)`` where ``mask`` is true.

    The rings have the legend entry :data:`UNRELAXED_LABEL`, once per axes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes drawn on.
    x, y : array_like of float
        The points' coordinates.
    mask : array_like of bool
        Which points get a ring (:func:`unrelaxed_mask`); none: nothing is drawn.
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return
    labelled = UNRELAXED_LABEL in ax.get_legend_handles_labels()[1]
    ax.plot(np.asarray(x, float)[mask], np.asarray(y, float)[mask], ls="none", marker="o",
            ms=10, mfc="none", mec="tab:red", mew=1.5, zorder=5,
            label="_nolegend_" if labelled else UNRELAXED_LABEL)  # fmt: skip


def sim_errorbar(ax, x, y, err, *, unrelaxed=None, **kw) -> None:
    """Draw simulation points as bullets with error bars (standard errors; none when NaN).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes drawn on.
    x, y : array_like of float
        The points.
    err : array_like of float or None
        Standard errors of ``y``; ``None`` or all NaN: no error bars.
    unrelaxed : array_like of bool or bool, optional
        A boolean per point (:func:`unrelaxed_mask`), or a bool for all of them; those
        points get a red ring (:func:`mark_unrelaxed`).
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.errorbar`; the defaults are black bullets
        (``fmt="o"``, ``ms=3.5``, ``capsize=1.5``) labelled ``"simulation"``.
    """
    if unrelaxed is not None:
        mark_unrelaxed(ax, x, y, np.broadcast_to(np.asarray(unrelaxed, bool), np.shape(x)))
    err = None if err is None or not np.isfinite(np.asarray(err, float)).any() else err
    kw.setdefault("fmt", "o")
    kw.setdefault("color", "k")
    kw.setdefault("ms", 3.5)
    kw.setdefault("capsize", 1.5)
    kw.setdefault("label", "simulation")
    ax.errorbar(x, y, yerr=err, **kw)


def theory_line(ax, rows: pd.DataFrame, y: str, *, index: int = 0, **kw) -> None:
    """Draw one theory curve ``y`` vs density from sweep rows of a single method.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes drawn on.
    rows : pandas.DataFrame
        Rows of one method (and one ``n`` for ``cluster``), sorted by density; no rows, or
        no column ``y``: nothing is drawn.
    y : str
        The column drawn.
    index : int
        Which of the cluster colours a ``cluster`` curve takes.
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.plot`, over the method's style
        (:data:`STYLES`) and its legend text (:func:`label`).
    """
    if rows.empty or y not in rows.columns:
        return
    kind = rows["kind"].iloc[0]
    n = rows["n"].iloc[0] if "n" in rows.columns else None
    style = dict(STYLES.get(kind, {}))
    if kind == "cluster":
        style = dict(color=CLUSTER_COLORS[index % len(CLUSTER_COLORS)], ls="-")
    style.update(kw)
    style.setdefault("label", label(kind, n))
    ax.plot(rows["density"], rows[y], **style)


def save_figure(fig: Figure, stem: str | os.PathLike) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` atomically.

    The layout is solved once, for the PNG, so both files show the same arrangement.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (saved at 120 dpi; its layout engine is restored afterwards).
    stem : path
        The files' path without the suffix; missing directories are created.

    Returns
    -------
    list of pathlib.Path
        The PNG and the SVG file.

    Raises
    ------
    nasch._io.WriteError
        A file (or its directory) could not be written.
    """
    stem = Path(stem)
    paths = []
    engine = fig.get_layout_engine()
    try:
        for fmt in ("png", "svg"):
            buffer = io.BytesIO()
            fig.savefig(buffer, format=fmt, dpi=120)
            paths.append(atomic_write(stem.with_name(f"{stem.name}.{fmt}"), buffer.getvalue()))
            # The layout is solved once, for the first format: text layout dominates the
            # cost of saving, and both files must show the same arrangement anyway.
            fig.set_layout_engine("none")
    finally:
        fig.set_layout_engine(engine)
    return paths
