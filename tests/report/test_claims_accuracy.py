"""Sec. 4.1 as an accuracy statement: COMF's error between the 2- and 3-cluster errors."""

from __future__ import annotations

import numpy as np
import pandas as pd

from nasch.report import SIZES, ReportData
from nasch.report._claims_accuracy import SWEEPS, between_in_accuracy, c_comf_accuracy_between

C = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
ERR = 1e-4


def _table(comf_error: np.ndarray, p: float) -> pd.DataFrame:
    """Simulation flow 0.2 everywhere; 2-cluster 0.05 low, 3-cluster 0.005 high, COMF off by
    ``comf_error`` (signed)."""
    sim = pd.DataFrame({"kind": "simulate", "vmax": 2, "p": p, "density": C, "flow": 0.2,
                        "flow_stderr": ERR})  # fmt: skip

    def theory(flow, **where):
        return pd.DataFrame({"vmax": 2, "p": p, "density": C, "flow": flow, **where})

    return pd.concat(
        [
            sim,
            theory(0.15, kind="cluster", n=2, ordering="R2341"),
            theory(0.205, kind="cluster", n=3, ordering="R2341"),
            theory(0.2 + comf_error, kind="comf"),
        ],
        ignore_index=True,
    )


def _data(comf_errors) -> ReportData:
    tables = {
        s: _table(np.asarray(e), float(s.split("_p")[1]))
        for s, e in zip(SWEEPS, comf_errors, strict=True)
    }
    return ReportData(size=SIZES["tiny"], seed=0, tables=tables)


def test_accuracy_and_value_readings_differ():
    sim, err = np.full(3, 0.2), np.full(3, ERR)
    flows = {"c2": np.full(3, 0.15), "c3": np.full(3, 0.205), "comf": np.array([0.21, 0.19, 0.1])}
    accuracy, value = between_in_accuracy(sim, err, flows)
    # 0.21: error 0.01 between 0.005 and 0.05 but value above both; 0.19: both; 0.1: neither.
    assert accuracy.tolist() == [True, True, False]
    assert value.tolist() == [False, True, False]


def test_the_row_holds_partly_and_fails_with_the_errors():
    between = np.full(C.size, 0.02)  # error 0.02: between 0.005 and 0.05
    worse = np.full(C.size, -0.08)  # error 0.08: worse than the 2-cluster approximation
    assert c_comf_accuracy_between(_data([between] * 4)).verdict == "holds"
    assert c_comf_accuracy_between(_data([between, worse, worse, worse])).verdict == "partly"
    claim = c_comf_accuracy_between(_data([worse] * 4))
    assert claim.verdict == "does not hold" and "error between at 0/6" in claim.numbers
