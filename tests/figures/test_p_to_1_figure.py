"""The Sec. 5.3 p -> 1 figure: deviation vs n and vs 1 - p, drawn from a deviations table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from nasch import figures as F

PS = (0.75, 0.9, 0.99)
NS = (2, 3, 4, 5)


def _dev() -> pd.DataFrame:
    rows = [{"p": p, "method": "cluster", "n": float(n), "rel_dev": 0.1 * 0.5**n / (1 - p),
             "resolution": 1e-3} for p in PS for n in NS]  # fmt: skip
    rows += [{"p": p, "method": "comf", "n": np.nan, "rel_dev": 0.1, "resolution": 1e-3}
             for p in PS]  # fmt: skip
    return pd.DataFrame(rows)


def test_one_line_per_p_and_per_n_on_log_axes(tmp_path):
    fig = F.fig_p_to_1(_dev())
    left, right = fig.axes
    assert left.get_yscale() == "log" and right.get_xscale() == right.get_yscale() == "log"
    labels = [t.get_text() for t in left.get_legend().get_texts()]
    assert labels[: len(PS)] == [f"$p={p:g}$" for p in PS] and "COMF" in labels
    lines = {line.get_label(): line for line in left.get_lines()}
    # The p = 0.99 line carries that p's deviations, n by n.
    y = np.asarray(lines["$p=0.99$"].get_ydata(), float)
    np.testing.assert_allclose(y, [0.1 * 0.5**n / 0.01 for n in NS])
    right_labels = [t.get_text() for t in right.get_legend().get_texts()]
    assert right_labels == [f"{n}-cluster" for n in NS] + ["COMF"]
    x = np.asarray(right.get_lines()[0].get_xdata(), float)
    np.testing.assert_allclose(np.sort(x), sorted(1 - np.asarray(PS)))
    paths = F.save_figure(fig, tmp_path / "p_to_1")
    assert paths[0].read_bytes()[:4] == b"\x89PNG"
