"""Helpers of the kernel tests: a ring's random start and its cells, the numbers the kernels
draw, the parallel kernels stepped against the literal reference (:mod:`reference`), and the
Hypothesis strategies and checks of one update's invariants.

Like :mod:`reference`, imported by name (``from kernel_helpers import ...``): this directory
is on ``sys.path`` (``tests/conftest.py``).
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from nasch.engine.rng import LANES, fill_uint32, probability_threshold, seed_lanes
from nasch.engine.update import (
    BLOCK,
    MODE_ALWAYS,
    MODE_RANDOM,
    PARALLEL_BY_VELOCITY,
    advance,
    advance_by_velocity,
    brake_mode,
    make_rule,
    random_buffer_words,
)
from nasch.params import Params
from reference import (
    assert_valid_configuration,
    reference_step,
    reference_step_by_velocity,
    ring_gaps,
)

#: Strategies of the one-update invariants: ring lengths, the share of the cells that hold a
#: car (``cars = round(fill * length)``), maximal velocities, braking probabilities (both
#: ends and between; also the values of a braking law p_v) and generator seeds.
LENGTHS = st.integers(1, 40)
FILLS = st.floats(0, 1)
VMAXES = st.integers(1, 6)
BRAKE_PROBABILITIES = [0.0, 0.1, 0.5, 0.9, 1.0]
SEEDS = st.integers(0, 2**32 - 1)


def random_start(
    length: int, cars: int, vmax: int, seed: int, *, roll: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Positions (one car per cell, increasing) and velocities (uniform on 0..vmax) of
    ``cars`` cars on a ring of ``length`` cells, drawn from ``default_rng(seed)``; with
    ``roll`` the labels start anywhere on the ring (car 0 need not be the leftmost one)."""
    rng = np.random.default_rng(seed)
    pos = np.sort(rng.choice(length, size=cars, replace=False)).astype(np.int32)
    if roll:
        pos = np.roll(pos, int(rng.integers(0, max(cars, 1)))).astype(np.int32)
    vel = rng.integers(0, vmax + 1, size=cars).astype(np.int32)
    return pos, vel


def cells_of(pos: np.ndarray, values: np.ndarray, length: int) -> np.ndarray:
    """The cells of a road of ``length``: ``values[i]`` (a velocity, a label) in the cell
    ``pos[i]`` of car ``i``, -1 in every empty cell."""
    cells = np.full(length, -1, dtype=np.int64)
    cells[pos] = values
    return cells


def block_numbers(state: np.ndarray, count: int) -> np.ndarray:
    """``count`` 32-bit numbers as the kernels draw them: one generator step (BLOCK =
    2 * LANES numbers) per BLOCK of them, the last block partly used, none for ``count = 0``
    (per car of a step, or the entrance's and the exit's of an open road); drawn with the
    buffered :func:`fill_uint32`, not the kernels' own loops."""
    chunks = []
    for a in range(0, count, BLOCK):
        buf = np.empty(LANES, dtype=np.uint64)
        fill_uint32(state, buf, LANES)
        chunks.append(buf.view(np.uint32)[: min(BLOCK, count - a)])
    return np.concatenate(chunks) if chunks else np.zeros(0, dtype=np.uint32)


class BlockStream:
    """The numbers of one random-sequential step, from a shadow generator: fresh blocks of
    BLOCK, read in order (the kernels start a fresh block every step)."""

    def __init__(self, state):
        self.state, self.buf, self.k = state, np.empty(LANES, dtype=np.uint64), BLOCK

    def __call__(self) -> int:
        if self.k == BLOCK:
            fill_uint32(self.state, self.buf, LANES)
            self.k = 0
        self.k += 1
        return int(self.buf.view(np.uint32)[self.k - 1])


def run_parallel_both(length, cars, vmax, p, steps, seed):
    """The parallel kernel and the literal reference from one :func:`random_start`, step by
    step, under the same numbers; yields ``(old_pos, old_vel, pos, vel)`` of every step.

    A number ``p`` runs NaSch's :func:`advance`; a sequence, a braking law p_v that is not
    constant (a constant one is NaSch's), :func:`advance_by_velocity`. Every step must give
    the reference's cells and velocities, crossings and moved cells; the generator must have
    drawn the shadow generator's numbers: for a law after every step, for NaSch at the end
    (no number at all for p = 0 and p = 1).
    """
    law = np.ndim(p) > 0
    pos, vel = random_start(length, cars, vmax, seed)
    state = seed_lanes(np.random.SeedSequence(seed))
    shadow, start = state.copy(), state.copy()
    rbuf = np.empty(random_buffer_words(), dtype=np.uint64)
    if law:
        rule = make_rule(Params(vmax=vmax, p=list(p), length=length, cars=cars))
        assert rule.scheme == PARALLEL_BY_VELOCITY and rule.mode == MODE_RANDOM
        mode = rule.mode
    else:
        mode = brake_mode(p)
        thr = probability_threshold(p) if mode == MODE_RANDOM else 0
    cells = cells_of(pos, vel, length)
    for _ in range(steps):
        order = np.argsort(pos, kind="stable")  # the reference numbers cars by cell
        old_pos, old_vel = pos.copy(), vel.copy()
        dst = np.empty_like(pos)
        if law:
            numbers = block_numbers(shadow, cars)
            crossed, moved = advance_by_velocity(
                pos, dst, vel, length, rule.vmax, rule.thresholds, state, rbuf
            )
            cells, want = reference_step_by_velocity(cells, vmax, numbers[order], rule.thresholds)
        else:
            if mode == MODE_RANDOM:
                brake_by_car = block_numbers(shadow, cars) < thr
            else:
                brake_by_car = np.full(cars, mode == MODE_ALWAYS)
            crossed, moved = advance(pos, dst, vel, length, vmax, mode, thr, state, rbuf)
            cells, want = reference_step(cells, vmax, brake_by_car[order])
        pos = dst
        assert np.array_equal(cells_of(pos, vel, length), cells)
        assert np.array_equal(vel[order], want)
        assert crossed == int(np.sum(old_pos + vel >= length))
        assert moved == int(vel.sum())
        if law:
            assert np.array_equal(state, shadow)  # one generator step per block, as for NaSch
        yield old_pos, old_vel, pos, vel
    # The same numbers drawn as by the shadow generator; none at all for p = 0 and p = 1.
    assert np.array_equal(state, shadow if mode == MODE_RANDOM else start)


def assert_parallel_invariants(old_pos, pos, vel, cars, vmax, length, *, check_order=True):
    """The invariants of one parallel update from ``old_pos`` to ``pos``: those of
    :func:`~reference.assert_valid_configuration`, no car farther than its headway before
    the step and, with ``check_order``, no overtaking (the cars' cyclic order unchanged)."""
    assert_valid_configuration(pos, vel, cars, vmax)
    if cars:
        assert np.all(vel <= ring_gaps(old_pos, length))  # never farther than the headway
        if check_order:
            before = np.argsort(old_pos, kind="stable")
            after = np.argsort(pos, kind="stable")
            k = int(np.flatnonzero(after == before[0])[0])
            assert np.array_equal(np.roll(after, -k), before)
