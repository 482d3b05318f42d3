"""Sum rules every theory must obey, on random (vmax, p, density) (Hypothesis).

Sizes are small (vmax <= 3, n <= 3) so that the suite stays fast; each rule is an identity of
the stationary state, so a violation means a wrong equation, not a loose tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nasch.theory import cluster, comf, exact_vmax1, mean_field, paradisical_mean_field

P = st.floats(0.1, 0.9)
DENSITY = st.floats(0.05, 0.95)

#: name -> (function of (vmax, p, c), largest vmax); n-cluster at n = 2 and 3.
METHODS = {
    "mf": (lambda v, p, c: mean_field(v, p, c), 3),
    "mf-R2341": (lambda v, p, c: mean_field(v, p, c, ordering="R2341"), 3),
    "pmf": (lambda v, p, c: paradisical_mean_field(v, p, c), 3),
    "pmf-nstep": (lambda v, p, c: paradisical_mean_field(v, p, c, goe="n-step"), 2),
    "comf": (lambda v, p, c: comf(v, p, c), 2),
    "exact": (lambda v, p, c: exact_vmax1(1, p, c), 1),
    "cluster2": (lambda v, p, c: cluster(v, p, c, n=2), 2),
    "cluster3": (lambda v, p, c: cluster(v, p, c, n=3), 2),
    "cluster3-R1234": (lambda v, p, c: cluster(v, p, c, n=3, ordering="R1234"), 1),
}


def _solve(name: str, data):
    """``(vmax, c, result)`` of method ``name`` at a drawn (vmax, p, c)."""
    func, top = METHODS[name]
    vmax = data.draw(st.integers(1, top), label="vmax")
    p, c = data.draw(P, label="p"), data.draw(DENSITY, label="density")
    return vmax, c, func(vmax, p, c)


@pytest.mark.parametrize("name", METHODS)
@settings(max_examples=12)
@given(data=st.data())
def test_moves_and_velocities_are_distributions_with_the_flow(name, data):
    vmax, c, r = _solve(name, data)
    assert r.g.shape == (vmax + 1,) and np.all(r.g >= -1e-15)
    assert abs(r.g.sum() - 1.0) < 1e-12  # sum_alpha g_alpha = 1
    assert abs(np.arange(vmax + 1) @ r.g - r.flow / c) < 1e-10  # sum_alpha alpha g_alpha = f/c
    assert abs(r.velocity_distribution.sum() - 1.0) < 1e-12
    assert r.residual < 1e-10


@pytest.mark.parametrize("name", METHODS)
@settings(max_examples=12)
@given(data=st.data())
def test_headways_sum_to_one_with_mean_one_over_density_minus_one(name, data):
    _, c, r = _solve(name, data)
    gaps = r.headway_distribution
    assert abs(gaps.sum() - 1.0) < 1e-11
    # Each car owns its cell and the empty cells in front: mean headway 1/c - 1.
    assert abs(np.arange(gaps.size) @ gaps - (1.0 / c - 1.0)) < 1e-9 / c


@pytest.mark.parametrize("name", METHODS)
@settings(max_examples=12)
@given(data=st.data())
def test_three_cell_occupations_are_consistent_with_the_pairs(name, data):
    _, c, r = _solve(name, data)
    occ = np.array([r.cluster3_occupation[f"{a}{b}{e}"] for a in (0, 1) for b in (0, 1)
                    for e in (0, 1)]).reshape(2, 2, 2)  # fmt: skip
    assert np.all(occ >= -1e-15) and abs(occ.sum() - 1.0) < 1e-12
    left, right = occ.sum(axis=2), occ.sum(axis=0)  # P(n1, n2, .) and P(., n1, n2)
    np.testing.assert_allclose(left, right, atol=1e-12, rtol=0)  # translation invariance
    # The density holds to the solve's accuracy, |J^+| times its residual (Newton stops
    # anywhere below the polish goal 1e-12, or up to tol): |J^+|_inf <= 94 for the pMF
    # solves over p in [0.1, 0.9], c in [0.05, 0.95] (measured on a 5 x 7 grid; the other
    # methods hold it by construction); plus the sums' round-off.
    atol = 100.0 * r.residual + 1e-14
    np.testing.assert_allclose(left.sum(axis=1), [1.0 - c, c], atol=atol, rtol=0)
    pairs = _pairs(r)
    if pairs is not None:  # the method's own 2-cluster probabilities
        np.testing.assert_allclose(left, pairs, atol=1e-12, rtol=0)


def _pairs(result) -> np.ndarray | None:
    """``P(n_j, n_(j+1))`` where the result has it: exact, n-cluster with n >= 2."""
    if "pair_probabilities" in result.extra:
        pair = result.extra["pair_probabilities"]
        return np.array([[pair["00"], pair["01"]], [pair["10"], pair["11"]]])
    prob = result.extra.get("cluster_probabilities")
    if prob is None or prob.ndim < 2:
        return None
    pair = prob.sum(axis=tuple(range(2, prob.ndim)))
    return np.array([[pair[0, 0], pair[0, 1:].sum()], [pair[1:, 0].sum(), pair[1:, 1:].sum()]])
