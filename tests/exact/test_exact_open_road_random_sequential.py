"""The exact open road under random-sequential update: the TASEP, symmetry, a literal reference.

At vmax = 1 the random-sequential open road is the continuous-time TASEP with entrance rate
``alpha``, hop rate ``q = 1 - p`` and exit rate ``beta``: each elementary update picks one of
the ``L + 1`` sites, so an event of rate ``r`` has probability ``r / (L + 1)`` per elementary
update, ``r`` per time step of ``L + 1`` of them (uniformisation leaves the stationary state
unchanged). Its current is known exactly (Derrida, Evans, Hakim and Pasquier, J. Phys.
A 26, 1493 (1993)). For vmax > 1 the reference is a literal transcription of the
definition, in exact rationals.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

from nasch.exact.open_road import open_road_exact
from nasch.params import ParameterError
from nasch.road import RoadParams

RS = "random-sequential"

# Tolerance of the currents against the exact values. The exit current is
# sum_s pi(s) c(s) with weights c in [0, 1], so its error is at most the L1 error of pi.
# Up to 1500 states (vmax = 1: L <= 7 at p = 0) pi is a sparse-LU solve refined once, exact
# to rounding (<= 1e-15 here). Above, the iteration stops at a residual ||pi T - pi||_1 of
# about 1e-15 (its largest entry is `residual`, asserted <= 1e-15), and pi's error is that
# residual over the spectral gap of the elementary chain: at p = 0, alpha = beta = 1 the gap
# is 0.0102 at L = 10 (0.33 at L = 2), so the error is <= 1e-13. 1e-12 leaves a factor 10.
TOL = 1e-12


def _road(vmax, p, alpha, beta, length):
    return open_road_exact(vmax, p, alpha=alpha, beta=beta, length=length, update=RS)


# --- vmax = 1: the TASEP ---------------------------------------------------------------------


def _catalan(n: int) -> int:
    return math.comb(2 * n, n) // (n + 1)


@pytest.mark.parametrize("length", range(2, 11))
def test_vmax1_at_p0_and_alpha_beta_1_is_the_tasep(length):
    """J_L = Z_{L-1} / Z_L with Z_N = Catalan(N + 1): (L + 2) / (2 (2 L + 1))."""
    r = _road(1, 0.0, 1.0, 1.0, length)
    exact = _catalan(length) / _catalan(length + 1)
    assert exact == pytest.approx((length + 2) / (2 * (2 * length + 1)), rel=1e-15)
    assert r.residual <= 1e-15
    assert abs(r.current - exact) <= TOL
    assert abs(r.entry_current - exact) <= TOL
    assert abs(r.current - r.density_profile[-1]) <= TOL  # beta * rho(L - 1)
    assert r.to_json()["update"] == RS


def _tasep_current(alpha: float, beta: float, q: float, length: int) -> float:
    """Z_{L-1} / Z_L of Derrida et al. (1993), for hop rate 1; the time scaled by ``q``."""
    a, b = q / alpha, q / beta  # 1 / alpha' and 1 / beta' of the rates alpha / q, beta / q

    def z(n: int) -> float:
        if n == 0:
            return 1.0
        return sum(
            k * math.factorial(2 * n - k - 1) / (math.factorial(n) * math.factorial(n - k))
            * (b ** (k + 1) - a ** (k + 1)) / (b - a)
            for k in range(1, n + 1)
        )  # fmt: skip

    return q * z(length - 1) / z(length)


def _tasep_generator(alpha: float, beta: float, q: float, length: int):
    """Density profile and current of the continuous-time TASEP by a dense 2^L generator."""
    n = 1 << length
    gen = np.zeros((n, n))
    for s in range(n):
        occ = [(s >> x) & 1 for x in range(length)]
        events = []
        if not occ[0]:
            events.append((s | 1, alpha))
        for x in range(length - 1):
            if occ[x] and not occ[x + 1]:
                events.append((s ^ (3 << x), q))
        if occ[-1]:
            events.append((s ^ (1 << (length - 1)), beta))
        for t, rate in events:
            gen[s, t] += rate
            gen[s, s] -= rate
    a = gen.T.copy()
    a[-1] = 1.0  # pi Q = 0 with sum(pi) = 1
    rhs = np.zeros(n)
    rhs[-1] = 1.0
    pi = np.linalg.solve(a, rhs)
    occupation = (np.arange(n)[:, None] >> np.arange(length)) & 1
    rho = pi @ occupation
    return rho, beta * rho[-1]


def test_the_closed_form_is_the_tasep_generator():
    """The formula (transcribed here) against the brute force, before either is used."""
    for alpha, beta, q, length in [(0.3, 0.7, 1.0, 4), (0.8, 0.45, 1.0, 6), (0.5, 0.2, 0.75, 5)]:
        _, current = _tasep_generator(alpha, beta, q, length)
        assert abs(_tasep_current(alpha, beta, q, length) - current) < 1e-13


@pytest.mark.parametrize(
    ("p", "alpha", "beta", "length"),
    [(0.0, 0.3, 0.7, 6), (0.0, 0.8, 0.45, 8), (0.25, 0.5, 0.2, 6), (0.5, 0.9, 0.6, 5)],
)
def test_vmax1_is_the_tasep_for_any_alpha_beta_and_p(p, alpha, beta, length):
    r = _road(1, p, alpha, beta, length)
    assert r.residual <= 1e-15
    assert abs(r.current - _tasep_current(alpha, beta, 1.0 - p, length)) <= TOL
    if length <= 6:
        rho, current = _tasep_generator(alpha, beta, 1.0 - p, length)
        assert np.abs(r.density_profile - rho).max() <= TOL
        assert abs(r.current - current) <= TOL


def test_particle_hole_symmetry_at_vmax1():
    """Holes enter at the exit with beta and hop backwards with 1 - p: alpha <-> beta maps the
    density profile to one minus its mirror image, and keeps the current."""
    a = _road(1, 0.25, 0.3, 0.7, 7)
    b = _road(1, 0.25, 0.7, 0.3, 7)
    assert np.abs(a.density_profile - (1.0 - b.density_profile[::-1])).max() <= TOL
    assert abs(a.current - b.current) <= TOL
    assert a.density_profile.min() >= 0.0 and a.density_profile.max() <= 1.0


def test_vmax1_keeps_the_velocity_and_reaches_every_state():
    """Under a constant law the velocity (moved in its last update or not) is in the state:
    all 3^L configurations are reached for 0 < p, alpha, beta < 1."""
    r = _road(1, 0.25, 0.6, 0.45, 6)
    assert r.states == r.recurrent_states == 3**6
    assert np.all((r.velocity_profile > 0.0) & (r.velocity_profile < 1.0))
    with pytest.raises(ParameterError, match=r"^velocities must be True for update="):
        open_road_exact(1, 0.25, alpha=0.6, beta=0.45, length=6, update=RS, velocities=False)


# --- vmax > 1: a literal reference -----------------------------------------------------------


def _outcomes(cells, vmax, law, alpha, beta):
    """One elementary update of the module docstring, written out: (prob, cells, exit)."""
    length = len(cells)
    share = Fraction(1, length + 1)
    if cells[0] < 0:
        yield share * alpha, (vmax, *cells[1:]), 0
        yield share * (1 - alpha), cells, 0
    else:
        yield share, cells, 0
    for x, v in enumerate(cells):
        if v < 0:
            yield share, cells, 0
            continue
        ahead = [y for y in range(x + 1, length) if cells[y] >= 0]
        rest = share
        if ahead:
            u = min(v + 1, vmax, ahead[0] - x - 1)
        else:
            u = min(v + 1, vmax)
            if x + u >= length:
                yield share * beta, (*cells[:x], -1, *cells[x + 1 :]), 1
                rest, u = share * (1 - beta), length - 1 - x
        for w, weight in ((max(u - 1, 0), law[v]), (u, 1 - law[v])):
            new = list(cells)
            new[x] = -1
            new[x + w] = w
            yield rest * weight, tuple(new), 0


def _reference(vmax, law, alpha, beta, length, *, exact=False):
    """Stationary current, density and velocity profiles: pi (T - I) = 0 with sum(pi) = 1, solved by
    Gauss-Jordan in rationals (``exact``) or by numpy."""
    law = [Fraction(str(q)) for q in law]
    alpha, beta = Fraction(str(alpha)), Fraction(str(beta))
    order = [(-1,) * length]
    index = {order[0]: 0}
    rows = []
    for cells in order:
        row, exits = {}, Fraction(0)
        for prob, new, exited in _outcomes(cells, vmax, law, alpha, beta):
            if prob == 0:
                continue
            j = index.setdefault(new, len(order))
            if j == len(order):
                order.append(new)
            row[j] = row.get(j, 0) + prob
            exits += prob * exited
        rows.append((row, exits))
    n = len(order)
    a = [[Fraction(0)] * (n + 1) for _ in range(n)]  # the system with its right-hand side
    for i, (row, _) in enumerate(rows):
        for j, prob in row.items():
            a[j][i] += prob
        a[i][i] -= 1
    a[-1] = [Fraction(1)] * (n + 1)
    if exact:
        for c in range(n):
            pivot = next(r for r in range(c, n) if a[r][c] != 0)
            a[c], a[pivot] = a[pivot], a[c]
            for r in range(n):
                if r != c and a[r][c] != 0:
                    f = a[r][c] / a[c][c]
                    a[r] = [x - f * y for x, y in zip(a[r], a[c], strict=True)]
        pi = [a[i][n] / a[i][i] for i in range(n)]
    else:
        dense = np.array(a, dtype=float)
        pi = np.linalg.solve(dense[:, :n], dense[:, n]).tolist()
    current = (length + 1) * sum(p * e for p, (_, e) in zip(pi, rows, strict=True))
    rho = [sum(p for p, s in zip(pi, order, strict=True) if s[x] >= 0) for x in range(length)]
    flow = [
        sum(p * s[x] for p, s in zip(pi, order, strict=True) if s[x] > 0) for x in range(length)
    ]
    return current, rho, [f / r if r else math.nan for f, r in zip(flow, rho, strict=True)]


def test_vmax2_length3_at_p0_and_alpha_beta_1():
    """The literal reference gives J = 491/1142 exactly (26 states), and what enters leaves:
    entry_current = alpha P(cell 0 empty), the entrance's own probability."""
    current, rho, vel = _reference(2, [0, 0, 0], 1, 1, 3, exact=True)
    assert current == Fraction(491, 1142)
    r = _road(2, 0.0, 1.0, 1.0, 3)
    assert r.states == 26 and r.residual <= 1e-16
    assert abs(r.current - 491 / 1142) <= TOL and abs(r.entry_current - 491 / 1142) <= TOL
    assert np.abs(r.density_profile - np.array(rho, dtype=float)).max() <= TOL
    assert np.abs(r.velocity_profile - np.array(vel, dtype=float)).max() <= TOL
    assert abs(r.entry_current - (1.0 - r.density_profile[0])) <= TOL


@pytest.mark.parametrize(
    ("vmax", "law", "alpha", "beta", "length"),
    [(2, (0.25, 0.25, 0.25), 0.6, 0.45, 4), (3, (0.0, 0.0, 0.0, 0.0), 1.0, 1.0, 4),
     (2, (0.6, 0.2, 0.1), 0.5, 0.8, 4), (3, (0.5, 0.0, 1.0, 0.3), 0.5, 1.0, 5)],
)  # fmt: skip
def test_vmax_above_1_is_the_literal_reference(vmax, law, alpha, beta, length):
    current, rho, vel = _reference(vmax, law, alpha, beta, length)
    p = law[0] if len(set(law)) == 1 else law
    r = _road(vmax, p, alpha, beta, length)
    assert abs(r.current - float(current)) <= TOL
    assert np.abs(r.density_profile - np.array(rho)).max() <= TOL
    assert np.abs(r.velocity_profile - np.array(vel)).max() <= TOL
    assert abs(r.current - r.entry_current) <= TOL


@pytest.mark.parametrize(
    ("vmax", "p", "length"),
    [(2, 0.25, 8), (3, 0.25, 7), (2, (0.6, 0.25, 0.25), 7), (4, (0.3, 0.3, 0.3, 0.3, 0.0), 6)],
)
def test_vmax_above_1_conserves_cars(vmax, p, length):
    r = _road(vmax, p, 0.5, 0.5, length)
    assert r.residual <= 1e-15
    assert abs(r.current - r.entry_current) <= TOL
    assert abs(r.entry_current - 0.5 * (1.0 - r.density_profile[0])) <= TOL
    assert np.all((r.density_profile >= 0.0) & (r.density_profile <= 1.0))
    assert np.all((r.velocity_profile >= 0.0) & (r.velocity_profile <= vmax))
    assert r.to_json()["p"] == (list(p) if isinstance(p, tuple) else p)


def test_a_braking_law_slows_the_start():
    """VDR (p_0 = 0.6 for a car at rest) carries less than NaSch at p = 0.25."""
    vdr = _road(2, (0.6, 0.25, 0.25), 0.6, 0.6, 6)
    nasch = _road(2, 0.25, 0.6, 0.6, 6)
    assert vdr.current < nasch.current - 1e-3


# --- Corners, sizes and input -----------------------------------------------------------------


@pytest.mark.parametrize("vmax", [1, 2, 3])
def test_deterministic_corners(vmax):
    """p, alpha, beta in {0, 1}: the site picked is still random. At vmax > 1 and p = 1 a car
    that stops never moves again, and the empty road reaches several absorbing jams: that is
    refused in one line, as a parallel road with several classes is."""
    for p, alpha, beta in itertools.product((0.0, 1.0), repeat=3):
        length = vmax + 3
        if vmax > 1 and p == 1.0 and alpha == 1.0:
            with pytest.raises(ParameterError, match="recurrent classes are reachable"):
                _road(vmax, p, alpha, beta, length)
            continue
        r = _road(vmax, p, alpha, beta, length)
        assert abs(r.current - r.entry_current) <= TOL
        if alpha == 0.0:
            assert r.states == 1 and r.current == 0.0
        if p == 0.0 and alpha == 1.0 and beta == 0.0:  # the road fills and stands
            assert r.current == 0.0 and r.recurrent_states == 1
            assert np.all(r.density_profile == 1.0) and np.all(r.velocity_profile == 0.0)
        if p == 1.0 and alpha == 1.0:  # vmax = 1: the first car never moves
            assert r.current == 0.0 and r.density_profile.tolist() == [1.0, 0.0, 0.0, 0.0]


def _has_a_past(cells, vmax):
    """The condition the bound counts: a car of velocity v >= 1 in cell x came from x - v,
    where it had a velocity >= v - 1 that some car there can have (cell 0: 0 or vmax)."""
    fastest = [vmax]
    for x in range(1, len(cells)):
        fastest.append(max(v for v in range(1, min(x, vmax) + 1) if fastest[x - v] >= v - 1))
    return all(
        v < 0 or (v in (0, vmax) if x == 0 else v == 0 or (v <= x and fastest[x - v] >= v - 1))
        for x, v in enumerate(cells)
    )


@pytest.mark.parametrize(
    ("vmax", "p", "alpha", "beta", "length"),
    [(1, 0.25, 0.6, 0.4, 6), (2, 0.25, 0.6, 0.4, 6), (3, 0.5, 0.3, 0.7, 6), (2, 0.0, 1.0, 1.0, 5),
     (4, (0.5, 0.0, 1.0, 0.3, 0.2), 0.5, 1.0, 6)],
)  # fmt: skip
def test_the_state_bound_holds(vmax, p, alpha, beta, length):
    from nasch.exact._open_sequential import _count_sequential_states, sequential_chain

    params = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    configs = [c for c in itertools.product(range(-1, vmax + 1), repeat=length)
               if _has_a_past(c, vmax)]  # fmt: skip
    assert _count_sequential_states(params, 1e15)[0] == len(configs)
    reached = {tuple(c) for c in sequential_chain(params, 10**6)[1].tolist()}
    assert reached <= set(configs)
    if vmax == 1 and 0 < params.p < 1:
        assert len(reached) == len(configs) == 3**length


def test_a_long_road_is_refused_before_the_search(monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("the search started before its size was checked")

    monkeypatch.setattr("nasch.exact.open_road.sequential_chain", never)
    with pytest.raises(ParameterError, match=r"up to 1594323 states .* max_states=600000$"):
        _road(1, 0.25, 0.5, 0.5, 13)  # 3^13, above the default
    with pytest.raises(ParameterError, match=r"more than 10\^15 states .* max_states=1000$"):
        open_road_exact(5, 0.25, alpha=0.3, beta=0.7, length=40, update=RS, max_states=1000)
    monkeypatch.setattr("nasch._limits.machine_memory", lambda: 2**20)
    with pytest.raises(ParameterError, match="memory"):
        _road(2, 0.25, 0.5, 0.5, 6)


def test_bad_update_is_the_registrys_error():
    with pytest.raises(ParameterError, match=r"^update must be one of parallel, random-sequential"):
        open_road_exact(1, 0.25, alpha=0.5, beta=0.5, length=6, update="bogus")


def test_the_json_names_the_update_and_keeps_the_parallel_keys():
    # As the simulation's JSON and the ring's: "update" only when it is not parallel, so the
    # parallel output stays as it always was.
    par = open_road_exact(1, 0.25, alpha=0.5, beta=0.5, length=6).to_json()
    seq = _road(1, 0.25, 0.5, 0.5, 6).to_json()
    assert "update" not in par and seq["update"] == RS
    assert [k for k in seq if k != "update"] == list(par)
    assert list(seq)[:7] == ["boundary", "vmax", "p", "length", "alpha", "beta", "update"]
