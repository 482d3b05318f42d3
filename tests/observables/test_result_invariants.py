"""Sum rules every simulation result satisfies exactly, whatever the parameters and seed."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nasch._results import CLUSTER3_KEYS
from nasch.simulate import simulate


@st.composite
def runs(draw):
    length = draw(st.integers(6, 40))
    return dict(
        vmax=draw(st.integers(1, 5)),
        p=draw(st.sampled_from([0.0, 0.1, 0.5, 0.9])),
        length=length,
        cars=draw(st.integers(1, length - 1)),
        replicas=draw(st.integers(1, 3)),
        ordering=draw(st.sampled_from(["R1234", "R2341"])),
        seed=draw(st.integers(0, 2**32)),
    )


@settings(max_examples=25)
@given(runs())
def test_distributions_sum_to_one_and_errors_are_not_negative(run):
    vmax, p = run.pop("vmax"), run.pop("p")
    # sample_every=1: g is then measured at the same steps as the flow.
    r = simulate(vmax, p, steps=60, warmup=20, blocks=4, sample_every=1, **run)
    c = r.params.density
    for name in ("g", "velocity_distribution", "headway_distribution", "jam_sizes"):
        est = getattr(r, name)
        assert np.nansum(est.value) == pytest.approx(1.0, abs=1e-12), name
        err = np.asarray(est.stderr)
        assert np.all(np.isnan(err) | (err >= 0)), name
    occ = r.cluster3_occupation
    assert list(occ) == list(CLUSTER3_KEYS)
    assert sum(e.value for e in occ.values()) == pytest.approx(1.0, abs=1e-12)
    # Marginals of the 3-clusters: P(1..) = c and the 2-cluster P(11) two ways.
    assert sum(occ[k].value for k in CLUSTER3_KEYS if k[0] == "1") == pytest.approx(c)
    assert occ["110"].value + occ["111"].value == pytest.approx(occ["011"].value + occ["111"].value)
    # Flow is density times mean velocity, and the mean of g.
    assert r.flow.value == pytest.approx(c * r.mean_velocity.value)
    assert r.mean_velocity.value == pytest.approx(np.arange(vmax + 1) @ r.g.value)
    if run["ordering"] == "R2341":
        assert r.velocity_distribution.value[0] == 0.0
