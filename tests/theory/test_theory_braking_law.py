"""Mean field, the n-cluster approximation and pMF with a braking law p_v.

A car brakes with ``p_v[v]``, ``v`` its velocity before R1. The transition W of the n-cluster
approximation is checked against a literal construction (every car of the window, every
braking outcome, weight by the car's own velocity), the constant law against the numbers of
NaSch, and VDR against the simulation (vmax = 2) and exact rings (vmax = 1).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nasch.exact import exact_stationary
from nasch.params import ParameterError
from nasch.simulate import simulate
from nasch.theory import cluster, mean_field, paradisical_mean_field
from nasch.theory._cluster_system import ClusterSystem
from nasch.theory._mean_field import _law_transitions, _point, move_kernel
from nasch.theory._windows import n_states, transition_matrix

VDR = (0.5, 0.1, 0.1)
CRUISE = (0.3, 0.3, 0.0)


def literal_w(n: int, vmax: int, ordering: str, law) -> np.ndarray:
    """W(window -> cluster) by applying R1-R4 to every window and braking outcome."""
    s = n_states(vmax, ordering)
    length = n + 2 * vmax
    w = np.zeros((s**n, s**length))
    for idx, cells in enumerate(itertools.product(range(s), repeat=length)):
        # Cars right of the cluster never enter it; the others see their whole gap.
        cars = [i for i in range(vmax + n) if cells[i]]
        for brakes in itertools.product((0, 1), repeat=len(cars)):
            weight, new = 1.0, [0] * n
            for i, b in zip(cars, brakes, strict=True):
                v_before = cells[i] - 1 if ordering == "R1234" else None
                tau = cells[i] if ordering == "R2341" else min(cells[i], vmax)
                # R2341 state tau: the velocity before R1 is tau - 1 (tau = vmax: vmax - 1
                # or vmax, which such a law brakes alike).
                prob = law[v_before] if ordering == "R1234" else law[tau - 1]
                weight *= prob if b else 1.0 - prob
                gap = 0
                while gap < tau and not cells[i + gap + 1]:
                    gap += 1
                move = max(gap - b, 0)
                x = i + move - vmax
                if 0 <= x < n:
                    new[x] = move + 1 if ordering == "R1234" else min(move + 1, vmax)
            w[int(np.ravel_multi_index(new, (s,) * n)), idx] += weight
    return w


@pytest.mark.parametrize(
    ("n", "vmax", "ordering", "law"),
    [
        (1, 2, "R2341", VDR),
        (2, 2, "R2341", (0.7, 0.2, 0.2)),
        (1, 2, "R1234", CRUISE),
        (2, 1, "R1234", (0.5, 0.25)),
        (1, 3, "R1234", (0.6, 0.1, 0.4, 0.05)),
    ],
)
def test_cluster_w_equals_literal_construction(n, vmax, ordering, law):
    got = transition_matrix(n, vmax, ordering, law).toarray()
    np.testing.assert_allclose(got, literal_w(n, vmax, ordering, law), rtol=0, atol=1e-15)


@pytest.mark.parametrize("ordering", ["R1234", "R2341"])
def test_constant_law_as_tuple_reproduces_nasch(ordering):
    # Bypass the normalisation of a constant law to one number: the law's own path (weights
    # by cell state, one move kernel per value) must give NaSch's numbers.
    p, vmax = 0.3, 2
    law = (p,) * (vmax + 1)
    for n in (1, 3):
        a = transition_matrix(n, vmax, ordering, p).toarray()
        np.testing.assert_allclose(transition_matrix(n, vmax, ordering, law).toarray(), a,
                                   rtol=0, atol=1e-15)  # fmt: skip
    sys_law, sys_p = ClusterSystem(2, vmax, ordering, law), ClusterSystem(2, vmax, ordering, p)
    x = sys_p.cold_start(0.3)
    np.testing.assert_allclose(sys_law.step(x), sys_p.step(x), rtol=0, atol=1e-15)
    up = np.minimum(np.arange(vmax + 1) + 1, vmax)
    _, moves = _law_transitions(vmax, law, 0.3, ordering, up)
    kern = move_kernel(vmax, p, 0.3)
    np.testing.assert_array_equal(moves, kern[up] if ordering == "R1234" else kern)
    a, b = _point(vmax, law, 0.3, ordering), _point(vmax, p, 0.3, ordering)
    assert abs(a.flow - b.flow) < 1e-12
    np.testing.assert_allclose(a.velocity_distribution, b.velocity_distribution, atol=1e-12)


def test_constant_sequence_gives_the_numbers_of_p():
    for method, kw in ((mean_field, {}), (cluster, {"n": 3}), (paradisical_mean_field, {})):
        a, b = method(2, 0.25, [0.2, 0.6], **kw), method(2, [0.25] * 3, [0.2, 0.6], **kw)
        for x, y in zip(a, b, strict=True):
            assert abs(x.flow - y.flow) <= 1e-12 and y.p == 0.25


def test_mean_field_transition_from_the_law_literally():
    # R1234: a car of velocity v accelerates to min(v + 1, vmax), stops at its geometric
    # headway and brakes with p_v[v]; built here cell by cell.
    vmax, c, law = 2, 0.35, (0.6, 0.2, 0.05)
    d = 1.0 - c
    up = np.minimum(np.arange(vmax + 1) + 1, vmax)
    trans, _ = _law_transitions(vmax, law, c, "R1234", up)
    lit = np.zeros((vmax + 1, vmax + 1))
    for v in range(vmax + 1):
        u = min(v + 1, vmax)
        for k in range(u + 1):
            prob = c * d**k if k < u else d**u  # velocity min(u, headway) after R2
            if k == 0:
                lit[v, 0] += prob
            else:
                lit[v, k] += (1.0 - law[v]) * prob
                lit[v, k - 1] += law[v] * prob
    np.testing.assert_allclose(trans, lit, rtol=0, atol=1e-15)


@settings(max_examples=25, deadline=None)
@given(
    law=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    c=st.floats(0.01, 0.99),
    ordering=st.sampled_from(["R1234", "R2341"]),
)
def test_sum_rules_mean_field_and_w(law, c, ordering):
    law = tuple(law)
    if ordering == "R2341":
        law = (*law[:2], law[1])  # representable: p_1 = p_2
    w = transition_matrix(1, 2, ordering, law)
    np.testing.assert_allclose(np.asarray(w.sum(axis=0)).ravel(), 1.0, atol=1e-13)
    r = mean_field(2, law, c, ordering=ordering)
    assert abs(r.g.sum() - 1.0) < 1e-12 and abs(r.velocity_distribution.sum() - 1.0) < 1e-12
    assert abs(r.flow - c * np.arange(3) @ r.g) < 1e-12 and r.residual < 1e-12


@pytest.mark.parametrize("ordering", ["R1234", "R2341"])
def test_cluster_sum_rules_with_vdr(ordering):
    for r in cluster(2, VDR, [0.0, 0.1, 0.4, 0.8, 1.0], n=3, ordering=ordering):
        assert abs(r.g.sum() - 1.0) < 1e-10 and abs(r.velocity_distribution.sum() - 1.0) < 1e-10
        assert abs(r.extra["cluster_probabilities"].sum() - 1.0) < 1e-10
        assert abs(r.flow - r.density * np.arange(3) @ r.g) < 1e-10
    free = cluster(2, CRUISE, 0.0, n=2, ordering="R1234")
    np.testing.assert_allclose(free.g, [0.0, 0.0, 1.0])  # cruise control: never slows


@pytest.mark.parametrize("p", [0.1, 0.5])
@pytest.mark.parametrize("c", [0.15, 0.5])
def test_cluster_approaches_simulation_for_vdr_vmax2(p, c):
    """|J_n - J_sim| for n = 1..5 (R2341): n = 5 is ten times closer than MF (n = 1), closer
    than n = 3 (up to 2 standard errors), and within 3 % (seed 5: 5 to 35 s.e.; the
    approximation is not exact, the simulation's s.e. is 0.02-0.2 % of the flow)."""
    law = (0.5, p, p)
    sim = simulate(2, law, density=c, length=1000, steps=10000, warmup=2000, replicas=4, seed=5)
    err = [abs(cluster(2, law, c, n=n).flow - sim.flow.value) for n in range(1, 6)]
    assert err[4] < err[0] / 10
    assert err[4] < err[2] + 2 * sim.flow.stderr
    assert err[4] < 0.03 * sim.flow.value


def _extrapolated_ring_flow(law, c, lengths):
    """Exact rings of increasing length, extrapolated in 1/L (a + b/L + e/L^2)."""
    flows = [exact_stationary(1, law, length=n, cars=round(c * n)).flow for n in lengths]
    inv = 1.0 / np.asarray(lengths, float)
    return float(np.linalg.solve(np.vstack([np.ones(3), inv, inv**2]).T, flows)[0])


def test_vmax1_vdr_two_cluster_after_the_move_is_exact_pmf_is_not():
    law, c = (0.5, 0.25), 0.25
    two = cluster(1, law, c, n=2, ordering="R1234")
    # A fixed point of every larger cluster: the 3- and 5-cluster give the same flow.
    for n in (3, 5):
        assert abs(cluster(1, law, c, n=n, ordering="R1234").flow - two.flow) < 1e-11
    rings = _extrapolated_ring_flow(law, c, (12, 16, 20))
    pmf = paradisical_mean_field(1, law, c).flow
    mf = mean_field(1, law, c).flow
    # Rings L = 12..20 extrapolate to the 2-cluster flow within 2e-4 (the extrapolation's
    # own error); pMF and MF miss it by 30 and 90 times that.
    assert abs(rings - two.flow) < 2e-4
    assert abs(rings - pmf) > 5e-3 and abs(rings - mf) > 1.5e-2
    # The reason pMF fails: its headway does not depend on the car's velocity, the exact one
    # does (a car that stayed put has a car in front more often).
    pair = two.extra["cluster_probabilities"]
    ahead_empty = pair[1:, 0] / pair[1:].sum(axis=1)
    assert ahead_empty[1] - ahead_empty[0] > 0.05
    sim = simulate(1, law, density=c, length=2000, steps=20000, warmup=2000, replicas=4, seed=3)
    assert abs(sim.flow.value - two.flow) < 4 * sim.flow.stderr


def test_vmax1_nasch_two_cluster_after_the_move_headway_independent_of_velocity():
    pair = cluster(1, 0.25, 0.25, n=2, ordering="R1234").extra["cluster_probabilities"]
    ahead_empty = pair[1:, 0] / pair[1:].sum(axis=1)
    assert abs(ahead_empty[1] - ahead_empty[0]) < 1e-12


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: cluster(2, CRUISE, 0.2), "needs p_1 = p_2"),
        (lambda: cluster(1, (0.5, 0.25), 0.2), "use ordering R1234"),
        (lambda: mean_field(2, CRUISE, 0.2, ordering="R2341"), "mean field in ordering R2341"),
        (lambda: paradisical_mean_field(2, CRUISE, 0.2), "every p_v of a braking law"),
        (lambda: cluster(2, (0.5, 0.1), 0.2), "p_0..p_2, got 2"),
    ],
)
def test_unrepresentable_laws_are_refused(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_cruise_control_runs_after_the_move():
    r = cluster(2, CRUISE, [0.1, 0.3], n=3, ordering="R1234")
    n = cluster(2, 0.3, [0.1, 0.3], n=3, ordering="R1234")
    assert all(a.flow > b.flow for a, b in zip(r, n, strict=True))  # never brakes at vmax
