"""The n-cluster approximation: exact limits, invariants, the enumeration of W, errors."""

import itertools

import numpy as np
import pytest

from nasch.params import ParameterError
from nasch.theory import _windows, cluster
from nasch.theory._cluster_system import cluster_system
from nasch.theory._solve import ConvergenceError

DENSITIES = np.linspace(0.05, 0.95, 19)


def exact_p10(p, c):
    """P(1, 0) of the exact vmax=1 stationary state, Eq. (2clustsol1)."""
    q = 1.0 - p
    return (1.0 - np.sqrt(1.0 - 4.0 * q * c * (1.0 - c))) / (2.0 * q)


def occupation_pairs(result):
    """P(n_j, n_{j+1}) (occupations) from the returned cluster probabilities."""
    prob = result.extra["cluster_probabilities"]
    n = prob.ndim
    if n == 1:
        single = np.array([prob[0], prob[1:].sum()])
        return np.outer(single, single)
    pair = prob.sum(axis=tuple(range(2, n)))
    return np.array([[pair[0, 0], pair[0, 1:].sum()], [pair[1:, 0].sum(), pair[1:, 1:].sum()]])


# -- exact results for vmax = 1 --------------------------------------------------------------
@pytest.mark.parametrize("ordering", ["R2341", "R1234"])
@pytest.mark.parametrize("n", [2, 3, 4, 6])
@pytest.mark.parametrize("p", [0.1, 0.5, 0.8])
def test_vmax1_every_n_from_2_is_exact(n, p, ordering):
    results = cluster(1, p, DENSITIES, n=n, ordering=ordering)
    for r in results:
        c = r.density
        assert r.residual <= 1e-10
        assert abs(r.flow - 0.5 * (1 - np.sqrt(1 - 4 * (1 - p) * c * (1 - c)))) < 1e-10
        if ordering == "R2341":
            pairs = occupation_pairs(r)
            p10 = exact_p10(p, c)
            expected = np.array([[1 - c - p10, p10], [p10, c - p10]])
            np.testing.assert_allclose(pairs, expected, atol=1e-10, rtol=0)


def test_vmax1_gap_and_jam_distributions_are_the_exact_chains():
    p, c = 0.5, 0.3
    r = cluster(1, p, c, n=3)
    p10 = exact_p10(p, c)
    p00, p11, d = 1 - c - p10, c - p10, 1 - c
    k = np.arange(1, r.headway_distribution.size)
    # P_0 = P(1|1); P_k = P(0|1) P(0|0)^(k-1) P(1|0): the 2-cluster chain is exact.
    gaps = np.concatenate(([p11 / c], (p10 / c) * (p00 / d) ** (k - 1) * (p10 / d)))
    np.testing.assert_allclose(r.headway_distribution, gaps, atol=1e-12, rtol=0)
    jam_len = np.arange(1, r.jam_sizes.size + 1)
    np.testing.assert_allclose(
        r.jam_sizes, (p11 / c) ** (jam_len - 1) * (p10 / c), atol=1e-12, rtol=0
    )
    # The truncated tails are below 1e-16 and the mean gap is 1/c - 1.
    assert abs(r.headway_distribution.sum() - 1) < 1e-14 and abs(r.jam_sizes.sum() - 1) < 1e-14
    assert (
        abs(np.dot(np.arange(r.headway_distribution.size), r.headway_distribution) - (1 / c - 1))
        < 1e-12
    )


# -- n = 1 is mean-field theory ---------------------------------------------------------------
def mean_field_velocities(vmax, p, c):
    """Independent MF: cells independent, c_v the density of cars with velocity v (R1234).

    A car of velocity v accelerates to v1 = min(v + 1, vmax) (R1); with independent cells its
    gap is k < v1 with probability d^k c and >= v1 with probability d^v1 (R2); it then brakes
    with probability p (R3). The stationary c_v is the fixed point of this linear chain.
    """
    d = 1.0 - c
    chain = np.zeros((vmax + 1, vmax + 1))  # chain[v, u]: velocity v -> u
    for v in range(vmax + 1):
        v1 = min(v + 1, vmax)
        for gap in range(v1 + 1):
            prob = d**gap * (c if gap < v1 else 1.0)
            chain[v, gap] += (1 - p) * prob
            chain[v, max(gap - 1, 0)] += p * prob
    w, vec = np.linalg.eig(chain.T)
    stat = np.real(vec[:, np.argmin(np.abs(w - 1))])
    return c * stat / stat.sum()


@pytest.mark.parametrize("vmax", [1, 2, 3])
def test_n1_is_mean_field(vmax):
    p = 0.3
    for r in cluster(vmax, p, DENSITIES, n=1, ordering="R1234"):
        c = r.density
        cv = mean_field_velocities(vmax, p, c)
        # The solve is good to |J^+| times its residual (|J^+|_inf <= 3.8 on this grid,
        # measured; Newton may stop anywhere below the polish goal 1e-12), the reference
        # eigenvector to n u / (spectral gap), gap >= 0.73 here: ~1e-15.
        atol = 10.0 * r.residual + 1e-14
        np.testing.assert_allclose(r.velocity_distribution * c, cv, atol=atol, rtol=0)
        assert abs(r.flow - np.dot(np.arange(vmax + 1), cv)) < vmax * (vmax + 1) / 2 * atol


def test_n1_reproduces_printed_mean_field_closed_forms():
    p = 0.4
    q = 1 - p
    for c in DENSITIES:
        d = 1 - c
        r1 = cluster(1, p, c, n=1, ordering="R1234")
        # Eqs. (mf1), (mf2).
        np.testing.assert_allclose(r1.velocity_distribution * c, [(c + p * d) * c, q * c * d])
        r2 = cluster(2, p, c, n=1, ordering="R1234")
        # The solution printed below Eqs. (mf2a)-(mf2c), and the Sec. 4.1 flow.
        den = 1 - p * d**2
        cv = [(1 + p * d) * c**2 / den, q * (1 - q * d**2) * d * c / den, q**2 * d**3 * c / den]
        np.testing.assert_allclose(r2.velocity_distribution * c, cv, atol=1e-12)
        assert abs(r2.flow - q * (1 + q * d**2) * d * c / den) < 1e-12
    # In R2341 the 1-cluster flow is also the MF flow q c (1 - c) for vmax = 1.
    r = cluster(1, p, 0.3, n=1)
    assert abs(r.flow - q * 0.3 * 0.7) < 1e-12


# -- invariants --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("vmax", "n", "ordering"), [(2, 4, "R2341"), (2, 3, "R1234"), (3, 2, "R2341")]
)
def test_consistency_density_and_residual(vmax, n, ordering):
    p = 0.3
    system = cluster_system(n, vmax, ordering, p)
    for r in cluster(vmax, p, [0.15, 0.4, 0.7], n=n, ordering=ordering):
        prob = r.extra["cluster_probabilities"]
        assert prob.shape == (system.s,) * n and abs(prob.sum() - 1) < 1e-12
        assert prob.min() > -1e-14
        left, right = prob.sum(axis=0), prob.sum(axis=-1)  # Kolmogorov consistency
        np.testing.assert_allclose(left, right, atol=1e-12, rtol=0)
        for axis in range(n):  # the density in every cell of the cluster
            occ = np.moveaxis(prob, axis, 0)[1:].sum()
            assert abs(occ - r.density) < 1e-12
        x = prob.ravel()[system.states]
        assert np.abs(system.residual(x)).max() <= 1e-10 and r.residual <= 1e-10
        assert abs(r.flow - r.density * np.dot(np.arange(vmax + 1), r.g)) < 1e-12
        occ3 = r.cluster3_occupation
        assert abs(sum(occ3.values()) - 1) < 1e-12
        assert abs(occ3["100"] - occ3["001"]) < 1e-12 and abs(occ3["110"] - occ3["011"]) < 1e-12
        assert abs(r.headway_distribution.sum() - 1) < 1e-12
        assert (
            abs(
                np.dot(np.arange(r.headway_distribution.size), r.headway_distribution)
                - (1 / r.density - 1)
            )
            < 1e-9
        )
        assert abs(r.jam_sizes.sum() - 1) < 1e-12


def test_step_conserves_density_and_consistency_off_the_solution():
    system = cluster_system(3, 2, "R2341", 0.5)
    x = system.cold_start(0.37)
    for _ in range(3):
        x = system.step(x)
        np.testing.assert_allclose(system.a_matrix @ x, system.rhs(0.37), atol=1e-14)


def test_r1234_moves_equal_velocities_at_the_fixed_point():
    # In R1234 a car's velocity is its last move; stationarity makes the next move's law equal.
    for r in cluster(2, 0.25, [0.1, 0.5, 0.8], n=3, ordering="R1234"):
        np.testing.assert_allclose(r.g, r.velocity_distribution, atol=1e-10)


def test_jacobian_matches_finite_differences():
    system = cluster_system(3, 2, "R2341", 0.3)
    x = system.cold_start(0.3)
    jac = system.jacobian(x)
    rng = np.random.default_rng(1)
    dx = rng.normal(size=x.size) * 1e-6
    fd = (system.residual(x + dx) - system.residual(x - dx)) / 2
    np.testing.assert_allclose(jac @ dx, fd, atol=1e-12)


# -- W against a literal application of R1-R4 ---------------------------------------------------
def literal_w(n, vmax, ordering, p):
    s = vmax + 2 if ordering == "R1234" else vmax + 1
    length = n + 2 * vmax
    w = np.zeros((s**n, s**length))
    for idx, window in enumerate(itertools.product(range(s), repeat=length)):
        cars = [i for i in range(length) if window[i]]
        plans = []
        for i in cars:
            v = window[i] - 1 if ordering == "R1234" else window[i]
            v = min(v + 1, vmax) if ordering == "R1234" else v  # R1 (done in R2341)
            ahead = [j for j in cars if j > i]
            gap = ahead[0] - i - 1 if ahead else vmax  # beyond the window: far away
            plans.append((i, min(v, gap)))  # R2
        for brakes in itertools.product((0, 1), repeat=len(cars)):
            weight = 1.0
            new = [0] * n
            for (i, v2), b in zip(plans, brakes, strict=True):
                weight *= p if b else 1 - p
                move = max(v2 - b, 0)  # R3 (a stopped car cannot brake further)
                x = i + move - vmax  # R4
                if 0 <= x < n:
                    new[x] = move + 1 if ordering == "R1234" else min(move + 1, vmax)
            target = int(np.ravel_multi_index(new, (s,) * n))
            w[target, idx] += weight
    return w


@pytest.mark.parametrize(
    ("n", "vmax", "ordering"), [(2, 2, "R2341"), (1, 3, "R2341"), (2, 1, "R1234"), (1, 2, "R1234")]
)
def test_w_matches_literal_rules(n, vmax, ordering):
    p = 0.3
    ref = literal_w(n, vmax, ordering, p)
    got = _windows.transition_matrix(n, vmax, ordering, p).toarray()
    np.testing.assert_allclose(got, ref, atol=1e-13)
    np.testing.assert_allclose(got.sum(axis=0), 1.0, atol=1e-13)


# -- edges, errors, caching ----------------------------------------------------------------------
def test_density_zero_and_one():
    empty, jam = cluster(2, 0.5, [0.0, 1.0], n=3)
    assert empty.flow == 0.0 and jam.flow == 0.0
    assert empty.residual < 1e-14 and jam.residual < 1e-14
    np.testing.assert_allclose(jam.g, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(empty.g, [0.0, 0.5, 0.5])  # a lone car: vmax unless it brakes
    assert empty.cluster3_occupation["000"] == 1.0 and jam.cluster3_occupation["111"] == 1.0


def test_array_keeps_order_and_matches_scalar_calls():
    densities = [0.6, 0.1, 0.35, 0.1, 0.1, 1.0, 0.0]
    results = cluster(2, 0.5, densities, n=3)
    assert [r.density for r in results] == densities
    for r in results:
        assert abs(r.flow - cluster(2, 0.5, r.density, n=3).flow) < 1e-11
    assert isinstance(cluster(2, 0.5, np.float64(0.2), n=2).flow, float)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vmax": 0, "p": 0.5, "density": 0.2}, "vmax"),
        ({"vmax": 2, "p": -0.1, "density": 0.2}, "p"),
        ({"vmax": 2, "p": 0.5, "density": 1.2}, "density"),
        ({"vmax": 2, "p": 0.5, "density": [0.2, np.nan]}, "density"),
        ({"vmax": 2, "p": 0.5, "density": 0.2, "n": 0}, "n"),
        ({"vmax": 2, "p": 0.5, "density": 0.2, "ordering": "R4321"}, "ordering"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        cluster(**kwargs)


def test_too_large_window_says_size_and_limit():
    with pytest.raises(ParameterError, match=r"n=12 with vmax=2 .* windows, more than the limit"):
        cluster(2, 0.5, 0.2, n=12)


def test_stored_index_types_hold_their_largest_index():
    """The images' integer types come from the sizes: the cache files' int32/int32/int8
    within the limits, wider (not wrapped) where an index would not fit."""
    small = _windows.entry_types(3, 2, "R1234")
    assert [t.itemsize for t in small] == [4, 4, 1]
    e = _windows.transition_entries(2, 1, "R2341")
    assert [e[k].dtype.itemsize for k in ("target", "window", "braked", "random")] == [4, 4, 1, 1]
    # 3^22 windows (beyond MAX_WINDOWS, so never enumerated) would need 64-bit indices.
    assert _windows.entry_types(20, 1, "R1234")[1].itemsize == 8
    with pytest.raises(ParameterError, match=r"^cluster indices reach .* more than int64"):
        _windows.entry_types(200, 1, "R1234")


def test_non_convergence_raises_with_residual():
    with pytest.raises(ConvergenceError, match="residual"):
        cluster(2, 0.5, 0.3, n=3, tol=1e-30, max_iter=2)


def test_w_is_cached_on_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("NASCH_CACHE_DIR", str(tmp_path))
    _windows.transition_entries.cache_clear()
    first = _windows.transition_entries(2, 1, "R2341")
    files = list(tmp_path.iterdir())
    assert [f.name for f in files] == [f"cluster-W-v{_windows.FORMAT_VERSION}-R2341-vmax1-n2.npz"]
    _windows.transition_entries.cache_clear()
    again = _windows.transition_entries(2, 1, "R2341")
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    files[0].write_bytes(b"damaged")  # a broken cache file is rebuilt, not trusted
    _windows.transition_entries.cache_clear()
    np.testing.assert_array_equal(
        _windows.transition_entries(2, 1, "R2341")["target"], first["target"]
    )
    _windows.transition_entries.cache_clear()


# -- Monte Carlo: the n-cluster flow approaches the simulation as n grows ---------------------
def simulate_flow(vmax, p, density, length, steps, warmup, rng):
    """Plain NumPy NaSch ring (R1-R4, parallel update); flow = mean cars crossing a bond."""
    cars = round(density * length)
    pos = np.sort(rng.choice(length, cars, replace=False))
    vel = np.zeros(cars, dtype=np.int64)
    total = 0
    for t in range(warmup + steps):
        gap = (np.roll(pos, -1) - pos - 1) % length  # cars keep their cyclic order
        vel = np.minimum(np.minimum(vel + 1, vmax), gap)  # R1, R2
        brake = rng.random(cars) < p
        vel = np.where(brake, np.maximum(vel - 1, 0), vel)  # R3
        pos = (pos + vel) % length  # R4
        if t >= warmup:
            total += vel.sum()
    return total / (steps * length)


#: The package's default warm-up, ``max(10000, 2 length)`` (:func:`nasch.simulate`), for
#: the ring of 20000 cells: shorter warm-ups leave it visibly unrelaxed at c = 0.1.
WARMUP = max(10000, 2 * 20000)


def monte_carlo(density, seed, replicas=8):
    """The recorded flow's independent check: the NumPy ring above, same sizes and warm-up."""
    streams = np.random.SeedSequence([seed, round(density * 1000)]).spawn(replicas)
    values = [
        simulate_flow(2, 0.5, density, 20000, 5000, WARMUP, np.random.default_rng(s))
        for s in streams
    ]
    return np.mean(values), np.std(values, ddof=1) / np.sqrt(replicas)


#: vmax=2, p=0.5 flows recorded once with ``nasch.simulate(2, 0.5, density=c, length=20000,
#: steps=5000, replicas=8, seed=20261212)`` and its default warm-up (40000 steps) from a random
#: start: mean, standard error over the 8 replicas, and the drift check (flow in the second
#: half of the measurement minus the first, in standard errors). density -> (flow, stderr,
#: drift).
MC_VMAX2_P05 = {
    0.1: (0.14534147875, 1.735e-05, -0.60),
    0.2: (0.238544185, 1.1774e-04, -0.04),
    0.3: (0.2444935075, 7.646e-05, -1.95),
    0.5: (0.19662656125, 8.465e-05, 0.11),
}


def test_recorded_monte_carlo_had_relaxed():
    from nasch.observables.result import DRIFT_LIMIT

    assert all(abs(drift) <= DRIFT_LIMIT for *_, drift in MC_VMAX2_P05.values())


def cluster_errors(n):
    results = cluster(2, 0.5, list(MC_VMAX2_P05), n=n)
    return np.array([abs(r.flow - MC_VMAX2_P05[r.density][0]) for r in results])


def test_cluster_flow_approaches_monte_carlo():
    worst = [cluster_errors(n).max() for n in range(1, 6)]
    # The largest deviation shrinks with every n (0.083, 0.046, 0.016, 0.0058, 0.0029) ...
    assert all(b < a for a, b in itertools.pairwise(worst)), worst
    # ... to a few per cent of the maximal flow (~0.25) at n = 4 and about 1% at n = 5.
    assert worst[3] < 0.01 and worst[4] < 0.003
    # The n-cluster approximation is not exact for vmax = 2: n = 5 is still resolved by the
    # simulation (well over 10 standard errors at every density).
    stderr = np.array([MC_VMAX2_P05[c][1] for c in MC_VMAX2_P05])
    assert np.all(cluster_errors(5) > 10 * stderr)


@pytest.mark.slow
def test_recorded_monte_carlo_reproduces_with_another_seed():
    for density, (flow, stderr, _) in MC_VMAX2_P05.items():
        value, err = monte_carlo(density, seed=7)
        assert abs(value - flow) < 4 * np.hypot(stderr, err), (density, value, flow)


@pytest.mark.slow
def test_larger_clusters_keep_approaching_monte_carlo():
    worst = [cluster_errors(n).max() for n in range(5, 9)]
    assert all(b < a for a, b in itertools.pairwise(worst)), worst


@pytest.mark.parametrize("ordering", ["R1234", "R2341"])
def test_n1_equals_the_mean_field_module(ordering):
    from nasch.theory import mean_field

    for vmax in (1, 2, 3):
        ours = cluster(vmax, 0.35, DENSITIES, n=1, ordering=ordering)
        theirs = mean_field(vmax, 0.35, DENSITIES, ordering=ordering)
        for a, b in zip(ours, theirs, strict=True):
            assert abs(a.flow - b.flow) < 1e-12
            np.testing.assert_allclose(a.velocity_distribution, b.velocity_distribution, atol=1e-12)


@pytest.mark.parametrize("p", [0.01, 0.99])
def test_small_and_large_p_diagrams_converge_and_are_unimodal(p):
    # Near the deterministic limits many probabilities are ~p^k or (1-p)^k: the continuation
    # must neither stall nor jump to the degenerate empty-road + jam solution.
    flows = np.array([r.flow for r in cluster(2, p, np.linspace(0.02, 0.98, 25), n=4)])
    peak = flows.argmax()
    assert np.all(np.diff(flows[: peak + 1]) > 0) and np.all(np.diff(flows[peak:]) < 0)
    assert flows.min() > 0
