"""The continuation walk over densities and the small shared helpers of the theories."""

from __future__ import annotations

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
    ``reach``, and is logged as (c, guess)."""

    def __init__(self, reach: float = 1.0, cold_ok=lambda c: True) -> None:
        self.reach, self.cold_ok, self.log = reach, cold_ok, []

    def result(self, c: float, tag: str) -> TheoryResult:
        g = np.array([1.0])
        return TheoryResult(method=tag, vmax=1, p=0.5, density=c, flow=c, g=g,
                            velocity_distribution=g)  # fmt: skip

    def solve(self, c, x0):
        self.log.append((c, float(x0[0])))
        if abs(x0[0] - c) > self.reach:
            raise ConvergenceError("toy: too far", SolveReport(1.0, 0, 0.0, False))
        return self.result(c, "warm"), np.array([c])

    def cold(self, c):
        self.log.append((c, None))
        if not self.cold_ok(c):
            raise ConvergenceError("toy: no cold start", SolveReport(1.0, 0, 0.0, False))
        return self.result(c, "cold"), np.array([c])


def test_results_in_callers_order_solved_in_increasing_density():
    toy = Toy()
    out = continuation([0.5, 0.1, 0.3], toy.solve, toy.cold)
    assert [r.density for r in out] == [0.5, 0.1, 0.3]
    assert [c for c, _ in toy.log] == [0.1, 0.3, 0.5]
    assert [r.method for r in out] == ["warm", "cold", "warm"]
    assert all(r.seconds >= 0.0 for r in out)
    assert continuation(0.2, toy.solve, toy.cold).density == 0.2  # a scalar gives one result


def test_warm_start_from_previous_then_extrapolated():
    toy = Toy()
    walk = Walk(extrapolate=linear_extrapolation)
    continuation([0.1, 0.2, 0.4], toy.solve, toy.cold, walk=walk)
    # 0.2 starts from the solution at 0.1; 0.4 from the secant through 0.1 and 0.2.
    assert toy.log[1] == (0.2, 0.1) and toy.log[2] == pytest.approx((0.4, 0.4))


def test_failing_step_is_bisected():
    toy = Toy(reach=0.15)
    walk = Walk(max_depth=3)
    out = continuation([0.1, 0.5], toy.solve, toy.cold, walk=walk)
    assert out[1].density == 0.5 and out[1].method == "warm"
    assert (0.3, 0.1) in toy.log and (0.2, 0.1) in toy.log  # midpoints, then halves again
    toy = Toy(reach=0.15, cold_ok=lambda c: c == 0.1)
    with pytest.raises(ConvergenceError, match="too far"):  # 0.5: no cold start there
        continuation([0.1, 0.5], toy.solve, toy.cold, walk=Walk(max_depth=1, cold_range=(0, 0.2)))


def test_geometric_hops_and_cold_range_and_anchor():
    toy = Toy()
    walk = Walk(cold_range=(0.3, 1.0), max_ratio=1.5, geometric=True)
    continuation([0.1], toy.solve, toy.cold, walk=walk)
    cs = [c for c, _ in toy.log]
    assert cs[0] == 0.3 and cs[-1] == 0.1 and len(cs) == 4  # 0.3 -> 0.1 in three hops
    assert max(a / b for a, b in itertools.pairwise(cs)) <= 1.5 + 1e-12
    toy = Toy(cold_ok=lambda c: c == 0.5)
    out = continuation(0.9, toy.solve, toy.cold, walk=Walk(anchor=0.5))
    assert toy.log == [(0.9, None), (0.5, None), (0.9, 0.5)] and out.method == "warm"
    with pytest.raises(ConvergenceError):
        continuation(0.9, Toy(cold_ok=lambda c: False).solve, Toy(cold_ok=lambda c: False).cold)


def test_below_the_cold_range_walks_down_then_restarts_from_the_nearest_solution():
    toy = Toy()
    walk = Walk(cold_range=(0.3, 1.0), max_ratio=1.5, geometric=True)
    out = continuation([0.5, 0.1, 0.2, 0.3], toy.solve, toy.cold, walk=walk)
    assert [r.density for r in out] == [0.5, 0.1, 0.2, 0.3]
    cs = [c for c, _ in toy.log]
    # 0.2 and 0.1 downwards from the cold start at 0.3 (0.2 -> 0.1 in two hops), then 0.3
    # and 0.5 from the solution at 0.3, not back up from 0.1.
    assert cs[:2] == [0.3, 0.2] and cs[3] == 0.1 and len(cs) == 7
    assert toy.log[4] == (0.3, 0.3) and toy.log[5][1] == 0.3 and cs[-1] == 0.5
    assert toy.log[0] == (0.3, None) and [x for _, x in toy.log[1:]].count(None) == 0


def test_no_extrapolation_over_a_long_step():
    toy = Toy()
    walk = Walk(extrapolate=linear_extrapolation, max_extrapolation=0.15)
    continuation([0.1, 0.2, 0.3, 0.5], toy.solve, toy.cold, walk=walk)
    # 0.3 from the secant through 0.1 and 0.2; 0.5 (a step of 0.2) from 0.3 itself.
    assert toy.log[2] == pytest.approx((0.3, 0.3)) and toy.log[3] == (0.5, 0.3)
    toy = Toy()
    continuation(
        [0.1, 0.2, 0.3, 0.5], toy.solve, toy.cold, walk=Walk(extrapolate=linear_extrapolation)
    )
    assert toy.log[3] == pytest.approx((0.5, 0.5))  # without the limit: the secant


def test_warm_failure_without_bisection_falls_back_to_cold():
    toy = Toy(reach=0.05)
    out = continuation([0.1, 0.5], toy.solve, toy.cold, walk=Walk(max_depth=0))
    assert [r.method for r in out] == ["cold", "cold"]


def test_limits_are_closed_forms_and_no_starting_point():
    toy = Toy()
    limit = lambda c: toy.result(c, "limit") if c in (0.0, 1.0) else None  # noqa: E731
    out = continuation([1.0, 0.0, 0.4], toy.solve, toy.cold, limit=limit)
    assert [r.method for r in out] == ["limit", "limit", "cold"]
    with pytest.raises(ParameterError, match="density"):
        continuation([0.2, 1.5], toy.solve, toy.cold)
    with pytest.raises(ParameterError, match="density"):
        continuation([[0.2]], toy.solve, toy.cold)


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
