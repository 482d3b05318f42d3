"""The update-scheme claims respond to the data: exact flows hold, a shifted simulation or an
MF that the simulation cannot tell apart does not; the finite-ring formula is the exact one."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nasch.exact import exact_stationary, ring_vmax1
from nasch.report import CLAIMS, SIZES, ReportData, evaluate_claims
from nasch.report._claims_update import (
    c_update_mf_vmax2,
    c_update_vmax1,
    ring_flow_random_sequential,
)

P, L = 0.5, 200
C = np.array([0.11, 0.31, 0.49, 0.69, 0.89])
ERR = 2e-4


def _mf(c):
    return (1 - P) * c * (1 - c)


def _exact(c):
    return 0.5 * (1 - np.sqrt(1 - 4 * (1 - P) * c * (1 - c)))  # Eq. (v1flow)


def _sim(vmax, update, flow, seed):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"kind": "simulate", "vmax": vmax, "p": P, "density": C,
                         "density_used": C, "length": L, "update": update,
                         "flow": flow + ERR * rng.standard_normal(C.size),
                         "flow_stderr": ERR})  # fmt: skip


def _theory(kind, vmax, flow):
    return pd.DataFrame({"kind": kind, "vmax": vmax, "p": P, "density": C, "flow": flow})


def _table(*, rs1=0.0, par1=0.0, mf1=None, rs2=0.03, par2=0.05) -> pd.DataFrame:
    """Simulations at their exact flows (+ shifts; at vmax = 2, MF + shifts), seeds chosen so
    that no noise exceeds 3 s.e."""
    cars = np.rint(C * L).astype(int)
    ring = np.array([ring_vmax1(P, length=L, cars=int(n)).flow for n in cars])
    mf2 = 0.8 * _mf(C) + 0.1 * C  # any curve: the claim compares, it does not know MF
    frames = [
        _sim(1, "random-sequential", ring_flow_random_sequential(P, L, cars) + rs1, 1),
        _sim(1, None, ring + par1, 2),
        _sim(2, "random-sequential", mf2 + rs2, 3),
        _sim(2, None, mf2 + par2, 4),
        _theory("mf", 1, _mf(C) if mf1 is None else mf1),
        _theory("pmf", 1, _exact(C)),
        _theory("exact", 1, _exact(C)),
        _theory("mf", 2, mf2),
    ]
    return pd.concat(frames, ignore_index=True)


def _data(table) -> ReportData:
    return ReportData(size=SIZES["tiny"], seed=0, tables={"update": table})


def test_random_sequential_ring_flow_is_the_exact_chain():
    for length, cars, p in [(5, 2, 0.3), (7, 3, 0.5), (8, 5, 0.9)]:
        exact = exact_stationary(1, p, length=length, cars=cars, update="random-sequential")
        assert ring_flow_random_sequential(p, length, cars) == pytest.approx(exact.flow, 1e-12)


def test_vmax1_claim_holds_on_exact_flows_and_sees_each_failure():
    claim = c_update_vmax1(_data(_table()))
    assert claim.verdict == "holds", claim.numbers
    assert "s.e." in claim.numbers and "L=200" in claim.computed
    # Random-sequential off by 10 s.e., parallel off by 10 s.e.: not exact.
    assert c_update_vmax1(_data(_table(rs1=10 * ERR))).verdict == "does not hold"
    assert c_update_vmax1(_data(_table(par1=-10 * ERR))).verdict == "does not hold"
    # An MF the parallel simulation cannot tell apart (here: MF = the exact flow): the row
    # says that this size does not resolve it, with the bound.
    verdict = c_update_vmax1(_data(_table(mf1=_exact(C)))).verdict
    assert verdict.startswith("not resolved at this size: |Δ| = ") and "< 1/L = " in verdict


def test_vmax1_claim_compares_with_the_simulated_ring_not_the_infinite_one():
    # On a ring of 20 cells the finite-ring flow is 5 % above MF: a simulation at MF (L→∞)
    # is many s.e. off, though MF is the infinite ring's exact flow.
    table = _table()
    rs = (table["kind"] == "simulate") & (table["vmax"] == 1) & table["update"].notna()
    used = np.round(C * 20) / 20
    table.loc[rs, "length"], table.loc[rs, "density_used"] = 20, used
    table.loc[rs, "flow"] = _mf(used)
    claim = c_update_vmax1(_data(table))
    assert claim.verdict == "does not hold" and "L=20" in claim.computed


def test_vmax2_claim_needs_mf_off_under_both_updates():
    assert c_update_mf_vmax2(_data(_table())).verdict == "holds"
    # "Not exact" where the simulation cannot show it is not resolved, never "does not hold".
    one = c_update_mf_vmax2(_data(_table(rs2=0.0))).verdict
    assert one.startswith("not resolved at this size: random-sequential |Δ| = ")
    both = c_update_mf_vmax2(_data(_table(rs2=0.0, par2=0.0))).verdict
    assert both.startswith("not resolved at this size: parallel |Δ| = ")
    assert "; random-sequential |Δ| = " in both
    # 10 s.e. but below 1/L (the finite-size bound): not counted as resolved.
    claim = c_update_mf_vmax2(_data(_table(rs2=10 * ERR, par2=0.05)))
    assert claim.verdict.startswith("not resolved at this size: random-sequential")
    assert "< 1/L = 0.005" in claim.verdict and "random-sequential" in claim.numbers


def test_claims_are_listed_and_not_available_without_their_sweep():
    funcs = [f for *_, f in CLAIMS]
    at = funcs.index(c_update_vmax1)
    assert funcs[at : at + 2] == [c_update_vmax1, c_update_mf_vmax2]
    rows = evaluate_claims(ReportData(size=SIZES["tiny"], seed=0))[at : at + 2]
    assert all(r.verdict == "not available: sweep update did not run" for r in rows)
    no_rs = _table()
    no_rs = no_rs[no_rs["update"].isna() | (no_rs["kind"] != "simulate")].drop(columns="update")
    with pytest.raises(LookupError, match="random-sequential"):
        c_update_vmax1(_data(no_rs))
