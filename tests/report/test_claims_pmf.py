"""Sec. 3.4: the claim comparing MF and both pMF variants with the simulation."""

import numpy as np
import pandas as pd

from nasch.report._claims_pmf import c_pmf_more_goe
from nasch.report._compare import FAILS, HOLDS, PARTLY
from nasch.report._data import ReportData
from nasch.report._plan import SIZES

DENS = [0.2, 0.4, 0.6, 0.8]


def _data(one_step, n_step, stderr=1e-4):
    sim = [{"kind": "simulate", "density": c, "flow": 0.2, "flow_stderr": stderr} for c in DENS]
    mf = [{"kind": "mf", "density": c, "flow": 0.1} for c in DENS]
    pmf = [{"kind": "pmf", "goe": goe, "density": c, "flow": 0.2 + d}
           for goe, devs in (("one-step", one_step), ("n-step", n_step))
           for c, d in zip(DENS, devs, strict=True)]  # fmt: skip
    table = pd.DataFrame(sim + mf + pmf)
    return ReportData(size=SIZES["tiny"], seed=0, tables={"vmax2_p0.5": table})


def test_holds_when_n_step_is_closer_beyond_the_resolution():
    claim = c_pmf_more_goe(_data([-0.02, -0.01, -0.005, 0.0], [-0.01, -0.008, -0.004, 0.0]))
    assert claim.verdict == HOLDS
    assert "MF 0.1, pMF one-step 0.02" in claim.numbers and "pMF n-step 0.01" in claim.numbers
    assert "closer at 3 of 4 densities" in claim.numbers and "50.0 %" in claim.numbers


def test_partly_within_the_resolution_and_fails_when_worse():
    within = c_pmf_more_goe(_data([-0.02, -0.01, -0.01, 0], [-0.0199, -0.009, -0.009, 0], 1e-3))
    assert within.verdict == PARTLY and "within 2 s.e." in within.numbers
    worse = c_pmf_more_goe(_data([-0.01, -0.01, 0, 0], [-0.02, -0.01, 0, 0]))
    assert worse.verdict == FAILS
    assert np.isfinite(float(worse.numbers.split("pMF n-step ")[1].split()[0]))
