"""The open-road figures drawn from synthetic tables: one heatmap per quantity and p, the
exact boundaries, the fit on the profile."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.collections import QuadMesh

from nasch.figures import fig_open_phase, fig_open_profile, fig_open_vmax1

RATES = np.array([0.125, 0.375, 0.625, 0.875])


def _sim(vmax=1, ps=(0.25,)):
    a, b = np.meshgrid(RATES, RATES, indexing="ij")
    frames = [
        pd.DataFrame(
            {
                "kind": "open",
                "vmax": vmax,
                "p": p,
                "alpha": a.ravel(),
                "beta": b.ravel(),
                "current": np.minimum(a, b).ravel() / 4,
                "bulk_density": (1 + b - a).ravel() / 2,
            }
        )
        for p in ps
    ]
    return pd.concat(frames, ignore_index=True)


def _meshes(ax):
    return [c for c in ax.collections if isinstance(c, QuadMesh)]


def test_vmax1_figure_has_two_heatmaps_with_boundaries_and_the_comparison():
    sim = _sim()
    cmp = sim.assign(phase="low-density", limit=sim["current"], correction=0.0,
                     current_stderr=1e-3)  # fmt: skip
    fig = fig_open_vmax1(sim, cmp, p=0.25, critical=0.5)
    axes = fig.axes
    assert len(axes) == 5  # three panels and two colour bars
    mesh = _meshes(axes[0])[0]
    # The cells are the grid's: 4 x 4, values in (beta, alpha) order.
    values = np.asarray(mesh.get_array()).reshape(4, 4)
    np.testing.assert_allclose(values[0], np.minimum(RATES, RATES[0]) / 4)
    xs = [tuple(line.get_xdata()) for line in axes[0].lines]
    assert (0.5, 0.5) in xs and (0, 0.5) in xs  # alpha = alpha_c and the coexistence line
    assert axes[2].get_xlabel().startswith("exact J")


def test_phase_figure_has_one_row_per_p():
    fig = fig_open_phase(_sim(5, (0.25, 0.5)), (0.25, 0.5))
    meshes = [ax for ax in fig.axes if _meshes(ax) and ax.get_label() != "<colorbar>"]
    assert len(meshes) == 4
    assert sum(ax.get_label() == "<colorbar>" for ax in fig.axes) == 4
    assert "p=0.5" in meshes[-1].get_title()


def test_profile_figure_draws_the_fit_over_its_range():
    x = np.arange(1, 401, dtype=float)
    mean = 0.1 + 0.5 * x ** (-2 / 3)
    fit = dict(rho_b=0.1, amplitude=0.5, exponent=0.66, exponent_err=0.02, x_min=16, x_max=100)
    fig = fig_open_profile(mean, fit)
    right = fig.axes[1]
    assert right.get_xscale() == "log" and right.get_yscale() == "log"
    fitted = [line for line in right.lines if "a = 0.660" in str(line.get_label())]
    assert len(fitted) == 1 and fitted[0].get_xdata()[0] == 16
