"""The continuation walk over densities and the small shared helpers of the theories.

The walk's promise: a density's result depends on that density alone, not on the other
densities of the call (:mod:`nasch.theory._densities`).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from nasch._ordering import after_acceleration
from nasch.params import ParameterError
from nasch.theory import TheoryResult
from nasch.theory._densities import (
    Walk,
    continuation,
    geometric_extrapolation,
    linear_extrapolation,
)
from nasch.theory._markov import TAIL, geometric_tail, stationary_vector
from nasch.theory._solve import ConvergenceError, SolveReport


class Toy:
    """A method whose solution at c is x = [c]; a solve fails from a guess farther than
    ``reach``, and is logged as (c, guess). Its flow carries the guess at 1e-12, as a real
    solve carries its start in the last digits."""

    def __init__(self, reach: float = 1.0, cold_ok=lambda c: True) -> None:
        self.reach, self.cold_ok, self.log = reach, cold_ok, []

    def result(self, c: float, tag: str, guess: float = 0.0) -> TheoryResult:
        g = np.array([1.0])
        return TheoryResult(method=tag, vmax=1, p=0.5, density=c, flow=c + 1e-12 * guess, g=g,
                            velocity_distribution=g)  # fmt: skip

    def solve(self, c, x0):
        self.log.append((c, float(x0[0])))
        if abs(x0[0] - c) > self.reach:
            raise ConvergenceError("toy: too far", SolveReport(1.0, 0, 0.0, False))
        return self.result(c, "warm", float(x0[0])), np.array([c])

    def cold(self, c):
        self.log.append((c, None))
        if not self.cold_ok(c):
            raise ConvergenceError("toy: no cold start", SolveReport(1.0, 0, 0.0, False))
        return self.result(c, "cold"), np.array([c])


def _rung(walk: Walk, k: int) -> float:
    t = np.log(walk.start / (1 - walk.start)) + k * walk.rung_step
    return float(1 / (1 + np.exp(-t)))


def test_results_in_callers_order_each_the_one_of_its_density_alone():
    toy = Toy()
    out = continuation([0.5, 0.1, 0.3], toy.solve, toy.cold)
    assert [r.density for r in out] == [0.5, 0.1, 0.3]
    assert [r.method for r in out] == ["cold", "warm", "warm"]  # cold at the start, 1/2
    assert all(r.seconds >= 0.0 for r in out)
    for r in out:  # bit for bit, alone or in any list
        alone = continuation(r.density, Toy().solve, Toy().cold)
        assert (alone.flow, alone.method) == (r.flow, r.method)
    assert continuation(0.2, toy.solve, toy.cold).density == 0.2  # a scalar gives one result


def test_no_density_seeds_another_one():
    values = [0.12, 0.13, 0.31, 0.62, 0.9]
    toy = Toy()
    continuation(values, toy.solve, toy.cold)
    assert not any(x in values for _, x in toy.log if x is not None)  # only rungs seed
    subsets = [values, values[::2], values[1::2], values[::-1], [values[3], 0.55]]
    flows = {}
    for subset in subsets:
        for r in continuation(subset, Toy().solve, Toy().cold):
            assert flows.setdefault(r.density, r.flow) == r.flow


def test_rungs_are_a_logit_ladder_walked_out_from_the_start():
    toy = Toy()
    walk = Walk(start=0.5, rung_step=0.2)
    continuation([0.6], toy.solve, toy.cold, walk=walk)
    cs = [c for c, _ in toy.log]
    # Cold at 1/2, rung 1 from it, rung 2 (the next one out, for the interpolation: none
    # here), then 0.6 from rung 1.
    assert cs[0] == 0.5 and toy.log[0][1] is None
    assert cs[1] == pytest.approx(_rung(walk, 1)) and toy.log[1][1] == 0.5
    assert cs[-1] == 0.6 and toy.log[-1][1] == pytest.approx(_rung(walk, 2))
    assert _rung(walk, 2) < 0.6 < _rung(walk, 3)
    toy = Toy()
    continuation([0.02], toy.solve, toy.cold, walk=walk)
    down = [c for c, _ in toy.log[1:-1]]
    assert down == sorted(down, reverse=True) and down[-1] > 0.02  # rung by rung, down
    ratios = [(a / (1 - a)) / (b / (1 - b)) for a, b in itertools.pairwise(down)]
    np.testing.assert_allclose(ratios, np.exp(0.2))


def test_a_density_between_rungs_is_interpolated_else_extrapolated():
    walk = Walk(interpolate=linear_extrapolation)
    toy = Toy()
    continuation([0.57], toy.solve, toy.cold, walk=walk)
    low, high = _rung(walk, 1), _rung(walk, 2)
    assert low < 0.57 < high
    assert toy.log[-1] == pytest.approx((0.57, 0.57))  # the exact toy interpolates exactly
    assert [c for c, _ in toy.log].count(pytest.approx(high)) == 1
    toy = Toy()
    walk = Walk(extrapolate=linear_extrapolation)
    continuation([0.57], toy.solve, toy.cold, walk=walk)
    # No interpolation: 0.57 from the secant through rungs 0 and 1 (then rung 1 itself).
    assert toy.log[-1] == pytest.approx((0.57, 0.57))
    assert len(toy.log) == 3


def test_no_extrapolation_over_a_long_step():
    toy = Toy()
    walk = Walk(rung_step=1.0, extrapolate=linear_extrapolation, max_extrapolation=0.1)
    continuation([0.95], toy.solve, toy.cold, walk=walk)
    # Rung 2 (0.88) is more than 0.1 from rung 1 (0.73): from rung 1 itself. Rung 1 is
    # 0.23 from the start: from it, with no extrapolation either (one solution before it).
    assert toy.log[2] == pytest.approx((_rung(walk, 2), _rung(walk, 1)))


def test_failing_step_is_bisected():
    toy = Toy(reach=0.01)
    walk = Walk(max_depth=4)
    out = continuation(0.52, toy.solve, toy.cold, walk=walk)
    assert out.density == 0.52 and out.method == "warm"
    assert (0.51, 0.5) in [(round(c, 12), x) for c, x in toy.log]  # the midpoint first
    toy = Toy(reach=0.01, cold_ok=lambda c: c == 0.5)
    with pytest.raises(ConvergenceError, match="too far"):  # 0.52: no cold start there
        continuation([0.52], toy.solve, toy.cold, walk=Walk(max_depth=1, cold_range=(0, 0.5)))


def test_warm_failure_without_bisection_falls_back_to_cold():
    toy = Toy(reach=0.01)
    out = continuation([0.1, 0.9], toy.solve, toy.cold, walk=Walk(max_depth=0))
    assert [r.method for r in out] == ["cold", "cold"]


def test_cold_range_and_anchor():
    toy = Toy()
    walk = Walk(start=0.3, cold_range=(0.3, 1.0), rung_step=np.log(1.5), geometric=True)
    continuation([0.1], toy.solve, toy.cold, walk=walk)
    assert toy.log[0] == (0.3, None) and [x for _, x in toy.log[1:]].count(None) == 0
    toy = Toy(reach=0.0, cold_ok=lambda c: c >= 0.3)
    with pytest.raises(ConvergenceError, match="too far"):  # below the cold range: no cold
        continuation([0.1], toy.solve, toy.cold, walk=dataclasses.replace(walk, max_depth=0))
    toy = Toy(cold_ok=lambda c: c == 0.9)
    out = continuation(0.6, toy.solve, toy.cold, walk=Walk(anchor=0.9))
    assert toy.log[:3] == [(0.5, None), (0.9, None), (0.5, 0.9)] and out.method == "warm"
    with pytest.raises(ConvergenceError):
        continuation(0.9, Toy(cold_ok=lambda c: False).solve, Toy(cold_ok=lambda c: False).cold)


def test_a_rung_that_cannot_be_reached_is_remembered_and_raised_for_each_density():
    toy = Toy(reach=0.01, cold_ok=lambda c: c >= 0.3)
    walk = Walk(start=0.3, cold_range=(0.3, 1.0), max_depth=0)
    results = []
    for c in (0.1, 0.05):
        with pytest.raises(ConvergenceError, match="too far") as info:
            continuation(c, toy.solve, toy.cold, walk=walk, key="toy")
        results.append(info.value)
    assert [c for c, _ in toy.log].count(_rung(walk, -1)) == 1  # tried once, then known
    assert results[0] is not results[1]  # a new error each time, not one growing traceback


def test_a_key_keeps_the_rungs_for_the_next_call_and_only_their_solutions():
    from nasch.theory import _densities

    toy = Toy()
    first = continuation(0.9, toy.solve, toy.cold, key=("toy", 1))
    solves = len(toy.log)
    again = continuation(0.9, toy.solve, toy.cold, key=("toy", 1))
    assert len(toy.log) == solves + 1 and again.flow == first.flow  # only 0.9 itself
    kept = _densities._kept_rungs((("toy", 1), Walk()))
    assert all(isinstance(x, np.ndarray) and not x.flags.writeable for x in kept.values())
    continuation(0.9, toy.solve, toy.cold, key=("toy", 2))  # another key: its own rungs
    assert len(toy.log) == 2 * solves + 1


def test_lazy_results_are_made_only_for_the_densities_asked():
    made = []

    def solve(c, x0):
        return (lambda: made.append(c) or Toy().result(c, "warm")), np.array([c])

    out = continuation(0.8, solve, lambda c: solve(c, None))
    assert made == [0.8] and out.density == 0.8


def test_limits_are_closed_forms_and_no_starting_point():
    toy = Toy()
    limit = lambda c: toy.result(c, "limit") if c in (0.0, 1.0) else None  # noqa: E731
    out = continuation([1.0, 0.0, 0.4], toy.solve, toy.cold, limit=limit)
    assert [r.method for r in out] == ["limit", "limit", "warm"]
    with pytest.raises(ParameterError, match="density"):
        continuation([0.2, 1.5], toy.solve, toy.cold)
    with pytest.raises(ParameterError, match="density"):
        continuation([[0.2]], toy.solve, toy.cold)


@pytest.mark.parametrize(
    ("method", "vmax", "p", "options"),
    [
        ("cluster", 2, 0.95, {"n": 3}),
        ("comf", 2, 0.25, {}),
        ("pmf", 2, 0.1, {}),
        ("comf", 2, (0.5, 0.1, 0.1), {}),  # VDR: congested and free-flow branches
    ],
    ids=["cluster", "comf", "pmf", "comf-vdr"],
)
def test_a_theory_gives_each_density_the_same_bits_alone_or_in_a_list(method, vmax, p, options):
    from nasch.theory import _densities, get_method

    dens = [0.04, 0.08, 0.13, 0.2, 0.47, 0.5, 0.81]
    solve = get_method(method)
    curve = solve(vmax, p, dens, **options)
    _densities._kept_rungs.cache_clear()  # as in a new process
    half = solve(vmax, p, dens[1::2], **options)
    for r in half + [solve(vmax, p, c, **options) for c in dens[::3]]:
        (same,) = [x for x in curve if x.density == r.density]
        assert (r.flow, r.iterations, r.residual) == (same.flow, same.iterations, same.residual)
        np.testing.assert_array_equal(r.g, same.g)


def test_geometric_extrapolation_stays_positive():
    x0, x1 = np.array([1e-3, 0.0, 0.5]), np.array([1e-4, 0.2, 0.5])
    guess = geometric_extrapolation(0.3, 0.1, x0, 0.2, x1)
    np.testing.assert_allclose(guess, [1e-5, 0.2, 0.5])
    assert np.all(linear_extrapolation(0.3, 0.1, x0, 0.2, x1)[:1] < 0)  # what it avoids


def test_geometric_tail_rule():
    for ratio in (0.5, 0.9, 1e-3, 0.999):
        tail = geometric_tail(2.0, ratio)
        powers = tail / 2.0
        assert powers[-1] <= TAIL < powers[-2]  # the first power at or below the cut is last
        np.testing.assert_allclose(tail, 2.0 * ratio ** np.arange(tail.size), rtol=1e-12)
    assert geometric_tail(0.3, 0.0).tolist() == [0.3]
    assert geometric_tail(0.3, 1.0) is None and geometric_tail(0.3, 1.0 - 1e-9) is None


def test_stationary_vector():
    trans = np.array([[0.9, 0.1, 0.0], [0.2, 0.5, 0.3], [0.0, 0.5, 0.5]])
    pi = stationary_vector(trans)
    np.testing.assert_allclose(pi @ trans, pi, atol=1e-15)
    assert abs(pi.sum() - 1.0) < 1e-15
    with pytest.raises(np.linalg.LinAlgError):
        stationary_vector(np.eye(3))  # three closed classes


def test_after_acceleration():
    dist = np.array([0.1, 0.2, 0.3, 0.4])
    assert after_acceleration(dist).tolist() == pytest.approx([0.0, 0.1, 0.2, 0.7])
    counts = np.arange(8).reshape(2, 4)
    np.testing.assert_array_equal(
        after_acceleration(counts.T, axis=0), after_acceleration(counts).T
    )
    assert after_acceleration(np.array([3, 4])).tolist() == [0, 7]  # vmax = 1
