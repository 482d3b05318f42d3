"""The open road under random-sequential update: the continuous-time TASEP and the enumeration.

At ``vmax = 1`` one step (``length + 1`` elementary updates of a random site) is one unit of
time of the TASEP with entrance rate ``alpha``, hop rate ``1 - p`` and exit rate ``beta``;
its stationary state is computed here from the generator, written independently of the
package. For ``vmax > 1`` the comparison is with the package's enumeration of the same chain.
"""

from __future__ import annotations

import numpy as np
import pytest

from nasch.exact.open_road import open_road_exact
from nasch.open_road import simulate_open_road

K = 4  # standard errors; every seed below is fixed


def _tasep(length: int, p: float, alpha: float, beta: float) -> tuple[float, np.ndarray]:
    """Current and density profile of the continuous-time open TASEP (dense generator)."""
    n = 2**length
    q = np.zeros((n, n))
    exit_rate = np.zeros(n)
    for s in range(n):
        occ = [(s >> x) & 1 for x in range(length)]
        moves = []
        if not occ[0]:
            moves.append((s | 1, alpha))
        for x in range(length - 1):
            if occ[x] and not occ[x + 1]:
                moves.append((s ^ (1 << x) ^ (1 << (x + 1)), 1.0 - p))
        if occ[-1]:
            moves.append((s ^ (1 << (length - 1)), beta))
            exit_rate[s] = beta
        for t, rate in moves:
            q[s, t] += rate
            q[s, s] -= rate
    a = np.vstack([q.T, np.ones(n)])
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    pi = np.linalg.lstsq(a, rhs, rcond=None)[0]
    occupied = (np.arange(n)[:, None] >> np.arange(length)) & 1
    return float(pi @ exit_rate), pi @ occupied


def _run(vmax, p, alpha, beta, length, seed, steps=40000):
    return simulate_open_road(
        vmax, p, alpha=alpha, beta=beta, length=length, steps=steps, warmup=2000,
        replicas=8, seed=seed, sample_every=1, update="random-sequential",
    )  # fmt: skip


@pytest.mark.parametrize(
    ("p", "alpha", "beta", "length", "seed"),
    [(0.25, 0.5, 0.5, 8, 1), (0.0, 1.0, 1.0, 6, 2), (0.5, 0.3, 0.8, 7, 3), (0.2, 0.9, 0.2, 5, 4)],
)
def test_vmax1_is_the_continuous_time_tasep(p, alpha, beta, length, seed):
    current, profile = _tasep(length, p, alpha, beta)
    r = _run(1, p, alpha, beta, length, seed)
    assert abs(r.current.deviation(current)) < K
    assert abs(r.entry_current.deviation(current)) < K
    assert np.all(np.abs(r.density_profile.deviation(profile)) < K)
    assert r.current.stderr < 2e-3  # the test has power: errors of 10^-3


def test_all_rates_one_give_the_catalan_current():
    # alpha = beta = 1, p = 0: J_L = Z_{L-1} / Z_L with Z_N the Catalan number C_{N+1},
    # i.e. (L + 2) / (2 (2L + 1)) (Derrida, Evans, Hakim and Pasquier 1993).
    length = 6
    r = _run(1, 0.0, 1.0, 1.0, length, seed=5)
    assert abs(r.current.deviation((length + 2) / (2 * (2 * length + 1)))) < K


@pytest.mark.parametrize(
    ("vmax", "p", "alpha", "beta", "length", "seed"),
    [
        (2, 0.25, 0.7, 0.5, 5, 6),
        (3, 0.5, 0.6, 0.6, 5, 7),
        (2, (0.6, 0.2, 0.2), 0.6, 0.5, 5, 8),  # VDR
    ],
)
def test_vmax_above_one_matches_the_enumeration(vmax, p, alpha, beta, length, seed):
    exact = open_road_exact(
        vmax, p, alpha=alpha, beta=beta, length=length, update="random-sequential"
    )
    r = _run(vmax, p, alpha, beta, length, seed)
    assert abs(r.current.deviation(exact.current)) < K
    assert abs(r.bulk_density.deviation(exact.bulk_density)) < K
    assert np.all(np.abs(r.density_profile.deviation(exact.density_profile)) < K)
    assert np.all(np.abs(r.velocity_profile.deviation(exact.velocity_profile)) < K)
    assert r.current.stderr < 2e-3


def test_the_update_matters_and_is_reported():
    parallel = simulate_open_road(
        1, 0.25, alpha=0.5, beta=0.5, length=8, steps=20000, warmup=2000, seed=9
    )
    sequential = _run(1, 0.25, 0.5, 0.5, 8, seed=9, steps=20000)
    assert abs(sequential.current.deviation(parallel.current.value)) > 10
    data, plain = sequential.to_json(), parallel.to_json()
    assert data["update"] == "random-sequential" and "update" not in plain
    assert data["time_headway"] is None and plain["time_headway"]  # no headway in steps
