"""Mean-field theory: the paper's closed forms and an independent enumeration for any vmax."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError
from nasch.theory import mean_field
from nasch.theory._mean_field import move_kernel

GRID = [(p, c) for p in (0.0, 0.1, 0.5, 0.9) for c in (0.05, 0.3, 0.5, 0.77, 0.95)]


@pytest.mark.parametrize(("p", "c"), GRID)
def test_vmax1_closed_form(p, c):
    r = mean_field(1, p, c)
    d, q = 1 - c, 1 - p
    assert abs(r.extra["c_v"][0] - (c + p * d) * c) < 1e-12  # Eq. (mf1)
    assert abs(r.extra["c_v"][1] - q * c * d) < 1e-12  # Eq. (mf2)
    assert abs(r.flow - q * c * d) < 1e-12
    assert r.residual <= 1e-10


@pytest.mark.parametrize(("p", "c"), GRID)
def test_vmax2_closed_form_and_both_printed_flows(p, c):
    r = mean_field(2, p, c)
    d, q = 1 - c, 1 - p
    den = 1 - p * d * d
    c0, c1, c2 = r.extra["c_v"]
    assert abs(c0 - (1 + p * d) * c * c / den) < 1e-12
    assert abs(c1 - q * (1 - q * d * d) * d * c / den) < 1e-12
    assert abs(c2 - q * q * d**3 * c / den) < 1e-12
    # Eqs. (mf2a)-(mf2c) themselves at the solution.
    assert abs(c0 - ((c + p * d) * c0 + (1 + p * d) * c * (c1 + c2))) < 1e-12
    assert abs(c1 - d * (q * c0 + (q * c + p * d) * (c1 + c2))) < 1e-12
    assert abs(c2 - q * d * d * (c1 + c2)) < 1e-12
    # Sec. 3.1 (c1 + 2 c2) and Sec. 4.1 (closed form) agree.
    assert abs(r.flow - (c1 + 2 * c2)) < 1e-14
    assert abs(r.flow - q * (1 + q * d * d) * d * c / den) < 1e-12


def _enumerated_map(vmax, p, c, cv):
    """One MF step by enumerating the occupations of the vmax cells ahead (independent cells)."""
    d = 1 - c
    new = np.zeros(vmax + 1)
    for v in range(vmax + 1):
        u = min(v + 1, vmax)
        for ahead in itertools.product((0, 1), repeat=vmax):
            prob = np.prod([c if a else d for a in ahead])
            gap = next((k for k, a in enumerate(ahead) if a), vmax)
            v2 = min(u, gap)
            if v2 == 0:
                new[0] += cv[v] * prob
            else:
                new[v2] += cv[v] * prob * (1 - p)
                new[v2 - 1] += cv[v] * prob * p
    return new


@pytest.mark.parametrize("vmax", [1, 2, 3, 4, 5])
@pytest.mark.parametrize(("p", "c"), [(0.25, 0.1), (0.5, 0.4), (0.75, 0.7)])
def test_any_vmax_equals_enumerated_iteration(vmax, p, c):
    cv = np.full(vmax + 1, c / (vmax + 1))
    for _ in range(5000):
        new = _enumerated_map(vmax, p, c, cv)
        done = np.max(np.abs(new - cv)) < 1e-15
        cv = new
        if done:
            break
    r = mean_field(vmax, p, c)
    assert np.max(np.abs(r.extra["c_v"] - cv)) < 1e-10
    assert abs(sum(r.extra["c_v"]) - c) < 1e-14  # density conserved
    assert np.allclose(move_kernel(vmax, p, c).sum(axis=1), 1.0, atol=1e-14)


def test_r2341_is_the_one_cluster_chain():
    r = mean_field(2, 0.5, 0.3, ordering="R2-R3-R4-R1")
    assert r.ordering == "R2341" and r.velocity_distribution[0] == 0.0
    kern = move_kernel(2, 0.5, 0.3)
    pi = r.velocity_distribution
    # Balance: velocity after the next acceleration is min(w + 1, 2).
    assert abs(pi[1] - pi @ kern[:, 0]) < 1e-14
    assert abs(r.g @ np.arange(3) * 0.3 - r.flow) < 1e-14
    assert (
        abs(mean_field(1, 0.3, 0.4, ordering="R2341").flow - mean_field(1, 0.3, 0.4).flow) < 1e-14
    )


def test_edges_and_lists():
    res = mean_field(3, 0.5, np.linspace(0, 1, 50))
    assert len(res) == 50 and res[0].flow == 0.0 and res[-1].flow == 0.0
    assert all(r.residual <= 1e-10 for r in res)
    r = mean_field(2, 1.0, 0.0)  # frozen velocities: the limit c -> 0+
    assert r.velocity_distribution.tolist() == [1.0, 0.0, 0.0]
    assert mean_field(2, 0.0, 0.0).flow == 0.0 and mean_field(2, 0.0, 1e-9).g[2] > 1 - 1e-8
    r = mean_field(2, 0.3, 0.4)
    assert abs(sum(r.cluster3_occupation.values()) - 1) < 1e-14
    assert abs(r.headway_distribution.sum() - 1) < 1e-14 and abs(r.jam_sizes.sum() - 1) < 1e-14


def test_fifty_densities_in_one_call_equal_single_calls():
    # (Its wall time is in benchmarks/bench_mean_field_comf.py.)
    dens = np.linspace(0.01, 0.99, 50)
    res = mean_field(5, 0.5, dens[::-1])
    assert [r.density for r in res] == dens[::-1].tolist()
    for k in (0, 20, 49):
        assert res[k].flow == mean_field(5, 0.5, dens[::-1][k]).flow


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0, 0.5, 0.2), "vmax"),
        ((2, 1.5, 0.2), "p must"),
        ((2, 0.5, -0.1), "density"),
        ((2, 0.5, [0.1, "x"]), "density"),
    ],
)
def test_bad_input(args, match):
    with pytest.raises(ParameterError, match=match):
        mean_field(*args)
    with pytest.raises(ParameterError, match="ordering"):
        mean_field(2, 0.5, 0.2, ordering="R4321")
