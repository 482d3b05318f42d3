"""The misprint rows tell the printed formula from the corrected one: the printed value is
off the independent reference, the corrected one agrees with it to the row's tolerance; the
section is escaped on the page and written to misprints.csv."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.exact import exact_stationary
from nasch.report._html import render_index
from nasch.report._misprints import (
    MISPRINTS,
    Misprint,
    evaluate_misprints,
    m_comf_finite,
    m_jam_normalisation,
    m_jam_rear_car,
    m_mf_flows,
    m_trace_a,
    m_trace_correlation,
    m_xi_sign,
)
from nasch.report._stages import stage_misprints, stage_plan
from nasch.theory import exact_vmax1

#: Each misprint row: (function, smallest distance of the printed value to the reference).
#: The distances are far above every row's tolerance (<= 1e-6), so the two are told apart.
MISPRINT_ROWS = [
    (m_xi_sign, 0.5),  # the printed xi is -xi
    (m_trace_a, 0.05),  # 0.5746 against lambda_+ = 1 - c = 0.5 at p = c = 1/2
    (m_trace_correlation, 0.01),
    (m_jam_normalisation, 0.5),  # c/(1-c) = 0.4286 against 1
    (m_jam_rear_car, 0.01),
]


@pytest.mark.parametrize(("func", "gap"), MISPRINT_ROWS)
def test_printed_is_off_and_corrected_agrees(func, gap):
    row = func()
    assert np.isfinite([row.printed_value, row.corrected_value, row.reference]).all()
    assert abs(row.corrected_value - row.reference) <= row.tolerance
    assert abs(row.printed_value - row.reference) > gap > 1e3 * row.tolerance
    assert row.verdict == "misprint"
    assert "printed" in row.numbers and "corrected" in row.numbers


def test_xi_printed_is_negative_and_corrected_is_the_package_value():
    from nasch.theory import correlation_length

    row = m_xi_sign(0.5, 0.2)
    assert row.printed_value < 0 < row.corrected_value
    assert abs(row.corrected_value - correlation_length(0.5, 0.2)) < 1e-12


def test_jam_normalisation_printed_sum_is_c_over_one_minus_c():
    for c in (0.2, 0.3, 0.7):
        row = m_jam_normalisation(0.5, c)
        assert abs(row.printed_value - c / (1 - c)) < 1e-12
    # At c = 1/2 the printed normalisation happens to be right: not a misprint there.
    assert m_jam_normalisation(0.5, 0.5).verdict == "correct as printed"


def test_rear_car_misprint_vanishes_for_vmax1_like_chains():
    """With one car state the printed and the full chain sum are the same: the misprint is
    only the rear car's other states (vmax >= 2)."""
    from nasch.report._misprints import _jam_means
    from nasch.theory._exact_vmax1 import pair_probabilities

    pr = pair_probabilities(0.5, 0.3)
    pairs = np.array([[pr["00"], pr["01"]], [pr["10"], pr["11"]]])
    printed, corrected = _jam_means(pairs)
    assert abs(printed - corrected) < 1e-12
    assert abs(corrected - 0.3 / pr["10"]) < 1e-12


def test_two_printed_mf_flows_agree_with_the_chain():
    row = m_mf_flows(0.5, 0.2)
    assert row.verdict == "correct as printed"
    assert abs(row.printed_value - row.reference) <= row.tolerance
    assert abs(row.corrected_value - row.reference) <= row.tolerance


def test_comf_finite_is_not_the_exact_ring_and_lies_between():
    row = m_comf_finite(0.5, 10, 3)
    ring = exact_stationary(1, 0.5, length=10, cars=3).flow
    assert row.reference == ring
    assert abs(row.printed_value - ring) > 5e-3 > 1e3 * row.tolerance
    assert row.verdict == "not exact"
    infinite = exact_vmax1(1, 0.5, 0.3).flow
    assert infinite < row.printed_value < ring


def test_trace_correlation_on_other_rings():
    for p, c, length, r in [(0.2, 0.5, 7, 4), (0.75, 0.6, 9, 2)]:
        row = m_trace_correlation(p, c, length, r)
        assert row.verdict == "misprint", (p, c, length, r)


def test_verdict_words_follow_the_numbers():
    from nasch.report._misprints import _row

    text = dict(section="s", quantity="q", printed="a", corrected="b", check="k", point="x")
    assert _row(1.0, 2.0, 2.0, 1e-9, **text).verdict == "misprint"
    assert _row(2.0, 2.0, 2.0, 1e-9, **text).verdict == "correct as printed"
    assert _row(1.0, 1.5, 2.0, 1e-9, **text).verdict.startswith("check fails")
    assert _row(1.0, float("nan"), 2.0, 1e-9, **text).verdict == "not exact"


def test_failing_row_is_not_available(monkeypatch):
    def broken():
        raise ValueError("no data")

    monkeypatch.setattr("nasch.report._misprints.MISPRINTS", [broken, m_trace_a])
    rows = evaluate_misprints()
    assert rows[0].verdict == "not available: ValueError: no data" and rows[0].numbers == ""
    assert rows[1].verdict == "misprint"


def test_stage_writes_the_csv(tmp_path):
    plan = stage_plan(tmp_path, size="tiny", seed=0)
    rows = stage_misprints(plan)
    table = pd.read_csv(tmp_path / "misprints.csv")
    assert len(table) == len(rows) == len(MISPRINTS)
    assert list(table["verdict"]).count("misprint") == len(MISPRINT_ROWS)
    for col in ("printed", "corrected", "check", "point", "printed_value", "reference",
                "tolerance", "numbers"):  # fmt: skip
        assert col in table


def test_page_section_is_escaped():
    row = Misprint("4.3", "<script>alert(1)</script>", "a < b & c", "ok", "k", "x",
                   printed_value=1.0, corrected_value=2.0, reference=2.0, tolerance=1e-9,
                   verdict="misprint")  # fmt: skip
    page = dict(version="0", size={"name": "tiny", "note": ""}, seed=0, executor="serial",
                seconds=1.0, figures=[], claims=[], sweeps=[], files={})  # fmt: skip
    html = render_index(**page, misprints=[{**row.__dict__, "numbers": row.numbers}])
    assert "Where the printed formulas are wrong" in html
    assert "<script>alert" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "a &lt; b &amp; c" in html
    assert "Where the printed formulas are wrong" not in render_index(**page)
