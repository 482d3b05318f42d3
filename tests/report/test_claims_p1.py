"""Sec. 5.2 at vmax = 1: the exhaustive p = 1 rings and the claim that reads them."""

from math import comb

import pytest

from nasch.report._claims_p1 import c_p1_vmax1_no_metastable
from nasch.report._compare import FAILS, HOLDS
from nasch.report._data import ReportData
from nasch.report._plan import P1_VMAX1_MAX_LENGTH, SIZES, p1_vmax1_points
from nasch.sweeps import P1_EXHAUSTIVE_KIND, run_sweep


@pytest.fixture(scope="module")
def table():
    # The report's sweep, as the sweeps stage runs it (serial, no cache).
    points = p1_vmax1_points(SIZES["tiny"])
    assert {pt.kind for pt in points} == {P1_EXHAUSTIVE_KIND}
    return run_sweep(points, client="serial", progress=False)


def _claim(table):
    data = ReportData(size=SIZES["tiny"], seed=0, tables={"p1_vmax1_exhaustive": table})
    return c_p1_vmax1_no_metastable(data)


def test_every_configuration_of_every_ring_is_run(table):
    v1 = table[table["vmax"] == 1]
    top = P1_VMAX1_MAX_LENGTH["tiny"]
    assert sorted(zip(v1["length"], v1["cars"], strict=True)) == [
        (n, k) for n in range(2, top + 1) for k in range(1, n + 1)
    ]
    # Cells and velocities 0..1: C(L, N) 2^N configurations per ring.
    assert all(r.configurations == comb(r.length, r.cars) * 2**r.cars for r in v1.itertuples())
    # At p = 1 a car at velocity 1 brakes back to 0 in R3 and never moves: f = 0 from any start.
    assert set(v1["flows"]) == {"0"} and v1["max_flow"].max() == 0


def test_the_vmax2_contrast_finds_its_moving_state(table):
    v2 = table[table["vmax"] == 2].set_index(["length", "cars"])
    assert v2.loc[(6, 2), "flows"] == "0;0.333333"  # ..1..1 keeps flow 1/3
    assert v2.loc[(6, 2), "configurations"] == comb(6, 2) * 9
    assert v2.loc[(7, 2), "max_flow"] == pytest.approx(2 / 7, abs=1e-12)


def test_claim_holds_and_fails_on_a_second_flow(table):
    claim = _claim(table)
    assert claim.verdict == HOLDS and "rings with more than one stationary flow: 0" in claim.numbers
    bad = table.copy()
    bad.loc[(bad["vmax"] == 1) & (bad["length"] == 5) & (bad["cars"] == 2), "flows"] = "0;0.2"
    claim = _claim(bad)
    assert claim.verdict == FAILS and "L=5 N=2: 0;0.2" in claim.numbers


def test_claim_fails_when_equal_densities_disagree_or_the_contrast_is_lost(table):
    bad = table.copy()
    bad.loc[(bad["vmax"] == 1) & (bad["length"] == 4) & (bad["cars"] == 2), "flows"] = "0.25"
    assert _claim(bad).verdict == FAILS  # one flow per ring, but c = 1/2 has two
    lost = table.copy()
    lost.loc[lost["vmax"] == 2, "flows"] = "0"
    assert _claim(lost).verdict == FAILS  # the check would not see a metastable branch


def test_a_ring_needs_p1_and_whole_cars():
    from nasch.params import ParameterError
    from nasch.sweeps import Point, evaluate_point

    with pytest.raises(ParameterError, match="p1-exhaustive needs p = 1"):
        evaluate_point(Point(P1_EXHAUSTIVE_KIND, 1, 0.5, 0.5, {"length": 4}), 0)
    with pytest.raises(ParameterError, match="whole number of cars"):
        evaluate_point(Point(P1_EXHAUSTIVE_KIND, 1, 1.0, 0.3, {"length": 4}), 0)


def test_the_claim_is_listed_after_the_recorded_ones():
    from nasch.report._claims import CLAIMS

    assert any(func is c_p1_vmax1_no_metastable for _, _, func in CLAIMS)
