"""The exact open road: the two enumerations agree, deterministic corners, the long-road limit."""

from __future__ import annotations

import numpy as np
import pytest

from nasch.exact.open_road import open_road_exact
from nasch.exact.open_vmax1 import critical_rate, open_vmax1_limit
from nasch.params import ParameterError


@pytest.mark.parametrize(
    ("p", "alpha", "beta", "length"),
    [(0.25, 0.3, 0.6, 6), (0.5, 0.9, 0.2, 5), (0.1, 0.7, 0.8, 7), (0.0, 0.4, 0.5, 6)],
)
def test_vmax1_occupations_equal_the_enumeration_with_velocities(p, alpha, beta, length):
    a = open_road_exact(1, p, alpha=alpha, beta=beta, length=length)
    b = open_road_exact(1, p, alpha=alpha, beta=beta, length=length, velocities=True)
    assert a.states == 2**length and b.states < 3**length
    assert abs(a.current - b.current) < 1e-12
    assert np.allclose(a.density_profile, b.density_profile, rtol=0, atol=1e-12)
    assert np.allclose(a.velocity_profile, b.velocity_profile, rtol=0, atol=1e-12)


def test_a_braking_law_keeps_the_velocities_and_a_constant_one_does_not():
    kw = dict(alpha=0.6, beta=0.45, length=6)
    law = open_road_exact(1, (0.6, 0.2), **kw)
    assert law.states > 2**6 and law.residual <= 1e-12  # (cell, moved or not) states
    assert abs(law.current - law.entry_current) < 1e-12
    assert law.to_json()["p"] == [0.6, 0.2]
    const = open_road_exact(1, (0.2, 0.2), **kw)
    assert const.states == 2**6 and const.to_json()["p"] == 0.2
    assert const.current == open_road_exact(1, 0.2, **kw).current
    # Slow to start: fewer cars get through than with p = 0.2 throughout.
    assert law.current < const.current - 1e-3
    with pytest.raises(ParameterError, match=r"^velocities must be True for a braking law"):
        open_road_exact(1, (0.6, 0.2), velocities=False, **kw)
    with pytest.raises(ParameterError, match=r"vmax \+ 1 = 2 numbers"):
        open_road_exact(1, (0.6, 0.2, 0.2), **kw)


@pytest.mark.parametrize(("vmax", "length"), [(1, 9), (2, 5), (3, 6)])
def test_stationary_balance(vmax, length):
    r = open_road_exact(vmax, 0.3, alpha=0.6, beta=0.45, length=length)
    assert r.residual <= 1e-12
    assert abs(r.current - r.entry_current) < 1e-12  # what enters, leaves
    assert abs(r.mean_density - r.density_profile.mean()) < 1e-15
    if vmax == 1:  # flow into cell x = current everywhere
        assert np.allclose(r.density_profile * r.velocity_profile, r.current, atol=1e-12)


def test_deterministic_corners():
    for length in (2, 5, 8):
        r = open_road_exact(1, 0.0, alpha=1.0, beta=1.0, length=length)
        assert r.current == 0.5 and np.allclose(r.density_profile, 0.5, atol=1e-15)
    empty = open_road_exact(2, 0.5, alpha=0.0, beta=0.7, length=5)
    assert empty.current == 0.0 and np.all(empty.density_profile == 0.0)
    full = open_road_exact(1, 0.5, alpha=0.6, beta=0.0, length=6)
    assert full.current == 0.0 and np.allclose(full.density_profile, 1.0, atol=1e-12)
    stuck = open_road_exact(1, 1.0, alpha=0.6, beta=0.7, length=6)  # nobody moves
    assert stuck.current == 0.0 and np.allclose(stuck.density_profile, [1, 0, 0, 0, 0, 0])


@pytest.mark.parametrize(("p", "alpha", "beta"), [(0.3, 0.6, 0.45), (0.0, 0.5, 1.0), (0.5, 1, 0)])
def test_transition_count_is_exact(p, alpha, beta):
    from nasch.exact.open_road import _count_transitions, _occupation_chain
    from nasch.road import RoadParams

    params = RoadParams(vmax=1, p=p, alpha=alpha, beta=beta, length=7)
    matrix = _occupation_chain(params, 10**6)[0]
    # Distinct decision patterns lead to distinct states, so the count is the nonzeros.
    assert _count_transitions(params) == matrix.nnz


def test_too_large_state_spaces_are_refused():
    with pytest.raises(ParameterError, match="max_transitions"):
        open_road_exact(1, 0.5, alpha=0.5, beta=0.5, length=25)
    with pytest.raises(ParameterError, match="max_states"):
        open_road_exact(3, 0.5, alpha=0.5, beta=0.5, length=9, max_states=1000)
    with pytest.raises(ParameterError, match="length"):
        open_road_exact(3, 0.5, alpha=0.5, beta=0.5, length=3)


def _currents(p, alpha, beta, lengths):
    return np.array(
        [open_road_exact(1, p, alpha=alpha, beta=beta, length=int(n)).current for n in lengths]
    )


@pytest.mark.parametrize(
    ("p", "alpha", "beta", "phase"),
    [(0.25, 0.3, 0.7, "low-density"), (0.25, 0.7, 0.3, "high-density"),
     (0.5, 0.1, 0.6, "low-density"), (0.5, 0.8, 0.1, "high-density")],
)  # fmt: skip
def test_boundary_phases_converge_exponentially_to_the_formula(p, alpha, beta, phase):
    limit = open_vmax1_limit(p, alpha, beta)
    assert limit.phase == phase
    dev = np.abs(_currents(p, alpha, beta, range(6, 15, 2)) - limit.current)
    assert np.all(np.diff(dev) < 0) and dev[-1] < 2e-5  # at length 14
    assert dev[-1] / dev[-2] < 0.6  # geometric, not a power of 1/L


@pytest.mark.parametrize(("p", "alpha", "beta"), [(0.25, 0.9, 0.9), (0.5, 0.8, 0.6)])
def test_maximal_current_is_approached_as_one_over_length(p, alpha, beta):
    limit = open_vmax1_limit(p, alpha, beta)
    assert limit.phase == "maximal-current" and limit.current == (1 - np.sqrt(p)) / 2
    lengths = np.arange(8, 15)
    j = _currents(p, alpha, beta, lengths)
    fit = np.polyfit(1.0 / lengths, j, 2)  # J(L) = J + b / L + c / L^2
    assert abs(fit[-1] - limit.current) < 3e-4


def test_phase_boundaries_are_continuous():
    for p in (0.1, 0.25, 0.5, 0.9):
        ac = critical_rate(p)
        low = open_vmax1_limit(p, ac * (1 - 1e-12), 1.0)
        assert low.phase == "low-density"
        assert abs(low.current - open_vmax1_limit(p, ac, 1.0).current) < 1e-10
        assert abs(low.bulk_density - 0.5) < 1e-5  # the density at the maximum
        a = 0.6 * ac  # the coexistence line: both sides carry the same current
        lo, hi = open_vmax1_limit(p, a, a * (1 + 1e-12)), open_vmax1_limit(p, a * (1 + 1e-12), a)
        assert (lo.phase, hi.phase) == ("low-density", "high-density")
        assert abs(lo.current - hi.current) < 1e-10
        assert abs(lo.bulk_density + hi.bulk_density - 1) < 1e-10  # particle-hole symmetry
        assert open_vmax1_limit(p, a, a).phase == "coexistence"


def test_limit_at_the_deterministic_ends():
    assert open_vmax1_limit(0.0, 1.0, 1.0).current == 0.5
    assert open_vmax1_limit(0.0, 0.5, 1.0).current == pytest.approx(1 / 3)  # alpha/(1+alpha)
    assert open_vmax1_limit(1.0, 0.5, 0.5).current == 0.0
    assert open_vmax1_limit(0.3, 0.0, 0.5).current == 0.0
    assert open_vmax1_limit(0.3, 0.5, 0.0).bulk_density == 1.0


# --- Sizes known before the search (docs/exact.md, section 4) ---------------------------------


def _has_a_past(cells, vmax):
    """The condition the bound counts, written out: every car moved at most the empty cells
    behind it (the rearmost: the cells behind it; in cell 0: at rest or just entered)."""
    behind = 0
    for x, v in enumerate(cells):
        if v < 0:
            behind += 1
            continue
        if v not in (0, vmax) if x == 0 else v > behind:
            return False
        behind = 0
    return True


@pytest.mark.parametrize(
    ("vmax", "p", "alpha", "beta", "length"),
    [(2, 0.25, 0.6, 0.4, 6), (4, 0.5, 0.3, 0.7, 6), (1, (0.6, 0.25), 0.5, 0.5, 8),
     (3, (0.5, 0.0, 1.0, 0.3), 0.5, 1.0, 7), (2, 0.0, 1.0, 0.5, 6), (2, 1.0, 0.0, 0.0, 5)],
)  # fmt: skip
def test_state_bound_counts_the_configurations_with_a_past(vmax, p, alpha, beta, length):
    """The transfer matrix's count equals the configurations of the condition, its
    transitions their outcomes; the search reaches a subset (all of them for vmax = 1)."""
    import itertools

    from nasch.exact.open_road import _cells_chain, _count_cell_states, _moves
    from nasch.road import RoadParams

    params = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    configs = [c for c in itertools.product(range(-1, vmax + 1), repeat=length)
               if _has_a_past(c, vmax)]  # fmt: skip
    outcomes = sum(sum(1 for _ in _moves(c, params)) for c in configs)
    assert _count_cell_states(params, 1e15) == (len(configs), outcomes)
    reached = {tuple(c) for c in _cells_chain(params, 10**6)[1].tolist()}
    assert reached <= set(configs)
    if vmax == 1:
        assert len(reached) == len(configs)


@pytest.fixture
def no_search(monkeypatch):
    """The breadth-first search fails the test if it starts."""

    def never(*args, **kwargs):
        raise AssertionError("the search started before its size was checked")

    monkeypatch.setattr("nasch.exact.open_road._cells_chain", never)


def test_a_long_road_is_refused_before_the_search(no_search):
    """L = 40 at vmax = 5: the refusal came after 2·10^5 states of search (5-13 s), or with
    --max-states 10^8 not at all (1.3 GB after 90 s); now it is counted first."""
    refusal = r"^state space too large: more than 10\^15 states for vmax=5, length=40 .* "
    for limit in (300_000, 10**8):
        with pytest.raises(ParameterError, match=rf"{refusal}max_states={limit}$"):
            open_road_exact(5, 0.25, alpha=0.3, beta=0.7, length=40, max_states=limit)
    with pytest.raises(ParameterError, match=r"up to 5503 states .* max_states=1000$"):
        open_road_exact(3, 0.5, alpha=0.5, beta=0.5, length=9, max_states=1000)


def test_road_memory_is_checked_before_the_search(monkeypatch, no_search):
    monkeypatch.setattr("nasch._limits.machine_memory", lambda: 2**20)
    refusal = r"^the open road of vmax=2, length=8 \(up to 1933 states\) needs about .* of "
    with pytest.raises(ParameterError, match=refusal + "memory, more than the 1 MiB"):
        open_road_exact(2, 0.25, alpha=0.5, beta=0.5, length=8)
    # The vmax = 1 occupation chain (2^12 states) too.
    with pytest.raises(ParameterError, match=r"^the open road of vmax=1, length=12 \(2\^12"):
        open_road_exact(1, 0.25, alpha=0.5, beta=0.5, length=12)


def test_a_long_search_says_so_first(monkeypatch, caplog):
    import nasch.exact.open_road as road

    search = road._cells_chain

    def announced(*args):
        assert [r.getMessage()[:24] for r in caplog.records] == ["long run: up to 1933 sta"]
        return search(*args)

    monkeypatch.setattr(road, "ROAD_TRANSITIONS_PER_SECOND", 100.0)
    monkeypatch.setattr(road, "_cells_chain", announced)
    with caplog.at_level("WARNING", logger="nasch.exact"):
        r = open_road_exact(2, 0.25, alpha=0.5, beta=0.5, length=8)
    assert r.states == 1745
    assert "length and vmax change them" in caplog.records[0].getMessage()


def test_a_deterministic_long_road_is_one_orbit_not_a_refusal():
    """Every probability 0 or 1: the bound (above 10^15 configurations) is not the state
    count, which the search finds (one orbit of the empty road)."""
    r = open_road_exact(2, 0.0, alpha=1.0, beta=1.0, length=40)
    assert r.current == 0.5 and r.states < 100


def test_the_vmax1_count_gives_up_above_its_limit():
    """The transfer matrix stops once above max_transitions, so any length is instant."""
    from nasch.exact.open_road import _count_transitions
    from nasch.road import RoadParams

    params = RoadParams(vmax=1, p=0.5, length=2**31 - 65, alpha=0.5, beta=0.5)
    assert _count_transitions(params, cap=1e6) == float("inf")
    with pytest.raises(ParameterError, match="more than 20000000 transitions for length="):
        open_road_exact(1, 0.5, alpha=0.5, beta=0.5, length=2**31 - 65)
