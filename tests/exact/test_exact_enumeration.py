"""Exact enumeration of small rings: chain invariants and a literal brute-force chain."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError, has_predecessor
from nasch.exact import exact_stationary
from nasch.exact._chain import transition_matrix
from nasch.exact._space import (
    count_sequences,
    count_sequences_slow,
    decode,
    enumerate_necklaces,
)
from nasch.exact.enumerate import _orbit_sizes, estimate_states

CASES = [(1, 0.5, 6, 3), (2, 0.3, 8, 3), (2, 0.75, 7, 4), (3, 0.5, 9, 3), (3, 0.1, 6, 2)]


@pytest.mark.parametrize(("vmax", "p", "length", "cars"), CASES)
@pytest.mark.parametrize("image", [True, False])
def test_rows_sum_to_one_and_orbits_count_all_sequences(vmax, p, length, cars, image):
    rows = enumerate_necklaces(length, cars, vmax, image=image)
    matrix = transition_matrix(rows, vmax, p)
    np.testing.assert_allclose(np.asarray(matrix.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-14)
    # Every (gap, velocity) sequence with a marked car is one rotation of one necklace.
    period = _orbit_sizes(rows, length) * cars // length
    assert period.sum() == count_sequences(length, cars, vmax, image=image)


@pytest.mark.parametrize("image", [True, False])
def test_chunked_generation_gives_the_same_states(image):
    whole = enumerate_necklaces(12, 5, 3, image=image)
    pieces = enumerate_necklaces(12, 5, 3, image=image, chunk=37)
    assert np.array_equal(whole, pieces)


def test_state_counts_in_closed_form_equal_the_direct_convolution():
    for vmax in (1, 2, 3):
        for length in range(1, 13):
            for cars in range(1, length + 1):
                for image, weight2 in itertools.product((True, False), repeat=2):
                    fast = count_sequences(length, cars, vmax, image=image, weight2=weight2)
                    slow = count_sequences_slow(length, cars, vmax, image=image, weight2=weight2)
                    assert fast == slow, (vmax, length, cars, image, weight2)


@pytest.mark.parametrize(("vmax", "p", "length", "cars"), CASES)
def test_stationary_vector_is_a_fixed_point(vmax, p, length, cars):
    r = exact_stationary(vmax, p, length=length, cars=cars, return_distribution=True)
    pi, matrix = r.extra["pi"], r.extra["matrix"]
    assert r.residual <= 1e-12
    assert np.max(np.abs(matrix.T @ pi - pi)) <= 1e-12
    assert abs(pi.sum() - 1.0) < 1e-12 and pi.min() >= 0.0
    assert r.extra["closed_classes"] == 1


@pytest.mark.parametrize(("vmax", "p", "length", "cars"), CASES)
def test_garden_of_eden_states_have_probability_zero(vmax, p, length, cars):
    full = exact_stationary(
        vmax, p, length=length, cars=cars, include_garden_of_eden=True, return_distribution=True
    )
    d, v = decode(full.extra["rows"], vmax)
    n_goe = 0
    for gaps_row, vel_row, prob in zip(d, v, full.extra["pi"], strict=True):
        pos = np.concatenate([[0], np.cumsum(gaps_row[:-1] + 1)])
        if not has_predecessor((pos, vel_row), vmax=vmax, p=p, length=length):
            n_goe += 1
            assert prob == 0.0
    assert n_goe > 0
    reduced = exact_stationary(vmax, p, length=length, cars=cars)
    assert abs(full.flow - reduced.flow) < 1e-12
    np.testing.assert_allclose(full.g, reduced.g, rtol=0, atol=1e-12)
    assert full.recurrent_states == reduced.recurrent_states


def _literal_step(pos, vel, length, vmax, brakes):
    """R1-R4 written out for one choice of the random decisions."""
    n = len(pos)
    new_v = []
    for i in range(n):
        d = (pos[(i + 1) % n] - pos[i] - 1) % length
        u = min(vel[i] + 1, vmax, d)
        new_v.append(max(u - 1, 0) if brakes[i] else u)
    moved = sorted(((pos[i] + new_v[i]) % length, new_v[i]) for i in range(n))
    return tuple(x for x, _ in moved), tuple(w for _, w in moved)


def _brute_force(vmax, p, length, cars):
    """Stationary state of the chain on all configurations, no symmetry, by power iteration."""
    configs = [
        (pos, vel)
        for pos in itertools.combinations(range(length), cars)
        for vel in itertools.product(range(vmax + 1), repeat=cars)
    ]
    index = {c: i for i, c in enumerate(configs)}
    t = np.zeros((len(configs), len(configs)))
    for i, (pos, vel) in enumerate(configs):
        for br in itertools.product((0, 1), repeat=cars):
            k = sum(br)
            t[i, index[_literal_step(pos, vel, length, vmax, br)]] += p**k * (1 - p) ** (cars - k)
    pi = np.full(len(configs), 1.0 / len(configs))
    for _ in range(20000):
        new = pi @ t
        if np.max(np.abs(new - pi)) < 1e-15:
            break
        pi = new
    flow = sum(w * sum(vel) for w, (_, vel) in zip(pi, configs, strict=True)) / length
    g = np.zeros(vmax + 1)
    c3 = dict.fromkeys((f"{a}{b}{c}" for a in "01" for b in "01" for c in "01"), 0.0)
    headway = np.zeros(length - cars + 1)
    for w, (pos, vel) in zip(pi, configs, strict=True):
        for x in vel:
            g[x] += w / cars
        occ = [0] * length
        for x in pos:
            occ[x] = 1
        for j in range(length):
            key = f"{occ[j]}{occ[(j + 1) % length]}{occ[(j + 2) % length]}"
            c3[key] += w / length
        for i in range(cars):
            headway[(pos[(i + 1) % cars] - pos[i] - 1) % length] += w / cars
    return flow, g, c3, headway


@pytest.mark.parametrize(
    ("vmax", "p", "length", "cars"), [(1, 0.4, 6, 3), (2, 0.5, 6, 2), (3, 0.2, 5, 2)]
)
def test_symmetry_reduced_chain_equals_literal_chain(vmax, p, length, cars):
    flow, g, c3, headway = _brute_force(vmax, p, length, cars)
    r = exact_stationary(vmax, p, length=length, cars=cars)
    assert abs(r.flow - flow) < 1e-10
    np.testing.assert_allclose(r.g, g, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.headway_distribution, headway, rtol=0, atol=1e-10)
    for key, value in c3.items():
        assert abs(r.cluster3_occupation[key] - value) < 1e-10, key


def test_consistency_of_the_observables():
    r = exact_stationary(2, 0.5, length=10, cars=3)
    c = 0.3
    assert abs(r.flow - c * r.mean_velocity) < 1e-14
    assert abs(r.g.sum() - 1) < 1e-14 and abs(r.headway_distribution.sum() - 1) < 1e-14
    # Headway: each car occupies 1 + gap cells.
    assert abs(r.headway_distribution @ (np.arange(8) + 1) - 1 / c) < 1e-12
    occ = r.cluster3_occupation
    assert abs(sum(occ.values()) - 1) < 1e-14
    assert abs(occ["100"] + occ["101"] + occ["110"] + occ["111"] - c) < 1e-14
    assert abs(occ["100"] - occ["001"]) < 1e-14 and abs(occ["110"] - occ["011"]) < 1e-14
    assert abs(r.jam_sizes.sum() - 1) < 1e-14
    # A jam of n cars has n - 1 zero gaps: mean jam size = N / (number of jams) = 1/(1 - P_0).
    assert abs(r.jam_sizes @ np.arange(1, 4) - 1 / (1 - r.headway_distribution[0])) < 1e-12
    np.testing.assert_allclose(r.headway_by_velocity.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(
        r.headway_by_velocity.T @ r.velocity_distribution, r.headway_distribution, atol=1e-14
    )
    # In R2341 no car is at rest: that row is undefined (NaN), as in the simulator.
    b = exact_stationary(2, 0.5, length=10, cars=3, ordering="R2341")
    assert np.all(np.isnan(b.headway_by_velocity[0]))
    np.testing.assert_allclose(b.headway_by_velocity[1:].sum(axis=1), 1.0, atol=1e-14)
    assert b.to_json()["headway_by_velocity"][0][0] is None


def test_ordering_r2341_shifts_the_velocities():
    a = exact_stationary(3, 0.5, length=9, cars=3, ordering="R1234")
    b = exact_stationary(3, 0.5, length=9, cars=3, ordering="R2-R3-R4-R1")
    assert b.ordering == "R2341" and b.velocity_distribution[0] == 0.0
    np.testing.assert_allclose(b.velocity_distribution[1:3], a.g[0:2], atol=1e-15)
    assert abs(b.velocity_distribution[3] - a.g[2] - a.g[3]) < 1e-15
    np.testing.assert_allclose(b.g, a.g, atol=0)
    assert b.flow == a.flow


def test_deterministic_limits_depend_on_the_start():
    with pytest.raises(ParameterError, match=r"p=1.0: the stationary state depends on the start"):
        exact_stationary(2, 1.0, length=9, cars=3)
    # Sec. 5.2: the metastable free state and the state at rest are both stationary at p=1.
    moving = exact_stationary(2, 1.0, length=9, cars=3, initial="..1..1..1")
    assert abs(moving.flow - 1 / 3) < 1e-14 and moving.recurrent_states == 1
    stopped = exact_stationary(2, 1.0, length=9, cars=3, initial="..0..0..0")
    assert stopped.flow == 0.0
    # Sec. 5.1: at p=0 a megajam dissolves to the flow min(vmax c, 1 - c).
    for length, cars in [(10, 4), (12, 3), (9, 2)]:
        start = "0" * cars + "." * (length - cars)
        r = exact_stationary(2, 0.0, length=length, cars=cars, initial=start)
        c = cars / length
        assert abs(r.flow - min(2 * c, 1 - c)) < 1e-14
    # A Garden-of-Eden start ("0.2" of Fig. 5) is first updated once.
    r = exact_stationary(2, 0.0, length=8, cars=2, initial="0.2.....")
    assert abs(r.flow - 0.5) < 1e-14


def test_too_large_state_space_is_refused_before_allocating():
    # Huge rings are refused on a lower bound (compositions of the gaps), instantly.
    with pytest.raises(ParameterError, match=r"at least 10\^296 states .* limit is max_states="):
        exact_stationary(2, 0.5, length=1000, cars=500)
    # Two cars, M = L - 2 gaps: sum over d0 of (min(2, d0) + 1)(min(2, M - d0) + 1) = 9M - 9
    # sequences, half as many necklaces (rounded up).
    states = estimate_states(2, 0.5, length=10**6, cars=2)[0]
    assert states == -(-(9 * (10**6 - 2) - 9) // 2)
    with pytest.raises(ParameterError, match=rf"about {states} states .* limit is max_states="):
        exact_stationary(2, 0.5, length=10**6, cars=2)
    with pytest.raises(ParameterError, match=r"limit is max_transitions=10"):
        exact_stationary(2, 0.5, length=10, cars=3, max_transitions=10)
    with pytest.raises(ParameterError, match=r"cars must be an integer"):
        exact_stationary(2, 0.5, length=10, cars=11)
    with pytest.raises(ParameterError, match=r"initial must have cars=3"):
        exact_stationary(2, 0.0, length=10, cars=3, initial="0.0.......")


@pytest.mark.parametrize(
    ("vmax", "p", "length", "cars"),
    [(1, 0.25, 10, 4), (2, 0.5, 10, 3), (2, 0.1, 12, 5), (3, 0.3, 11, 3), (2, 0.75, 9, 4)],
)
def test_simulator_agrees_with_the_exact_state(vmax, p, length, cars):
    """Monte Carlo vs exact: within K = 4 standard errors (32 independent replicas, seed 2024)."""
    from nasch.simulate import simulate

    k = 4.0
    sim = simulate(
        vmax, p, length=length, cars=cars, steps=25_000, warmup=1_000, replicas=32, seed=2024
    )
    exact = exact_stationary(vmax, p, length=length, cars=cars)
    assert abs(sim.flow.deviation(exact.flow)) < k
    assert np.all(np.abs(sim.g.deviation(exact.g)) < k)
    for key, value in exact.cluster3_occupation.items():
        assert abs(sim.cluster3_occupation[key].deviation(value)) < k, key
    # The error bars are small enough for the comparison to mean something.
    assert sim.flow.stderr < 5e-4


def test_iterative_solver_equals_sparse_lu(monkeypatch):
    import nasch.exact.enumerate as enum

    dense = exact_stationary(2, 0.2, length=11, cars=4, return_distribution=True)
    monkeypatch.setattr(enum, "LU_LIMIT", 10)
    power = exact_stationary(2, 0.2, length=11, cars=4, return_distribution=True)
    assert dense.recurrent_states > 10 and power.residual <= 1e-12
    np.testing.assert_allclose(power.extra["pi"], dense.extra["pi"], rtol=0, atol=1e-13)
    # No power iterations at all: the BiCGSTAB polish alone must reach the residual.
    monkeypatch.setattr(enum, "POWER_ITERATIONS", 0)
    krylov = exact_stationary(2, 0.2, length=11, cars=4, return_distribution=True)
    assert krylov.residual <= 1e-12
    np.testing.assert_allclose(krylov.extra["pi"], dense.extra["pi"], rtol=0, atol=1e-12)


def test_simulator_agrees_in_the_other_ordering_and_distributions():
    """R2341 velocities, headways and jam sizes within K = 4 standard errors (seed 7)."""
    from nasch.simulate import simulate

    k = 4.0
    sim = simulate(
        3,
        0.3,
        length=11,
        cars=3,
        steps=25_000,
        warmup=1_000,
        replicas=32,
        seed=7,
        ordering="R2341",
    )
    exact = exact_stationary(3, 0.3, length=11, cars=3, ordering="R2341")
    assert sim.velocity_distribution.value[0] == 0.0 == exact.velocity_distribution[0]
    assert np.all(
        np.abs(sim.velocity_distribution[1:].deviation(exact.velocity_distribution[1:])) < k
    )
    for est, ref in (
        (sim.headway_distribution, exact.headway_distribution),
        (sim.jam_sizes, exact.jam_sizes),
    ):
        n = len(est.value)
        assert np.all(ref[n:] == 0.0)  # the simulator trims nothing that can occur
        seen = np.asarray(est.stderr) > 0
        assert seen.sum() >= 3
        assert np.all(np.abs(est[seen].deviation(ref[:n][seen])) < k)


# --- Any vmax: the chain is capped at L - N + 1 (docs/exact.md, "Any vmax") -----------------


def test_flow_does_not_depend_on_vmax_beyond_the_gaps():
    """On 3 cars in 10 cells no velocity exceeds 7: every vmax >= 7 has the same state.

    vmax = 7 is below the cap (8) and runs the chain as it is; the others are capped. The
    symbols used to wrap at 16 bits: 16384 raised, 65535 gave flow 0 (ordered so that the
    test stops there, before vmax = 10^9 could allocate its 10^9-entry tables).
    """
    ref = exact_stationary(7, 0.5, length=10, cars=3)
    ref2341 = exact_stationary(7, 0.5, length=10, cars=3, ordering="R2341")
    for vmax in (8, 100, 16384, 65535, 10**9):
        r = exact_stationary(vmax, 0.5, length=10, cars=3)
        assert r.params.vmax == vmax and r.to_json()["vmax"] == vmax
        assert abs(r.flow - ref.flow) < 1e-14, vmax
        # vmax + 1 entries as the simulator's up to 2^16, zero beyond 8; then up to 8 only.
        assert len(r.g) == (vmax + 1 if vmax <= 2**16 else 9)
        np.testing.assert_allclose(r.g[:8], ref.g, rtol=0, atol=1e-14)
        assert np.all(r.g[8:] == 0.0)
        np.testing.assert_allclose(r.headway_distribution, ref.headway_distribution, atol=1e-14)
        b = exact_stationary(vmax, 0.5, length=10, cars=3, ordering="R2341")
        np.testing.assert_allclose(b.velocity_distribution[:8], ref2341.velocity_distribution,
                                   rtol=0, atol=1e-14)  # fmt: skip
        assert np.all(b.velocity_distribution[8:] == 0.0)
    assert 0.2958 < ref.flow < 0.2959


@pytest.mark.parametrize(("vmax", "p", "length", "cars"), [(10, 0.3, 5, 2), (6, 0.5, 5, 3)])
def test_capped_chain_equals_the_literal_chain_of_the_full_vmax(vmax, p, length, cars):
    """The literal chain on every configuration with velocities 0..vmax (no cap, no symmetry)."""
    assert vmax > length - cars + 1
    flow, g, c3, headway = _brute_force(vmax, p, length, cars)
    r = exact_stationary(vmax, p, length=length, cars=cars)
    assert abs(r.flow - flow) < 1e-10
    np.testing.assert_allclose(r.g, g, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.headway_distribution, headway, rtol=0, atol=1e-10)
    for key, value in c3.items():
        assert abs(r.cluster3_occupation[key] - value) < 1e-10, key


def _uncapped(monkeypatch):
    import nasch.exact.enumerate as enum

    monkeypatch.setattr(enum, "chain_vmax", lambda vmax, length, cars, start=0: vmax)


# A law that differs at every velocity, also above the cap (where it must not matter).
LAW20 = [0.6, 0.15, 0.3, 0.1, 0.45, 0.2, 0.35, 0.25, 0.05, 0.4] + [0.5, 0.9] * 5 + [0.7]


@pytest.mark.parametrize(
    ("vmax", "p", "length", "cars", "options"),
    [
        (20, LAW20, 10, 3, {}),
        (20, LAW20, 10, 3, {"ordering": "R2341"}),
        (9, LAW20[:10], 7, 3, {"update": "random-sequential"}),
        (9, 0.4, 7, 2, {"include_garden_of_eden": True}),
        (12, 1.0, 9, 3, {"initial": "..1..1..1"}),
    ],
)
def test_capped_chain_equals_the_uncapped_chain(monkeypatch, vmax, p, length, cars, options):
    """The chain cut at L - N + 1 (law cut with it) gives the uncapped chain's numbers."""
    capped = exact_stationary(vmax, p, length=length, cars=cars, **options)
    _uncapped(monkeypatch)
    full = exact_stationary(vmax, p, length=length, cars=cars, **options)
    assert abs(capped.flow - full.flow) < 1e-13
    for name in ("g", "velocity_distribution", "headway_distribution", "jam_sizes"):
        np.testing.assert_allclose(getattr(capped, name), getattr(full, name), atol=1e-13)
    np.testing.assert_allclose(capped.headway_by_velocity, full.headway_by_velocity,
                               atol=1e-13, equal_nan=True)  # fmt: skip
    assert capped.recurrent_states == full.recurrent_states


def test_a_start_faster_than_the_cap_is_exact():
    """At p = 1 a start decides the class; a car at 10^6 cells/step moves its gap minus one,
    as one at vmax = 3 (above its gap of 2) does: the same orbit. (vmax = 10^6 is above
    PADDED_VMAX: the arrays end at the cap, 7.)"""
    start = (np.array([0, 3, 6]), np.array([10**6, 0, 0]))
    fast = exact_stationary(10**6, 1.0, length=9, cars=3, initial=start)
    slow = exact_stationary(3, 1.0, length=9, cars=3, initial=(start[0], np.array([3, 0, 0])))
    assert fast.flow == slow.flow and fast.recurrent_states == slow.recurrent_states
    assert len(fast.g) == 8 and np.all(fast.g[4:] == 0.0)
    moving = exact_stationary(10**6, 1.0, length=9, cars=3, initial="..1..1..1")
    assert abs(moving.flow - 1 / 3) < 1e-14
    assert exact_stationary(10**6, 1.0, length=9, cars=3, initial="..0..0..0").flow == 0.0


def test_monte_carlo_agrees_at_the_largest_simulated_vmax():
    """vmax = 2^16 - 1 on 3 cars in 10 cells: the simulator (its own cap, min(vmax, L)) agrees
    within K = 4 standard errors (8 replicas, seed 5)."""
    from nasch.simulate import simulate

    sim = simulate(65535, 0.5, length=10, cars=3, steps=20_000, warmup=500, replicas=8,
                   seed=5, observables=["flow"])  # fmt: skip
    exact = exact_stationary(65535, 0.5, length=10, cars=3)
    assert abs(sim.flow.deviation(exact.flow)) < 4.0
    assert sim.flow.stderr < 3e-3


def test_symbols_widen_on_a_long_ring():
    """One car on 20000 cells: symbols up to 19999 * 6 + 5 need 32 bits (16 wrapped: a
    missing-state RuntimeError). The car runs at vmax or vmax - 1: flow (vmax - p) / L."""
    r = exact_stationary(5, 0.5, length=20000, cars=1, return_distribution=True)
    assert r.extra["rows"].dtype.itemsize == 4
    assert r.flow == pytest.approx(4.5 / 20000, rel=1e-13)
    assert r.states == 6 and r.headway_distribution[-1] == 1.0
