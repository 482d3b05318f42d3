"""Sec. 4.4: the m-cluster jam-size shape (argmax and exponential tail)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from nasch.report import SIZES, ReportData
from nasch.report._claims_jams_m import SWEEP, c_mcluster_jams, jam_shape

N = np.arange(1, 40)


def test_shape_of_a_geometric_tail_and_of_two_exponentials():
    geometric = np.where(N == 1, 0.5, 0.3 * 0.4 ** (N - 2))
    assert jam_shape(geometric, 3) == (1, True, 2)
    peaked = np.where(N <= 2, [0.2, 0.4, *[0] * 37][: N.size], 0.3 * 0.5 ** (N - 3))
    top, exponential, first = jam_shape(peaked, 3)
    assert top == 2 and exponential and first == 3
    mixed = 0.5 * 0.3**N + 0.5 * 0.6**N  # never one ratio
    assert jam_shape(mixed, 3)[1:] == (False, 0)


def _table(tail_ratio_2: float, tail_ratio_3: float, mixed: bool = False) -> pd.DataFrame:
    rows = []
    for m, r in ((2, tail_ratio_2), (3, tail_ratio_3)):
        for c in (0.2, 0.5):
            sizes = np.where(N == 1, 0.6, 0.4 * r ** (N - 2))
            if mixed:
                sizes = sizes + 0.1 * 0.9**N
            jams = {f"jam_size_{i}": v for i, v in zip(N, sizes, strict=True)}
            rows.append({"kind": "cluster", "n": m, "density": c, "vmax": 2, "p": 0.75, **jams})
    return pd.DataFrame(rows)


def test_the_row_holds_on_geometric_tails_and_fails_on_mixed_ones():
    data = ReportData(size=SIZES["tiny"], seed=0, tables={SWEEP: _table(0.3, 0.4)})
    assert c_mcluster_jams(data).verdict == "holds"
    bad = ReportData(size=SIZES["tiny"], seed=0, tables={SWEEP: _table(0.3, 0.4, mixed=True)})
    claim = c_mcluster_jams(bad)
    assert claim.verdict == "does not hold" and "at 0/2" in claim.numbers
