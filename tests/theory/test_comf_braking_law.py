"""COMF with a braking law p_v: the master equation built literally, sum rules, the two
states (compact v after R1, extended u before it), and the model's measured accuracy."""

import numpy as np
import pytest

from nasch import ParameterError
from nasch.theory import _comf, comf

VDR2 = (0.5, 0.1, 0.1)  # VDR, vmax = 2: the compact state
CRUISE2 = (0.25, 0.25, 0.0)  # cruise control, vmax = 2: the extended state
VDR1 = (0.5, 0.1)  # VDR, vmax = 1: the extended state


def _outcomes(v, n, brake):
    """R2 then R3: the cells moved ``beta`` and their probability."""
    v2 = min(v, n)
    return [(0, 1.0)] if v2 == 0 else [(v2, 1 - brake), (v2 - 1, brake)]


def _literal(law, r):
    """``(moved, one step of the master equation, distribution)`` by explicit loops, on the
    state the law needs: (n, v after R1) braking at p_(v-1), or (n, u before R1) at p_u."""
    vmax = len(law) - 1
    extended = "P_nu" in r.extra
    table = r.extra["P_nu"] if extended else r.extra["P_nv"]
    dist = {(n, k): table[n, k] for n in range(table.shape[0]) for k in range(table.shape[1])}
    moved = np.zeros(vmax + 1)
    new: dict = {}
    for (n, k), prob in dist.items():
        v, brake = (min(k + 1, vmax), law[k]) if extended else (k + 1, law[k])
        for beta, w in _outcomes(v, n, brake):
            moved[beta] += prob * w
            label = beta if extended else min(beta + 1, vmax) - 1
            for alpha in range(vmax + 1):
                key = (n - beta + alpha, label)
                new[key] = new.get(key, 0.0) + prob * w * r.g[alpha]
    return moved, new, dist


@pytest.mark.parametrize(
    ("law", "c"),
    [(VDR2, 0.15), (VDR2, 0.5), (CRUISE2, 0.5), (VDR1, 0.3), ((0.1, 0.3, 0.2, 0.2), 0.2)],
)
def test_law_is_stationary_under_the_literal_master_equation(law, c):
    r = comf(len(law) - 1, law, c)
    assert r.residual <= 1e-10 and r.p == law
    assert ("P_nu" in r.extra) == (law[-2] != law[-1])
    moved, new, dist = _literal(law, r)
    assert np.max(np.abs(moved - r.g)) < 1e-10  # self-consistency
    assert max(abs(new.get(k, 0.0) - dist.get(k, 0.0)) for k in set(new) | set(dist)) < 1e-10
    pn = r.headway_distribution
    assert abs(sum(dist.values()) - 1) < 1e-12  # (COMFnorm)
    assert abs(c * (np.arange(1, pn.size + 1) @ pn) - 1) < 1e-10  # (COMFdensity)
    assert abs(r.flow - c * (np.arange(len(law)) @ r.g)) < 1e-15
    assert abs(r.velocity_distribution.sum() - 1) < 1e-12
    assert np.allclose(r.extra["P_nv"].sum(axis=1)[: pn.size], pn, atol=1e-16)


@pytest.mark.parametrize("vmax", [1, 2, 3])
def test_extended_state_with_a_constant_law_is_nasch(vmax):
    """The extended chain lumps onto the compact one for a constant law."""
    law = (0.3,) * (vmax + 1)
    for c in (0.1, 0.45, 0.8):
        nasch = comf(vmax, 0.3, c)
        assert comf(vmax, list(law), c).flow == nasch.flow  # a constant law is its number
        x0 = _comf._g_to_unknowns(nasch.g)
        chain = _comf._Chain(vmax, law, extended=True)
        x, (pn, pnu), residual, _ = _comf._solve_point(chain, c, x0, 1e-10)
        g = _comf._unknowns_to_g(x)
        # The lumped chain's equations hold at NaSch's solution as well as NaSch's own do
        # (which stop anywhere below the polish goal 1e-12, or up to tol); evaluating them
        # through the other chain adds round-off (measured <= 1e-15).
        assert residual <= nasch.residual + 1e-13
        assert np.max(np.abs(g - nasch.g)) < 1e-12
        n = min(pn.shape[0], nasch.headway_distribution.size)
        assert np.max(np.abs(pn[:n] - nasch.extra["P_nv"][:n])) < 1e-12
        assert np.max(np.abs(pnu.sum(axis=1)[:n] - nasch.headway_distribution[:n])) < 1e-12


def test_vdr_slows_the_flow_and_limits_follow_the_law():
    # Free flow hardly changes (few cars stop); in congested traffic the flow drops.
    assert comf(2, VDR2, 0.1).flow < comf(2, 0.1, 0.1).flow
    for c in (0.3, 0.6):
        assert comf(2, VDR2, c).flow < comf(2, 0.1, c).flow - 1e-2
    free = comf(2, CRUISE2, 0.0)
    assert free.g.tolist() == [0.0, 0.0, 1.0]  # a car alone at vmax never brakes
    assert comf(2, VDR2, 0.0).g.tolist() == [0.0, 0.1, 0.9]
    assert comf(2, VDR2, 1.0).flow == 0.0


@pytest.mark.parametrize(
    ("law", "message"),
    [
        ((1.0, 0.1, 0.1), r"p\[0\] must be in \(0, 1\) for COMF"),
        ((0.5, 0.0, 0.1), r"p\[1\] must be in \(0, 1\)"),
        ((0.5, 0.1, 1.0), r"p\[2\] must be in \(0, 1\)"),
        ((0.5, 0.1), "vmax \\+ 1 = 3 numbers"),
    ],
)
def test_laws_without_a_unique_stationary_state_are_refused(law, message):
    with pytest.raises(ParameterError, match=message):
        comf(2, law, 0.3)


def test_vmax1_vdr_is_not_exact():
    """For NaSch at vmax = 1 COMF is exact; for VDR it overestimates the flow. The exact
    ring flows fall with L towards the simulation (c = 0.5: L = 8: 0.2263, 12: 0.2104,
    16: 0.2047, 18: 0.2030; L = 4000 simulation 0.1900(1)); COMF gives 0.2129, above
    already the ring of 12 cells."""
    from nasch.exact import exact_stationary

    ring = exact_stationary(1, VDR1, length=12, cars=6).flow
    assert comf(1, VDR1, 0.5).flow > ring + 1e-3


@pytest.mark.slow
@pytest.mark.parametrize(
    ("vmax", "law", "c", "bound"),
    [
        # Measured, seed 4, L = 2000, 10^4 steps x 4 replicas: COMF, simulation (stderr).
        (1, VDR1, 0.25, 0.015),  # 0.1804, 0.1695(2)
        (1, VDR1, 0.5, 0.03),  # 0.2129, 0.1898(3)
        (2, VDR2, 0.15, 0.006),  # 0.2798, 0.2769(2)
        (2, VDR2, 0.4, 0.015),  # 0.2919, 0.2816(3)
        (5, (0.5,) + (0.1,) * 5, 0.08, 0.002),  # 0.3909, 0.3909(0): free flow
        (5, (0.5,) + (0.1,) * 5, 0.3, 0.006),  # 0.3476, 0.3451(9)
        (2, CRUISE2, 0.5, 0.01),  # 0.3260, 0.3320(3)
    ],
)
def test_vdr_against_the_simulation(vmax, law, c, bound):
    """COMF is an approximation for a law: it misses the phase separation slow-to-start causes
    (the car ahead's moves are correlated in time, which COMF draws independently)."""
    from nasch.simulate import simulate

    mc = simulate(vmax, law, length=2000, density=c, steps=10000, replicas=4, seed=4).flow
    deviation = comf(vmax, law, c).flow - mc.value
    assert abs(deviation) < bound, (deviation, mc.value, mc.stderr)


def test_vdr_vmax5_has_two_branches():
    """VDR (p0 = 0.5, p = 0.1, vmax = 5): COMF's congested branch, walked down from high
    density, ends at a fold near c = 0.131; the free-flow branch reaches c = 0.137. Between
    them both solve the equations; ``comf`` keeps the congested one and continues below its
    end on the free-flow branch."""
    law = (0.5,) + (0.1,) * 5
    low, mid, high = comf(5, law, [0.12, 0.134, 0.2])
    assert max(r.residual for r in (low, mid, high)) <= 1e-10
    assert low.flow > 0.57 > mid.flow  # free flow at 0.12, congested at 0.134
    assert abs(low.flow - 0.12 * 4.9) < 0.02 and low.g[5] > 0.85
    chain = _comf._Chain(5, law, extended=False)
    x0 = _comf._g_to_unknowns(comf(5, law, 0.12).g)
    free = _comf._solve_point(chain, 0.125, x0, 1e-10)[0]
    x, _, residual, _ = _comf._solve_point(chain, 0.134, free, 1e-10)
    g = _comf._unknowns_to_g(x)
    assert residual <= 1e-10 and 0.134 * (np.arange(6) @ g) > mid.flow + 0.05
    assert abs(comf(5, law, 0.134).flow - mid.flow) < 1e-10  # alone: the same branch


def test_cruise_control_at_low_density_is_refused():
    with pytest.raises(ParameterError, match=r"p_vmax = 0 \(cruise control\) has no unique"):
        comf(2, CRUISE2, 0.1)


@pytest.mark.parametrize(
    ("law_args", "law"),
    [
        (["--p", "0.1", "--p0", "0.5"], VDR2),
        (["--p", "0.25", "--cruise-control"], CRUISE2),
        (["--p-by-velocity", "0.5,0.1,0.1"], VDR2),
    ],
)
def test_command_line_runs_comf_with_a_law(capsys, law_args, law):
    import json

    from nasch.cli import main

    argv = ["theory", "comf", "--vmax", "2", *law_args, "--density", "0.3,0.5", "--json"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["p"] for r in rows] == [list(law)] * 2
    assert [r["flow"] for r in rows] == [r.flow for r in comf(2, law, [0.3, 0.5])]
    argv = ["theory", "comf", "--vmax", "2", "--p", "0.25", "--cruise-control", "--density", "0.1"]
    assert main(argv) == 2
    assert "no unique stationary state" in capsys.readouterr().err
