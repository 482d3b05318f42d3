"""Enumeration of the n-cluster transition W (Eq. master_struct), cached in memory and on disk.

A window is ``L = n + 2 vmax`` consecutive cells ``j - vmax .. j + n + vmax - 1``; its cluster
is the central ``n`` cells. One time step of R1-R4 applied to the window determines the
cluster's next state exactly: cars can enter the cluster only from the ``vmax`` cells on its
left, and every car that can reach or leave the cluster sees its whole gap (up to ``vmax``
cells) inside the window. Each car whose braking (R3) changes the cluster's next state
contributes a factor ``p`` (brakes) or ``q = 1 - p`` (does not); cars whose two outcomes give
the same cluster state are summed out. So one window has at most ``2**K`` images, ``K`` the
number of such cars, with weight ``p**k q**(K - k)``. We store the p-independent integer
arrays ``(target, window, k, K)``; :func:`transition_matrix` turns them into a sparse matrix
for one ``p``.

Cell states (digits base ``S``): ``"R2341"`` (after acceleration) 0 = empty, ``v = 1..vmax`` a
car of velocity v, ``S = vmax + 1``; ``"R1234"`` (after the move) 0 = empty, ``1 + v`` a car of
velocity ``v = 0..vmax``, ``S = vmax + 2``. Cell 0 of a string is the most significant digit,
so ``P.reshape((S,) * n)[s0, s1, ...]`` indexes cells left to right (cars move right).
"""

from __future__ import annotations

import functools
import io
import math
import os
from pathlib import Path

import numba
import numpy as np
import scipy.sparse

from .._io import atomic_write
from ..params import Braking, ParameterError
from ._law import after_acceleration_law, by_velocity

__all__ = [
    "FORMAT_VERSION",
    "MAX_CLUSTER_STATES",
    "MAX_WINDOWS",
    "cache_dir",
    "n_states",
    "state_law",
    "transition_entries",
    "transition_entries_by_state",
    "transition_matrix",
]

#: Bump when the stored arrays change meaning; part of the cache key.
FORMAT_VERSION = 1
#: Largest number of windows ``S**(n + 2 vmax)`` we enumerate (memory ~ 10 bytes per image).
MAX_WINDOWS = 10**7
#: Largest number of cluster states ``S**n`` (the unknowns of the Newton solve).
MAX_CLUSTER_STATES = 3**9


def n_states(vmax: int, ordering: str) -> int:
    """Number of cell states ``S``: ``vmax + 1`` for R2341, ``vmax + 2`` for R1234."""
    return vmax + 2 if ordering == "R1234" else vmax + 1


def check_size(n: int, vmax: int, ordering: str) -> None:
    """Reject an (n, vmax) whose window or cluster space is too large to enumerate."""
    s = n_states(vmax, ordering)
    # Logarithms first: S**(n + 2 vmax) for a huge n or vmax is a huge exact integer.
    if (n + 2 * vmax) * math.log(s) > math.log(MAX_WINDOWS) + 1.0:
        raise ParameterError(
            f"n={n} with vmax={vmax} ({ordering}) needs {s}^{n + 2 * vmax} windows, more than "
            f"the limit of {MAX_WINDOWS}; use a smaller n"
        )
    windows = s ** (n + 2 * vmax)
    if windows > MAX_WINDOWS:
        raise ParameterError(
            f"n={n} with vmax={vmax} ({ordering}) needs {s}^{n + 2 * vmax} = {windows} windows, "
            f"more than the limit of {MAX_WINDOWS}; use a smaller n"
        )
    if s**n > MAX_CLUSTER_STATES:
        raise ParameterError(
            f"n={n} with vmax={vmax} ({ordering}) has {s}^{n} = {s**n} cluster states, more "
            f"than the limit of {MAX_CLUSTER_STATES}; use a smaller n"
        )


@numba.njit(cache=True)
def _decode(w, s, length, out):
    for i in range(length - 1, -1, -1):
        out[i] = w % s
        w //= s


@numba.njit(cache=True)
def _cars(win, n, vmax, r1234, pos, move, relevant):
    """Per car that can matter: position, unbraked move (R1+R2), whether R3 matters."""
    first, last = vmax, vmax + n - 1
    count = 0
    for i in range(vmax + n):  # cars in the last vmax cells only move away
        if win[i] == 0:
            continue
        v1 = min(win[i], vmax)  # R1 (in R2341 the state is already accelerated)
        d = 0
        for j in range(1, v1 + 1):  # R2: gap ahead, needed up to v1 cells
            if win[i + j] != 0:
                break
            d += 1
        a, b = i + d, i + d - 1  # landing cell without / with braking
        in_a = first <= a <= last
        in_b = d > 0 and first <= b <= last
        if i < first and not in_a and not in_b:
            continue  # a car left of the cluster that cannot reach it
        pos[count] = i
        move[count] = d
        relevant[count] = d > 0 and (in_a or in_b)
        count += 1
    return count


@numba.njit(cache=True)
def _scratch(n, vmax):
    """Work arrays of one window: its cells and, per car, position, move, relevance."""
    length = n + 2 * vmax
    return (
        np.empty(length, np.int64),
        np.empty(length, np.int64),
        np.empty(length, np.int64),
        np.empty(length, np.bool_),
    )


@numba.njit(cache=True)
def _window(w, n, vmax, r1234, s, win, pos, move, rel):
    """Decode window ``w`` into ``win`` and list its cars: (number of cars, number whose
    braking matters)."""
    _decode(w, s, win.size, win)
    m = _cars(win, n, vmax, r1234, pos, move, rel)
    k = 0
    for c in range(m):
        k += rel[c]
    return m, k


@numba.njit(cache=True)
def _count(n, vmax, r1234, s):
    total = s ** (n + 2 * vmax)
    win, pos, move, rel = _scratch(n, vmax)
    sizes = np.empty(total, np.int64)
    for w in range(total):
        k = _window(w, n, vmax, r1234, s, win, pos, move, rel)[1]
        sizes[w] = 1 << k
    return sizes


@numba.njit(cache=True)
def _fill(n, vmax, r1234, s, offsets, target, window, braked, random):
    total = s ** (n + 2 * vmax)
    win, pos, move, rel = _scratch(n, vmax)
    cluster = np.empty(n, np.int64)
    for w in range(total):
        m, k_rel = _window(w, n, vmax, r1234, s, win, pos, move, rel)
        out = offsets[w]
        for combo in range(1 << k_rel):
            cluster[:] = 0
            nbrake = 0
            b = 0
            for c in range(m):
                mv = move[c]
                if rel[c]:
                    bit = (combo >> b) & 1
                    b += 1
                    mv -= bit
                    nbrake += bit
                x = pos[c] + mv - vmax
                if 0 <= x < n:
                    # R1 of the next step is part of the R2341 state; R1234 stores the move.
                    cluster[x] = mv + 1 if r1234 else min(mv + 1, vmax)
            t = 0
            for i in range(n):
                t = t * s + cluster[i]
            target[out] = t
            window[out] = w
            braked[out] = nbrake
            random[out] = k_rel
            out += 1


@numba.njit(cache=True)
def _fill_by_state(n, vmax, r1234, s, offsets, braked, random):
    """Per image (in :func:`_fill`'s order) and cell state ``sigma``: how many cars in state
    ``sigma`` brake (``braked[e, sigma]``) and how many have a braking that matters
    (``random[e, sigma]``)."""
    total = s ** (n + 2 * vmax)
    win, pos, move, rel = _scratch(n, vmax)
    for w in range(total):
        m, k_rel = _window(w, n, vmax, r1234, s, win, pos, move, rel)
        out = offsets[w]
        for combo in range(1 << k_rel):
            b = 0
            for c in range(m):
                if rel[c]:
                    state = win[pos[c]]
                    braked[out, state] += (combo >> b) & 1
                    random[out, state] += 1
                    b += 1
            out += 1


def cache_dir() -> Path:
    """``$NASCH_CACHE_DIR`` if set, else ``~/.cache/nasch``."""
    env = os.environ.get("NASCH_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "nasch"


def _enumerate(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    s = n_states(vmax, ordering)
    r1234 = ordering == "R1234"
    sizes = _count(n, vmax, r1234, s)
    offsets = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    total = int(sizes.sum())
    target = np.empty(total, np.int32)
    window = np.empty(total, np.int32)
    braked = np.empty(total, np.int8)
    random = np.empty(total, np.int8)
    _fill(n, vmax, r1234, s, offsets, target, window, braked, random)
    return {"target": target, "window": window, "braked": braked, "random": random}


def _load_or_build(path: Path, keys: tuple[str, ...], build) -> dict[str, np.ndarray]:
    """The arrays ``keys`` from the ``.npz`` at ``path``, else ``build()`` stored there."""
    if path.exists():
        try:
            with np.load(path) as data:
                return {key: data[key] for key in keys}
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache file is rebuilt below
    entries = build()
    try:
        # Atomic: readers never see a half-written cache, and concurrent writers just
        # replace each other's equal result.
        buffer = io.BytesIO()
        np.savez(buffer, **entries)
        atomic_write(path, buffer.getvalue())
    except OSError:
        pass  # an unwritable cache costs time, not correctness
    return entries


@functools.lru_cache(maxsize=8)
def transition_entries(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    """The p-independent images of every window, from the disk cache or enumerated.

    Returns
    -------
    dict of ndarray, each shape (E,)
        ``target`` (cluster index), ``window`` (window index), ``braked`` (k) and ``random``
        (K): the image has weight ``p**k (1 - p)**(K - k)``.
    """
    check_size(n, vmax, ordering)
    path = cache_dir() / f"cluster-W-v{FORMAT_VERSION}-{ordering}-vmax{vmax}-n{n}.npz"
    keys = ("target", "window", "braked", "random")
    return _load_or_build(path, keys, lambda: _enumerate(n, vmax, ordering))


@functools.lru_cache(maxsize=4)
def transition_entries_by_state(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    """The braking counts of :func:`transition_entries` split by the braking car's state.

    Only a velocity-dependent law needs them (its weight is a product over states), so
    they live in a cache file of their own and NaSch never builds them.

    Returns
    -------
    dict of ndarray, each shape (E, S), int8
        ``braked[e, sigma]`` and ``random[e, sigma]``: image ``e`` has weight
        ``prod_sigma p_sigma**braked (1 - p_sigma)**(random - braked)``; column 0 (empty
        cells) is zero.
    """
    check_size(n, vmax, ordering)
    path = cache_dir() / f"cluster-Wstate-v{FORMAT_VERSION}-{ordering}-vmax{vmax}-n{n}.npz"

    def build() -> dict[str, np.ndarray]:
        s = n_states(vmax, ordering)
        sizes = _count(n, vmax, ordering == "R1234", s)
        offsets = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        total = int(sizes.sum())
        braked = np.zeros((total, s), np.int8)
        random = np.zeros((total, s), np.int8)
        _fill_by_state(n, vmax, ordering == "R1234", s, offsets, braked, random)
        return {"braked": braked, "random": random}

    return _load_or_build(path, ("braked", "random"), build)


def state_law(p: Braking, vmax: int, ordering: str, what: str) -> np.ndarray:
    """Braking probability by cell state (entry 0, the empty cell, unused).

    R1234 states are ``1 + v``; R2341 states are ``tau`` and need ``p_(vmax-1) = p_vmax``
    (:func:`nasch.theory._law.after_acceleration_law`, which raises otherwise).
    """
    if ordering == "R1234":
        return np.concatenate(([0.0], by_velocity(p, vmax)))
    return after_acceleration_law(p, vmax, what)


def transition_matrix(n: int, vmax: int, ordering: str, p: Braking) -> scipy.sparse.csr_matrix:
    """``W(window -> cluster)`` at braking probability ``p``: shape ``(S**n, S**(n+2 vmax))``.

    ``p`` is a number or a braking law ``p_v`` (a tuple, ``v = 0..vmax``): a car brakes
    with the probability of its state's velocity before R1 (:func:`state_law`).

    Every column sums to 1 (each window has exactly one future cluster state per outcome of
    the random braking). Explicit zeros (``p`` = 0 or 1) are removed.
    """
    e = transition_entries(n, vmax, ordering)
    if isinstance(p, tuple):
        law = state_law(p, vmax, ordering, "the n-cluster approximation")
        by = transition_entries_by_state(n, vmax, ordering)
        data = np.ones(e["target"].size)
        for state in range(1, law.size):
            k = by["braked"][:, state].astype(np.int64)
            big_k = by["random"][:, state].astype(np.int64)
            data *= np.power(law[state], k) * np.power(1.0 - law[state], big_k - k)
    else:
        k = e["braked"].astype(np.int64)
        big_k = e["random"].astype(np.int64)
        # 0.0**0 == 1 keeps p = 0 and p = 1 exact.
        data = np.power(p, k) * np.power(1.0 - p, big_k - k)
    s = n_states(vmax, ordering)
    shape = (s**n, s ** (n + 2 * vmax))
    w = scipy.sparse.csr_matrix((data, (e["target"], e["window"])), shape=shape)
    w.sum_duplicates()
    w.eliminate_zeros()
    return w
