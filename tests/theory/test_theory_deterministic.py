"""Deterministic limits against a literal R1-R4 iteration (no randomness at p = 0 and 1)."""

import numpy as np
import pytest

from nasch import ParameterError
from nasch.theory import deterministic_flow, p1_stationary_flow


def _step(pos, vel, length, vmax, p):
    """Literal R1-R4 with the braking decision fixed by p in {0, 1}."""
    n = len(pos)
    new = []
    for i in range(n):
        d = (pos[(i + 1) % n] - pos[i] - 1) % length if n > 1 else length - 1
        v = min(vel[i] + 1, vmax, d)
        new.append(max(v - 1, 0) if p == 1 else v)
    moved = sorted(((pos[i] + new[i]) % length, new[i]) for i in range(n))
    return [x for x, _ in moved], [v for _, v in moved], sum(new)


def _flow(pos, vel, length, vmax, p, warmup=400, steps=200):
    for _ in range(warmup):
        pos, vel, _ = _step(pos, vel, length, vmax, p)
    moved = 0
    for _ in range(steps):
        pos, vel, m = _step(pos, vel, length, vmax, p)
        moved += m
    return moved / (steps * length)


@pytest.mark.parametrize("vmax", [1, 2, 3, 5])
@pytest.mark.parametrize("cars", [3, 6, 10, 14, 20, 27])
def test_p0_homogeneous_start_reaches_min_vmax_c_one_minus_c(vmax, cars):
    length = 30
    pos = [round(k * length / cars) for k in range(cars)]
    flow = _flow(pos, [0] * cars, length, vmax, 0)
    c = cars / length
    assert abs(flow - deterministic_flow(vmax, 0, c)) < 1e-12


@pytest.mark.parametrize("vmax", [2, 3, 4])
def test_p1_metastable_states_and_their_breakdown(vmax):
    length = 60
    for u in range(1, vmax):
        for cars in (5, 60 // (u + 2)):
            pos = [k * (length // cars) for k in range(cars)]
            c = cars / length
            flow = _flow(pos, [u] * cars, length, vmax, 1, warmup=50, steps=50)
            assert abs(flow - u * c) < 1e-12  # stationary, every car at u
            assert p1_stationary_flow(vmax, c, velocity=u) == pytest.approx(u * c, abs=1e-15)
            # Stop one car: every car stops in the end.
            stopped = _flow(pos, [0] + [u] * (cars - 1), length, vmax, 1, warmup=2000, steps=10)
            assert stopped == 0.0
    # Above c = 1/(u + 2) the state with all cars at u does not exist.
    assert np.isnan(p1_stationary_flow(vmax, 1 / 3 + 0.01, velocity=1))
    assert p1_stationary_flow(vmax, 0.5) == 0.0


def test_p1_largest_flow_and_paper_example():
    assert p1_stationary_flow(2, 1 / 3) == pytest.approx(1 / 3, abs=1e-15)  # ..1..1..1..
    assert p1_stationary_flow(1, 0.2) == 0.0  # no moving state for vmax = 1
    c = np.array([0.1, 0.2, 0.25, 0.3, 0.5])
    assert np.allclose(p1_stationary_flow(5, c), [0.4, 0.6, 0.5, 0.3, 0.0], atol=1e-15)
    assert np.all(deterministic_flow(5, 1, c) == 0.0)
    assert np.allclose(deterministic_flow(5, 1, c, start="metastable"), p1_stationary_flow(5, c))
    assert np.allclose(deterministic_flow(2, 0, c), np.minimum(2 * c, 1 - c))


def test_errors():
    with pytest.raises(ParameterError, match="p must be 0 or 1"):
        deterministic_flow(2, 0.5, 0.2)
    with pytest.raises(ParameterError, match="start"):
        deterministic_flow(2, 1, 0.2, start="x")
    with pytest.raises(ParameterError, match="velocity"):
        p1_stationary_flow(2, 0.2, velocity=2)
    with pytest.raises(ParameterError, match="velocity"):
        p1_stationary_flow(1, 0.2, velocity=1)
    with pytest.raises(ParameterError, match="density"):
        deterministic_flow(2, 0, 1.5)
