"""Open roads: phase diagrams over (alpha, beta) and the maximal-current density profile."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ._style import new_figure

__all__ = ["fig_open_phase", "fig_open_profile", "fig_open_vmax1"]


def _grid(rows: pd.DataFrame, col: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the cell edges of the rates and ``col`` as a (beta, alpha) array for pcolormesh."""
    alphas = np.sort(rows["alpha"].unique())
    betas = np.sort(rows["beta"].unique())
    values = (
        rows.pivot_table(index="beta", columns="alpha", values=col)
        .reindex(index=betas, columns=alphas)
        .to_numpy(float)
    )

    def edges(centres: np.ndarray) -> np.ndarray:
        if len(centres) == 1:
            return np.array([0.0, 1.0])
        mid = (centres[1:] + centres[:-1]) / 2
        return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])

    return edges(alphas), edges(betas), values


def _heatmap(fig, ax, rows: pd.DataFrame, col: str, title: str, cmap: str) -> None:
    xe, ye, values = _grid(rows, col)
    mesh = ax.pcolormesh(xe, ye, values, cmap=cmap, shading="flat")
    fig.colorbar(mesh, ax=ax, label=title)
    ax.set_xlabel(r"entrance probability $\alpha$")
    ax.set_ylabel(r"exit probability $\beta$")
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_aspect("equal")


def _boundaries(ax, critical: float, label: bool) -> None:
    """Draw the exact vmax = 1 phase boundaries and label the phases.

    The boundaries are alpha = beta < alpha_c (coexistence) and the edges of the
    maximal-current square.
    """
    kw = dict(color="white", lw=2.0)
    coexistence = r"exact: $\alpha = \beta < \alpha_c$"
    ax.plot([0, critical], [0, critical], ls="--", **kw, label=coexistence if label else None)
    ax.plot([critical, critical], [critical, 1], ls="-", **kw,
            label=r"exact: $\alpha_c = \beta_c = 1 - \sqrt{p}$" if label else None)  # fmt: skip
    ax.plot([critical, 1], [critical, critical], ls="-", **kw)
    for x, y, text in [(0.2, 0.75, "LD"), (0.75, 0.2, "HD"), (0.75, 0.75, "MC")]:
        ax.text(x, y, text, color="white", ha="center", va="center", fontsize=12, weight="bold")


def fig_open_vmax1(sim: pd.DataFrame, comparison: pd.DataFrame, *, p: float, critical: float):
    """Draw the vmax = 1 open road: simulated current and bulk density against the exact.

    The simulated current and bulk density over (alpha, beta) with the exact phase
    boundaries, and the simulated current against the exact one.

    Parameters
    ----------
    sim : pandas.DataFrame
        Rows of kind ``open`` (``alpha``, ``beta``, ``current``, ``bulk_density``).
    comparison : pandas.DataFrame
        One row per point with ``phase``, ``limit``, ``correction``, ``current`` and
        ``current_stderr`` (:func:`nasch.report._claims_open.open_vmax1_comparison`).
    p : float
        The braking probability, for the titles.
    critical : float
        The critical rate ``alpha_c = beta_c = 1 - sqrt(p)`` of the phase boundaries.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: current, bulk density, and simulation minus exact current (±1 s.e.).
    """
    fig, axes = new_figure(3, 1, width=4.6, height=4.0)
    _heatmap(fig, axes[0, 0], sim, "current", "current J", "viridis")
    _heatmap(fig, axes[0, 1], sim, "bulk_density", r"bulk density $\rho$", "coolwarm")
    for k, ax in enumerate(axes[0, :2]):
        _boundaries(ax, critical, label=k == 0)
        ax.set_title(f"simulation, vmax=1, p={p:g}")
    axes[0, 0].legend(loc="lower right", fontsize=7, facecolor="0.5", labelcolor="white")
    ax = axes[0, 2]
    colours = {"low-density": "tab:blue", "high-density": "tab:red",
               "maximal-current": "tab:green", "coexistence": "0.5"}  # fmt: skip
    for phase, rows in comparison.groupby("phase"):
        expected = rows["limit"] + rows["correction"]
        ax.errorbar(expected, rows["current"] - expected, yerr=rows["current_stderr"], fmt="o",
                    ms=4, color=colours.get(phase, "k"), label=phase)  # fmt: skip
    ax.axhline(0.0, color="k", lw=1, label="exact")
    ax.set_xlabel("exact J (long road; + b/L + c/L² in MC)")
    ax.set_ylabel(r"$J_\mathrm{sim} - J_\mathrm{exact}$")
    ax.set_title("simulation vs exact (±1 s.e.)")
    ax.legend(fontsize=7)
    return fig


def fig_open_phase(sim: pd.DataFrame, ps) -> object:
    """Draw the simulated current and bulk density over (alpha, beta), one row per ``p``.

    Parameters
    ----------
    sim : pandas.DataFrame
        Rows of kind ``open`` at one vmax (``p``, ``alpha``, ``beta``, ``current``,
        ``bulk_density``).
    ps : iterable of float
        The braking probabilities, one row of panels each, top to bottom.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels per ``p``: current and bulk density.
    """
    ps = list(ps)
    fig, axes = new_figure(2, len(ps), width=4.6, height=4.0)
    vmax = int(sim["vmax"].iloc[0])
    for i, p in enumerate(ps):
        rows = sim[np.isclose(sim["p"], p)]
        _heatmap(fig, axes[i, 0], rows, "current", "current J", "viridis")
        _heatmap(fig, axes[i, 1], rows, "bulk_density", r"bulk density $\rho$", "coolwarm")
        for ax in axes[i]:
            ax.set_title(f"simulation, vmax={vmax}, p={p:g}")
    return fig


def fig_open_profile(mean: np.ndarray, fit: dict, *, exponent: float = 2.0 / 3.0):
    """Draw the mean density profile and its excess over the fitted bulk density.

    The profile (left) and its excess over the fitted bulk density against the distance
    from the entrance on log scales (right), with the fit and ``x^-exponent``.

    Parameters
    ----------
    mean : array_like of float
        The mean density of each cell, from the entrance (``x = 1``) on.
    fit : dict
        ``rho_b``, ``amplitude``, ``exponent``, ``exponent_err``, ``x_min``, ``x_max``: the
        fit ``rho(x) - rho_b = amplitude x^-exponent`` over ``x_min``..``x_max``.
    exponent : float
        The exponent of the reference line ``x^-exponent`` (labelled ``x^{-2/3}``), drawn
        through the fit at ``x_min``.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels; grey lines mark the fit range.
    """
    mean = np.asarray(mean, float)
    x = np.arange(1, len(mean) + 1, dtype=float)
    fig, axes = new_figure(2, 1, width=4.8, height=3.8)
    ax = axes[0, 0]
    ax.plot(x, mean, ".", ms=2, color="tab:blue", label=r"simulation $\rho(x)$")
    bulk = rf"fitted $\rho_b$ = {fit['rho_b']:.4f}"
    ax.axhline(fit["rho_b"], color="k", ls="--", lw=1, label=bulk)
    ax.set_xlabel("distance from the entrance x (cells)")
    ax.set_ylabel(r"density $\rho(x)$")
    ax.set_ylim(0, min(1.0, 1.2 * float(np.nanmax(mean[5:]))))
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    excess = mean - fit["rho_b"]
    keep = excess > 0
    ax.loglog(x[keep], excess[keep], ".", ms=2, color="tab:blue", label=r"$\rho(x) - \rho_b$")
    xs = np.arange(fit["x_min"], fit["x_max"], dtype=float)
    ax.loglog(xs, fit["amplitude"] * xs ** (-fit["exponent"]), "r-", lw=2,
              label=f"fit: a = {fit['exponent']:.3f} ± {fit['exponent_err']:.3f}")  # fmt: skip
    ax.loglog(xs, fit["amplitude"] * xs[0] ** (exponent - fit["exponent"]) * xs ** (-exponent),
              "k:", lw=1.5, label=r"$x^{-2/3}$")  # fmt: skip
    for edge in (fit["x_min"], fit["x_max"]):
        ax.axvline(edge, color="0.6", lw=0.8)
    ax.set_xlabel("distance from the entrance x (cells)")
    ax.set_ylabel(r"$\rho(x) - \rho_b$")
    ax.set_title("grey lines: fit range")
    ax.legend(fontsize=8)
    return fig
