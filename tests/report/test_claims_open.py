"""The open-road claims respond to the data: each verdict is reached by synthetic tables built
from the exact vmax=1 solution (simulation vs exact, boundaries) and from power-law
profiles (the exponent)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.exact import open_vmax1_limit
from nasch.report import CLAIMS, SIZES, ReportData
from nasch.report._claims_open import (
    c_open_boundaries,
    c_open_exponent,
    c_open_vmax1_exact,
    fit_decay,
    open_vmax1_comparison,
)

P, L, ERR, B = 0.25, 300, 2e-4, 0.3
RATES = [0.0625, 0.1875, 0.3125, 0.4375, 0.5625, 0.6875, 0.8125, 0.9375]


def _vmax1(shift=None, drift=0.0, density_swap=None):
    """Simulation = long road + B/L in the maximal-current phase (the enumerations carry the
    same B/L excess), with noise of ERR; ``shift``: (alpha, beta, dJ) added to one point."""
    rng = np.random.default_rng(1)
    rows = []
    for a in RATES:
        for b in RATES:
            lim = open_vmax1_limit(P, a, b)
            mc = lim.phase == "maximal-current"
            j = lim.current + (B / L if mc else 0.0) + ERR * rng.standard_normal() * 0.5
            if shift and (a, b) == shift[:2]:
                j += shift[2]
            rho = lim.bulk_density
            if density_swap and (a, b) == density_swap:
                rho = 1 - rho
            rows.append(
                dict(
                    kind="open",
                    vmax=1,
                    p=P,
                    alpha=a,
                    beta=b,
                    length=L,
                    current=j,
                    current_stderr=ERR,
                    bulk_density=rho,
                    drift_current=drift,
                )
            )
            rows.append(dict(kind="open-limit", vmax=1, p=P, alpha=a, beta=b,
                             current=lim.current, bulk_density=lim.bulk_density,
                             phase=lim.phase))  # fmt: skip
            if mc:
                rows += [dict(kind="open-exact", vmax=1, p=P, alpha=a, beta=b, length=n,
                              current=lim.current + B / n) for n in (8, 10, 12)]  # fmt: skip
    return pd.DataFrame(rows)


def _data(**tables):
    d = ReportData(SIZES["tiny"], 0)
    d.tables.update(tables)
    return d


def test_the_maximal_current_correction_is_the_enumerations_excess():
    cmp = open_vmax1_comparison(_vmax1())
    mc = cmp[cmp["phase"] == "maximal-current"]
    np.testing.assert_allclose(mc["correction"], B / L, rtol=1e-9)
    assert (cmp.loc[cmp["phase"] != "maximal-current", "correction"] == 0).all()


def test_simulation_vs_exact_verdicts():
    assert c_open_vmax1_exact(_data(open_vmax1=_vmax1())).verdict == "holds"
    off = _data(open_vmax1=_vmax1(shift=(0.6875, 0.8125, 10 * ERR)))
    assert c_open_vmax1_exact(off).verdict == "does not hold"
    # The coexistence line is left out: a shift there changes nothing.
    diag = _data(open_vmax1=_vmax1(shift=(0.3125, 0.3125, 10 * ERR)))
    assert c_open_vmax1_exact(diag).verdict == "holds"
    # The excess B/L = 5 s.e. matters: enumerations without it make the claim fail.
    flat = _vmax1()
    ex = flat["kind"] == "open-exact"
    flat.loc[ex, "current"] = flat.loc[ex, "current"] - B / flat.loc[ex, "length"]
    assert c_open_vmax1_exact(_data(open_vmax1=flat)).verdict == "does not hold"
    # Without the enumeration the maximal-current points cannot be judged.
    with pytest.raises(LookupError, match="enumeration"):
        c_open_vmax1_exact(_data(open_vmax1=flat[~ex]))
    drifting = c_open_vmax1_exact(_data(open_vmax1=_vmax1(drift=5.0)))
    assert drifting.verdict.startswith("not relaxed")


def test_boundary_verdicts():
    assert c_open_boundaries(_data(open_vmax1=_vmax1())).verdict == "holds"
    # One low-density point that looks high-density: 59 of 60 agree.
    one = c_open_boundaries(_data(open_vmax1=_vmax1(density_swap=(0.0625, 0.9375))))
    assert one.verdict == "partly" and "59 of 60" in one.numbers
    # Every simulated density mirrored: low and high density exchanged everywhere.
    t = _vmax1()
    sim = t["kind"] == "open"
    t.loc[sim, "bulk_density"] = 1 - t.loc[sim, "bulk_density"]
    assert c_open_boundaries(_data(open_vmax1=t)).verdict == "does not hold"


def _profiles(exponent, noise, runs=8, length=1200, seed=0):
    rng = np.random.default_rng(seed)
    x = np.arange(1, length + 1, dtype=float)
    rows = []
    for k in range(runs):
        prof = 0.08 + 0.9 * x ** (-exponent) + noise * rng.standard_normal(length)
        row = dict(kind="open", vmax=5, p=0.5, alpha=1.0, beta=1.0, copy=k, length=length,
                   replicas=4, steps=1000)  # fmt: skip
        row.update({f"density_profile_{i}": v for i, v in enumerate(prof)})
        rows.append(row)
    return pd.DataFrame(rows)


def test_fit_recovers_a_known_exponent():
    x = np.arange(1, 1001, dtype=float)
    rho_b, amp, a = fit_decay(0.08 + 0.9 * x ** (-0.7))
    assert rho_b == pytest.approx(0.08, abs=1e-6) and a == pytest.approx(0.7, abs=1e-6)
    assert amp == pytest.approx(0.9, abs=1e-5)


def test_exponent_verdicts():
    holds = c_open_exponent(_data(open_profile=_profiles(2 / 3, 0.003)))
    assert holds.verdict == "holds", holds.numbers
    fails = c_open_exponent(_data(open_profile=_profiles(1.2, 0.003)))
    assert fails.verdict == "does not hold", fails.numbers
    noisy = c_open_exponent(_data(open_profile=_profiles(2 / 3, 0.3)))
    assert noisy.verdict == "not resolved at this size", noisy.numbers


def test_the_open_claims_are_in_the_beyond_section():
    sections = [c[0] for c in CLAIMS]
    assert sections.count("Beyond: open roads") == 3
    first = sections.index("Beyond: open roads")
    assert all(s.startswith("Beyond") for s in sections[first:])
