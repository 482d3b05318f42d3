"""Sec. 4.3 from simulation: the weighted slope recovers a known slope with an honest error,
the envelope estimator a known decay length, and the claims respond to the data (a p^(-1/2)
law holds, a p^(-0.7) law does not, an exponent still approaching -1/2 is "partly")."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.observables.envelope import envelope_correlation_length
from nasch.report import SIZES, ReportData
from nasch.report._claims_xi import c_xi_sim_vmax1, c_xi_vmax
from nasch.report._plan import XI_KIND, XI_RUNS, sweep_plan
from nasch.report._xi import XI_FIT_PMAX, weighted_slope
from nasch.theory import correlation_length


def test_weighted_slope_known_slope_and_error():
    """2000 synthetic lines, slope -0.5, unequal errors (seed 3): the mean slope is -0.5
    within 4 of its errors, the scatter of the slopes is the reported error to 5 %, and
    chi^2 averages to the degrees of freedom."""
    rng = np.random.default_rng(3)
    x = np.log([0.002, 0.005, 0.01, 0.02])
    sigma = np.array([0.03, 0.01, 0.005, 0.02])
    fits = [weighted_slope(x, 1.0 - 0.5 * x + sigma * rng.standard_normal(4), sigma)
            for _ in range(2000)]  # fmt: skip
    slopes = np.array([f.slope for f in fits])
    se = fits[0].stderr
    assert {f.stderr for f in fits} == {se}  # from the errors alone, not from the scatter
    assert abs(slopes.mean() + 0.5) < 4 * se / np.sqrt(slopes.size)
    assert abs(slopes.std(ddof=1) / se - 1) < 0.05
    assert abs(np.mean([f.chi2 for f in fits]) / fits[0].dof - 1) < 0.1
    exact = weighted_slope(x, 2.0 + 0.25 * x, sigma)
    assert exact.slope == pytest.approx(0.25, abs=1e-12) and exact.chi2 < 1e-20
    assert exact.intercept == pytest.approx(2.0, abs=1e-12)


def test_weighted_slope_weighs_by_the_errors():
    # One outlier with a large error barely moves the slope; with a small error it does.
    x, y = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 2.0, 10.0])
    assert weighted_slope(x, y, [0.1, 0.1, 0.1, 100.0]).slope == pytest.approx(1.0, abs=1e-3)
    assert weighted_slope(x, y, [0.1, 0.1, 0.1, 0.1]).slope > 2.5
    with pytest.raises(ValueError):
        weighted_slope([1.0, 1.0], [0.0, 1.0], [0.1, 0.1])
    with pytest.raises(ValueError):
        weighted_slope([0.0, 1.0], [0.0, 1.0], [0.1, 0.0])


@pytest.mark.parametrize("period, xi", [(1, 4.0), (3, 9.0), (6, 25.0)])
def test_envelope_recovers_a_known_length(period, xi):
    """C(r) = A exp(-r/xi) times a shape of period ``period`` with sign changes, plus noise
    (16 samples, seed 5): the envelope fit is within 4 jackknife errors of xi and the
    jackknife error matches the scatter over 40 repetitions to 30 %."""
    r = np.arange(151)
    shape = np.where(r % period == 0, 1.0, -0.4 - 0.1 * (r % period))
    c = 0.2 * np.exp(-r / xi) * shape
    rng = np.random.default_rng(5)
    values, errors = [], []
    for _ in range(40):
        est, last = envelope_correlation_length(c + 2e-4 * rng.standard_normal((16, r.size)),
                                                period)  # fmt: skip
        values.append(est.value)
        errors.append(est.stderr)
        assert last % period == 0 and last >= 2 * period
    values = np.array(values)
    assert abs(values.mean() - xi) < 4 * np.mean(errors) / np.sqrt(values.size)
    assert abs(values.std(ddof=1) / np.mean(errors) - 1) < 0.3


def test_envelope_unresolved_is_nan():
    # C(2) = 0 in every sample: no resolved peak, no length.
    flat = np.zeros((4, 10))
    flat[:, 0], flat[:, 1] = 1.0, -1.0
    est, last = envelope_correlation_length(flat, 2)
    assert np.isnan(est.value) and last == 0
    with pytest.raises(ValueError):
        envelope_correlation_length(np.zeros((4, 10)), 0)


def test_every_size_has_points_in_the_fit_range_and_rings_fit_every_density():
    for name, run in XI_RUNS.items():
        assert sum(p <= XI_FIT_PMAX for p in run.p) >= 2 and min(run.p) <= 0.01
        assert run.length % 6 == 0 and run.groups >= 3
        (spec,) = [s for s in sweep_plan(name) if s.name == "xi_vmax"]
        assert {(pt.vmax, pt.density) for pt in spec.points} == {(1, 0.5), (2, 1 / 3),
                                                                 (5, 1 / 6)}  # fmt: skip
        for pt in spec.points:
            assert pt.kind == XI_KIND
            assert 2 * pt.option("correlation_range") <= pt.option("length")


# Synthetic sweep tables: xi = A p^(-slope) with 0.5 % errors, no noise (the claims must
# decide from the numbers they are given).
PS = np.array([0.005, 0.01, 0.02, 0.05, 0.2])


def _rows(vmax, xi, *, drift=0.0, stem="xi_envelope"):
    return pd.DataFrame({"kind": XI_KIND, "vmax": vmax, "p": PS, "density": 1 / (vmax + 1),
                         "length": 1200, "replicas": 4, "groups": 6,
                         stem: xi, f"{stem}_stderr": 0.005 * xi,
                         "drift_flow": drift})  # fmt: skip


def _data(v1, v2, v5) -> ReportData:
    table = pd.concat([_rows(1, v1, stem="correlation_length"), _rows(2, v2), _rows(5, v5)],
                      ignore_index=True)  # fmt: skip
    return ReportData(size=SIZES["tiny"], seed=0, tables={"xi_vmax": table})


EXACT = np.array([correlation_length(float(p), 0.5) for p in PS])


def test_vmax1_claim_holds_on_the_exact_values_and_fails_on_a_steeper_law():
    good = c_xi_sim_vmax1(_data(EXACT, PS**-0.5, PS**-0.5))
    assert good.verdict == "holds" and "max 0 s.e." in good.numbers
    bad = c_xi_sim_vmax1(_data(EXACT * (PS / 0.02) ** -0.1, PS**-0.5, PS**-0.5))
    assert bad.verdict == "partly"  # the exact law is -1/2, the simulation is not
    assert "p = 0.005..0.02 (3 points)" in bad.numbers


def test_vmax_claim_holds_approaching_and_fails():
    assert c_xi_vmax(_data(EXACT, 3 * PS**-0.5, 5 * PS**-0.5)).verdict == "holds"
    assert c_xi_vmax(_data(EXACT, 3 * PS**-0.5, 5 * PS**-0.7)).verdict == "does not hold"
    # The local exponent goes from -0.7 (p = 0.01..0.02) to -0.5 (p = 0.005..0.01).
    approach = 5 * np.where(PS < 0.01, 0.01**-0.2 * PS**-0.5, PS**-0.7)
    claim = c_xi_vmax(_data(EXACT, 3 * PS**-0.5, approach))
    assert claim.verdict == "partly" and "vmax=5 (c=1/6)" in claim.numbers


def test_unrelaxed_points_are_left_out_and_named():
    table = _data(EXACT, 3 * PS**-0.5, 5 * PS**-0.5)
    t = table.tables["xi_vmax"]
    t.loc[(t["vmax"] == 2) & (t["p"] == 0.005), "drift_flow"] = 7.5
    t.loc[(t["vmax"] == 2) & (t["p"] == 0.005), "xi_envelope"] = 1e3
    claim = c_xi_vmax(table)
    assert claim.verdict == "holds"
    assert "not relaxed, left out: p=0.005 (drift 7.5 s.e.)" in claim.numbers
