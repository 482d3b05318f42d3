"""A lane-parallel xoshiro256++ generator for the compiled kernels.

Each replica owns ``LANES`` independent xoshiro256++ streams held in a ``(4, LANES)``
``uint64`` array. :func:`fill_uint32` advances all lanes together, so the compiler turns the
lane loop into SIMD instructions (xoshiro256++ needs only additions, shifts, rotations and
xors, all of which vectorise). Every 64-bit output yields two 32-bit uniform numbers; a brake
decision with probability ``p`` is ``u < threshold`` with ``threshold = round(p * 2**32)``,
so ``p`` is realised to within ``2**-33``.

The states are seeded from a :class:`numpy.random.SeedSequence` per replica; nothing here is
global, and the stream of a replica does not depend on how many threads run.

References
----------
D. Blackman and S. Vigna, "Scrambled linear pseudorandom number generators",
ACM Trans. Math. Softw. 47, 36 (2021).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["LANES", "fill_uint32", "probability_threshold", "seed_lanes", "step_lanes"]

#: Independent xoshiro256++ streams per replica (two or four SIMD registers of uint64).
LANES = 16


def seed_lanes(seq: np.random.SeedSequence) -> np.ndarray:
    """Draw the ``(4, LANES)`` uint64 state of one replica from ``seq``.

    Parameters
    ----------
    seq : numpy.random.SeedSequence
        The replica's lane stream.

    Returns
    -------
    ndarray of uint64, shape (4, LANES)
        One xoshiro256++ state per column; a lane drawn all-zero (xoshiro's only forbidden
        state, probability 2**-256) is replaced.
    """
    state = seq.generate_state(4 * LANES, dtype=np.uint64).reshape(4, LANES)
    # xoshiro's only forbidden state is all-zero; replace such a lane (probability 2**-256).
    dead = ~state.any(axis=0)
    state[0, dead] = np.uint64(0x9E3779B97F4A7C15)
    return state


def probability_threshold(prob: float) -> int:
    """Return the threshold below which a uniform 32-bit ``u`` has probability ``prob``.

    The one converter of the engine: braking (``p``, ``p_v``), entrance and exit
    probabilities all become thresholds here. The kernels compare ``u < threshold`` with
    ``u`` widened to int64 where a threshold can be ``2**32``; the constant-law kernels treat
    ``p = 0`` and ``p = 1`` apart and draw no numbers for them.

    Parameters
    ----------
    prob : float
        A probability in [0, 1].

    Returns
    -------
    int
        ``round(prob * 2**32)`` clipped to ``[0, 2**32 - 1]`` for ``prob < 1``, and
        ``2**32`` for ``prob = 1``: 0 and 1 are exact (never, always).
    """
    if prob >= 1.0:
        return 2**32
    return int(min(max(round(prob * 2.0**32), 0), 2**32 - 1))


@jit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@jit(inline="always")
def step_lanes(state, out64, at):
    """Advance every lane once; lane ``l`` writes its output to ``out64[at + l]``.

    Parameters
    ----------
    state : ndarray of uint64, shape (4, LANES)
        The replica's generator state, advanced in place.
    out64 : ndarray of uint64
        Receives the ``LANES`` 64-bit outputs.
    at : int
        Index of lane 0's output in ``out64``.
    """
    s0 = state[0]
    s1 = state[1]
    s2 = state[2]
    s3 = state[3]
    for lane in range(LANES):
        a0 = s0[lane]
        a1 = s1[lane]
        a2 = s2[lane]
        a3 = s3[lane]
        out64[at + lane] = _rotl(a0 + a3, 23) + a0
        t = a1 << np.uint64(17)
        a2 ^= a0
        a3 ^= a1
        a1 ^= a2
        a0 ^= a3
        a2 ^= t
        a3 = _rotl(a3, 45)
        s0[lane] = a0
        s1[lane] = a1
        s2[lane] = a2
        s3[lane] = a3


@jit()
def fill_uint32(state: np.ndarray, out64: np.ndarray, words: int) -> None:
    """Write ``words`` (a multiple of ``LANES``) 64-bit outputs into ``out64``.

    ``out64.view(np.uint32)`` then holds ``2 * words`` uniform 32-bit numbers. Lane ``l``
    writes the positions ``l, l + LANES, ...``, so the result depends only on the state.

    Parameters
    ----------
    state : ndarray of uint64, shape (4, LANES)
        The replica's generator state, advanced in place (``words / LANES`` steps).
    out64 : ndarray of uint64, shape (>= words,)
        Receives the outputs.
    words : int
        Number of 64-bit outputs, a multiple of ``LANES``.
    """
    for b in range(0, words, LANES):
        step_lanes(state, out64, b)
