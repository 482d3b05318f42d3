"""Sec. 5.4: the three p = 0 structures, classified per car, and the claim's verdicts."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from kernel_helpers import cells_of
from nasch.lattice import parse_configuration
from nasch.report._claims_p0 import c_p0_structures, p0_structures, structure_of_cars
from nasch.report._compare import FAILS, HOLDS, PARTLY
from nasch.report._data import ReportData
from nasch.report._plan import SIZES


def _cells(config: str) -> np.ndarray:
    return cells_of(*parse_configuration(config, vmax=2), len(config))


@pytest.mark.parametrize(
    ("config", "label", "gaps"),
    [("0000", "jam", [0, 0, 0, 0]), (".1.1.1", "slow", [1, 1, 1]),
     ("..2..2...2", "free", [2, 3, 2])],
)  # fmt: skip
def test_each_ideal_structure_is_all_of_one_kind(config, label, gaps):
    got_gaps, labels = structure_of_cars(_cells(config), 2)
    assert list(got_gaps) == gaps and set(labels) == {label}


def test_a_mixed_ring_has_its_transition_cars():
    # "..20": a 2-car about to stop behind the jam; "0.1": the jam's front car, at rest with a
    # free cell; then a slow car, a 1-car with two free cells (accelerating) and "2.1": a 2-car
    # with one free cell.
    gaps, labels = structure_of_cars(_cells("..2000.1.1..2.1"), 2)
    assert list(gaps) == [0, 0, 0, 1, 1, 2, 1, 2]
    assert list(labels) == ["transition", "jam", "jam", "transition", "slow", "transition",
                            "transition", "transition"]  # fmt: skip


def _claim(table):
    return c_p0_structures(ReportData(size=SIZES["tiny"], seed=0, extras={"p0_structures": table}))


@pytest.fixture(scope="module")
def table():
    return p0_structures(SIZES["tiny"], 0)


def test_the_table_adds_up_and_is_relaxed(table):
    assert table["relaxed"].all()
    for _, rows in table.groupby("density"):
        by = rows.set_index("structure")
        assert by.loc[["jam", "slow", "free", "transition"], "cars"].sum() == by.loc["all", "cars"]
        gaps = by.loc["all", ["gap_0", "gap_1", "gap_2", "gap_3"]]
        assert gaps.sum() == pytest.approx(1, abs=1e-12)
        # The mean headway of the ring is (1 - c)/c; no headway > 2 survives at c > 1/3.
        assert by.loc["all", "gap_3"] == 0
    assert _claim(table).verdict == PARTLY


def _shares(inside: float) -> pd.DataFrame:
    rows = []
    for c in (0.4, 0.5):
        for name, frac in [("all", 1.0), ("jam", inside / 3), ("slow", inside / 3),
                           ("free", inside / 3), ("transition", 1 - inside)]:  # fmt: skip
            rows.append({"density": c, "structure": name, "cars": 0, "fraction": frac,
                         "relaxed": True, "gap_0": 0.5, "gap_1": 0.5, "gap_2": 0.0,
                         "gap_3": 0.0, "mean_run": 2.0})  # fmt: skip
    return pd.DataFrame(rows)


def test_the_verdict_follows_the_share_in_structures():
    assert _claim(_shares(0.95)).verdict == HOLDS
    assert _claim(_shares(0.7)).verdict == PARTLY
    assert _claim(_shares(0.4)).verdict == FAILS
    stale = _shares(0.95)
    stale.loc[0, "relaxed"] = False
    assert _claim(stale).verdict.startswith("not relaxed")


def test_a_short_warmup_is_seen_as_not_relaxed():
    size = dataclasses.replace(SIZES["tiny"], slow_warmup=2)
    assert not p0_structures(size, 0)["relaxed"].all()
