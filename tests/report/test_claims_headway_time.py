"""Sec. 4.5: the claim rows on the distance between jams and the time headway, and the
figure, on synthetic sweep tables made from the theory itself."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.figures import fig_time_headways
from nasch.report import SIZES, ReportData
from nasch.report._claims_headway_time import (
    SHOWN,
    SWEEP,
    c_jam_distance_exact_vmax1,
    c_time_headway_comf,
    theory_rows,
)
from nasch.report._plan import HEADWAY_TIME
from nasch.theory import jam_distances

LENGTH = 1000
ERR = 1e-3


def _table(shift_vmax1: float = 0.0, shift_vmax5: float = 0.2) -> pd.DataFrame:
    """Simulation rows equal to the theory (vmax=1: the exact ring of LENGTH cells) plus
    ``shift`` in the entry t = 2 / d = 2, with standard errors ``ERR``."""
    rows = []
    for _, th in theory_rows().iterrows():
        vmax, c = int(th["vmax"]), float(th["density"])
        row = {"kind": "simulate", "vmax": vmax, "p": 0.5, "density": c, "length": LENGTH}
        ring = jam_distances(1, 0.5, c, d_max=SHOWN, length=LENGTH) if vmax == 1 else None
        shift = shift_vmax1 if vmax == 1 else shift_vmax5
        for stem in ("time_headway", "jam_distance"):
            for i in range(1, SHOWN + 1):
                value = th[f"{stem}_{i}"]
                if stem == "jam_distance" and ring is not None:
                    value = ring[i - 1]
                row[f"{stem}_{i}"] = value + (shift if i == 2 else 0.0)
                row[f"{stem}_{i}_stderr"] = ERR
        rows.append(row)
    return pd.DataFrame(rows)


def _data(table: pd.DataFrame) -> ReportData:
    return ReportData(size=SIZES["tiny"], seed=0, tables={SWEEP: table})


def test_rows_hold_when_the_simulation_is_the_theory():
    data = _data(_table())
    jam = c_jam_distance_exact_vmax1(data)
    assert jam.verdict == "holds" and jam.section == "4.5"
    assert "c=0.1, L=1000: max |z| = 0 over 30 distances" in jam.numbers
    headway = c_time_headway_comf(data)
    assert headway.verdict == "holds"
    assert "vmax=5 c=0.1: max |z| = 200" in headway.numbers  # the shift 0.2 in 1e-3


def test_rows_fail_on_a_resolved_deviation():
    data = _data(_table(shift_vmax1=5 * ERR))
    assert c_jam_distance_exact_vmax1(data).verdict == "does not hold"
    assert c_time_headway_comf(data).verdict == "partly"
    # COMF agreeing at vmax=5 contradicts the row too.
    assert c_time_headway_comf(_data(_table(shift_vmax5=0.0))).verdict == "partly"


def test_rows_need_the_sweep():
    with pytest.raises(LookupError):
        c_time_headway_comf(ReportData(size=SIZES["tiny"], seed=0, tables={}))


def test_theory_rows_cover_the_sweep():
    rows = theory_rows()
    assert sorted(zip(rows["vmax"], rows["density"], strict=True)) == sorted(
        (v, c) for v, ds in HEADWAY_TIME.items() for c in ds
    )
    assert np.allclose(rows.filter(like="time_headway_").sum(axis=1)[rows["vmax"] == 5], 1)


def test_figure_draws_four_log_panels_with_simulation_and_theory():
    both = pd.concat([_table(), theory_rows()], ignore_index=True)
    fig = fig_time_headways(both)
    axes = fig.axes
    assert len(axes) == 4 and all(ax.get_yscale() == "log" for ax in axes)
    for ax in axes:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert sum(s.startswith("simulation") for s in labels) == 2
        assert sum(not s.startswith("simulation") for s in labels) == 2
    assert axes[2].get_legend().get_texts()[0].get_text() == "exact c=0.1"
