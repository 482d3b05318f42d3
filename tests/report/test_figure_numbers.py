"""The report numbers the paper's figures as the paper does, and the claims cite them so."""

from __future__ import annotations

import re

from nasch.report import CLAIMS, FIGURES

#: The paper's figure environments in order (their labels); Figs. 1 and 2 are sketches.
PAPER = {
    3: "vmax1",
    4: "fund2",
    5: "GoEconf",
    6: "GoE",
    7: "COMF",
    8: "smallp",
    9: "g1g2",
    10: "P3",
    11: "P3_75",
}


def test_paper_figures_carry_the_paper_number_in_stem_and_title():
    jobs = {job.stem: job for job in FIGURES}
    for number, label in PAPER.items():
        stem = f"fig{number:02d}_{label}"
        assert stem in jobs, stem
        assert jobs[stem].title == f"Fig. {number}"
    numbered = [job for job in FIGURES if job.stem.startswith("fig")]
    assert [job.title for job in numbered] == [f"Fig. {n}" for n in PAPER]  # paper order


def test_every_figure_a_claim_cites_is_drawn_under_that_number():
    titles = {job.title for job in FIGURES}
    for section, _, _ in CLAIMS:
        for number in re.findall(r"Fig\. (\d+)", section):
            assert f"Fig. {number}" in titles, section


def test_claims_cite_the_paper_figure_of_their_statement():
    cited = {short: section for section, short, _ in CLAIMS}
    assert "(Fig. 6)" in cited["pMF improves MF considerably (vmax=2), not exact"]
    assert "(Fig. 5)" in cited["Garden-of-Eden states"]
    assert "(Fig. 9)" in cited["COMF g_1, g_2 deviate although the flow agrees"]
    assert "(Fig. 11)" in cited["P(0,1,1), P(1,1,1) enhanced at p=0.75"]
