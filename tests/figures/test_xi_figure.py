"""The Sec. 4.3 correlation-length figure: a series with error bars per vmax, the fitted
lines over their fit ranges, the exact vmax = 1 curve on its own fine grid, open markers for
points that failed the drift check, and a legend that names each drawn artist."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.container import ErrorbarContainer

from nasch import figures as F


def test_xi_figure_series_fits_exact_and_unrelaxed(tmp_path):
    ps = np.array([0.005, 0.01, 0.02, 0.1])
    sim = pd.concat([pd.DataFrame({"vmax": v, "p": ps, "xi": a * ps**-0.5,
                                   "xi_stderr": 0.02 * a * ps**-0.5,
                                   "relaxed": [v != 5, True, True, True]})
                     for v, a in ((1, 0.5), (2, 1.0), (5, 3.0))], ignore_index=True)  # fmt: skip
    fits = pd.DataFrame(
        {
            "vmax": [1, 2],
            "slope": [-0.5, -0.55],
            "stderr": [0.01, 0.02],
            "intercept": [np.log(0.5), 0.0],
            "p_min": 0.005,
            "p_max": 0.02,
        }
    )
    grid = np.geomspace(0.002, 0.9, 200)
    exact = pd.DataFrame({"p": grid, "xi": 0.5 * grid**-0.5})
    fig = F.fig_xi_vmax(sim, fits, exact)
    (ax,) = fig.axes
    assert ax.get_xscale() == ax.get_yscale() == "log"
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert [len(c.lines[0].get_xdata()) for c in bars] == [4, 4, 3]
    assert all(c.has_yerr for c in bars)
    lines = {line.get_label(): line for line in ax.get_lines()
             if not line.get_label().startswith("_")}  # fmt: skip
    assert len(lines[r"exact $v_{max}=1$, Eq. (corrlength)"].get_xdata()) == 200
    fit2 = lines[r"fit $v_{max}=2$: slope -0.550 ± 0.020"]
    assert fit2.get_linestyle() == "--"
    assert np.isclose(fit2.get_xdata().min(), 0.005) and np.isclose(fit2.get_xdata().max(), 0.02)
    assert np.allclose(fit2.get_ydata(), fit2.get_xdata() ** -0.55)
    unrelaxed = lines[r"$v_{max}=5$: not relaxed (drift check)"]
    assert list(unrelaxed.get_xdata()) == [0.005] and unrelaxed.get_markerfacecolor() == "none"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert set(lines) <= set(legend) and len(legend) == len(lines) + len(bars)
    assert F.save_figure(fig, tmp_path / "xi")[0].read_bytes()[:4] == b"\x89PNG"
