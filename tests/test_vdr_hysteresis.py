"""VDR hysteresis (vmax=5, p0=0.5, p=0.01): two branches inside c ~ 0.1..1/6, one outside.

Rings of 500 cells, 4 replicas, warm-up 1000 and 2000 measured steps at seed 3; K = 4.
"""

from __future__ import annotations

import numpy as np
import pytest

from nasch.simulate import simulate

VDR = [0.5] + [0.01] * 5
K = 4.0


def _branches(c):
    kw = dict(length=500, density=c, steps=2000, warmup=1000, replicas=4, seed=3,
              observables=["flow"])  # fmt: skip
    up = simulate(5, VDR, init="free-flow", **kw).flow
    down = simulate(5, VDR, init="megajam", **kw).flow
    return up.value - down.value, np.hypot(up.stderr, down.stderr)


def test_inside_the_range_the_free_flow_branch_is_far_above_the_megajam_one():
    d, se = _branches(0.14)
    assert d > K * se and d > 0.1


@pytest.mark.parametrize("c", [0.2, 0.25])
def test_above_the_range_the_branches_agree_within_k_standard_errors(c):
    d, se = _branches(c)
    assert abs(d) <= K * se


def test_well_below_the_range_both_are_free_flow():
    # Both at about (vmax - p) c; the megajam's platoons relax slowly, a deficit of ~1e-4
    # that can be a few standard errors, so the bound is on the flow.
    d, _ = _branches(0.05)
    assert abs(d) < 1e-3
