"""Sec. 5.3, p -> 1: the n-cluster and COMF deviations, their trends and the verdict."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.report import SIZES, ReportData
from nasch.report._claims_p_to_1 import (
    SWEEP,
    c_p_to_1,
    deviations,
    geometric_rate,
    power_in_1_minus_p,
)

PS = (0.75, 0.9, 0.99)
C = (0.2, 0.5)
NS = (1, 2, 3, 4)
ERR = 1e-5


def _table(cluster_dev, comf_dev: float, drift: float = 0.0) -> pd.DataFrame:
    """Simulation flow 0.1 at every p and density; the n-cluster flow off by
    ``cluster_dev(n, p)`` (relative), COMF by ``comf_dev``."""
    rows = []
    for p in PS:
        for c in C:
            rows.append({"kind": "simulate", "vmax": 2, "p": p, "density": c, "flow": 0.1,
                         "flow_stderr": ERR, "drift_flow": drift})  # fmt: skip
            rows.append({"kind": "comf", "vmax": 2, "p": p, "density": c,
                         "flow": 0.1 * (1 + comf_dev)})  # fmt: skip
            for n in NS:
                rows.append({"kind": "cluster", "vmax": 2, "p": p, "density": c, "n": n,
                             "flow": 0.1 * (1 + cluster_dev(n, p) * (c == 0.5))})  # fmt: skip
    return pd.DataFrame(rows)


def _data(table) -> ReportData:
    return ReportData(size=SIZES["tiny"], seed=0, tables={SWEEP: table})


def test_fits_recover_a_geometric_rate_and_a_power():
    n = np.arange(3, 8)
    assert geometric_rate(n, 0.3 * 0.5**n) == pytest.approx(0.5)
    p = np.array([0.75, 0.9, 0.99])
    assert power_in_1_minus_p(p, 2 * (1 - p) ** 1.5) == pytest.approx(1.5)
    assert np.isnan(geometric_rate([3], [0.1]))


def test_deviations_take_the_largest_density_and_the_resolution():
    dev = deviations(_table(lambda n, p: 0.1 * 0.5**n, 0.2))
    row = dev[(dev["method"] == "cluster") & (dev["n"] == 2) & (dev["p"] == 0.9)].iloc[0]
    assert row["density"] == 0.5 and row["rel_dev"] == pytest.approx(0.025)
    assert row["z"] == pytest.approx(0.0025 / ERR) and row["resolution"] == pytest.approx(4e-4)


def test_deviation_falling_with_1_minus_p_approaches_exactness():
    claim = c_p_to_1(_data(_table(lambda n, p: 0.5**n * (1 - p), 0.2)))
    assert claim.verdict == "holds"
    assert "rate per n 0.5 " in claim.numbers and "approaches exactness" in claim.numbers


def test_deviation_growing_as_p_to_1_is_not_exact_at_fixed_n():
    claim = c_p_to_1(_data(_table(lambda n, p: 0.5**n * 0.01 / (1 - p), 0.5)))
    assert claim.verdict == "holds" and "does not become exact at fixed n" in claim.numbers


def test_cluster_not_much_better_and_comf_unresolved():
    # 4-cluster 0.05 off, COMF 0.1: closer, but not three times.
    assert c_p_to_1(_data(_table(lambda n, p: 0.05, 0.1))).verdict == "partly"
    # COMF within 4 s.e. (resolution 4e-4) and the cluster farther off: nothing holds.
    claim = c_p_to_1(_data(_table(lambda n, p: 0.05, 2e-4)))
    assert claim.verdict == "does not hold"


def test_unrelaxed_simulations_are_reported_and_fail_the_comf_criterion():
    claim = c_p_to_1(_data(_table(lambda n, p: 0.5**n, 0.2, drift=9.0)))
    assert "not relaxed (drift 9 s.e.)" in claim.numbers and claim.verdict == "partly"


def test_missing_sweep_is_a_lookup_error():
    with pytest.raises(LookupError):
        c_p_to_1(ReportData(size=SIZES["tiny"], seed=0))
