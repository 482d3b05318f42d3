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
import math
import os
from pathlib import Path

import numba
import numpy as np
import scipy.sparse

from .._compiling import compile_notice
from .._limits import int_dtype
from ..params import Braking, ParameterError
from ._law import after_acceleration_law, by_velocity
from ._window_cache import load_or_build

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

#: Bump when the stored arrays change meaning; part of the cache key and of the file name.
#: 2: every file records its key and a SHA-256 of its content (:mod:`._window_cache`);
#: files of version 1 are not read (their tables are enumerated once more).
FORMAT_VERSION = 2
#: Largest number of windows ``S**(n + 2 vmax)`` we enumerate (memory ~ 10 bytes per image).
MAX_WINDOWS = 10**7
#: Largest number of cluster states ``S**n`` (the unknowns of the Newton solve).
MAX_CLUSTER_STATES = 3**9


def n_states(vmax: int, ordering: str) -> int:
    """Return the number of cell states ``S``: ``vmax + 1`` for R2341, ``vmax + 2`` for R1234.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.

    Returns
    -------
    int
        ``S``, the empty cell included.
    """
    return vmax + 2 if ordering == "R1234" else vmax + 1


def check_size(n: int, vmax: int, ordering: str) -> None:
    """Reject an (n, vmax) whose window or cluster space is too large to enumerate.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.

    Raises
    ------
    ParameterError
        If ``S**(n + 2 vmax)`` exceeds :data:`MAX_WINDOWS` or ``S**n`` exceeds
        :data:`MAX_CLUSTER_STATES`; the message gives the size and the limit.
    """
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
    """List each car that can matter: position, unbraked move (R1+R2), whether R3 matters."""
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
    """Return the work arrays of one window: its cells and, per car, position, move, relevance."""
    length = n + 2 * vmax
    return (
        np.empty(length, np.int64),
        np.empty(length, np.int64),
        np.empty(length, np.int64),
        np.empty(length, np.bool_),
    )


@numba.njit(cache=True)
def _window(w, n, vmax, r1234, s, win, pos, move, rel):
    """Decode window ``w`` into ``win`` and list its cars.

    Returns (number of cars, number whose braking matters).
    """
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
    """Count, per image and cell state ``sigma``, the cars that brake and those that may.

    Per image (in :func:`_fill`'s order) and cell state ``sigma``: how many cars in state
    ``sigma`` brake (``braked[e, sigma]``) and how many have a braking that matters
    (``random[e, sigma]``).
    """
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
    """Return the directory of the disk cache of window tables.

    Returns
    -------
    pathlib.Path
        ``$NASCH_CACHE_DIR`` if set, else ``~/.cache/nasch``.
    """
    env = os.environ.get("NASCH_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "nasch"


#: What the window enumeration compiles on a first run, and its CPU seconds.
_KERNELS = ("the n-cluster window kernels", 5.0)


def _enumerate(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    with compile_notice(*_KERNELS):
        return _enumerate_windows(n, vmax, ordering)


def entry_types(n: int, vmax: int, ordering: str) -> tuple[np.dtype, np.dtype, np.dtype]:
    """Return the integer types of the stored images' cluster index, window index, braking counts.

    Each holds its largest value, ``S**n - 1``, ``S**(n + 2 vmax) - 1`` and the cars of a
    window (at most its ``n + 2 vmax`` cells), and is at least the type of the cache files
    (int32, int32, int8), which the limits of :func:`check_size` keep it at.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.

    Returns
    -------
    tuple of numpy.dtype
        The types of the cluster indices, the window indices and the braking counts.
    """
    s = n_states(vmax, ordering)
    return (
        int_dtype(max(s**n - 1, 2**31 - 1), "cluster indices"),
        int_dtype(max(s ** (n + 2 * vmax) - 1, 2**31 - 1), "window indices"),
        int_dtype(n + 2 * vmax, "braking counts"),
    )


def _enumerate_windows(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    s = n_states(vmax, ordering)
    r1234 = ordering == "R1234"
    sizes = _count(n, vmax, r1234, s)
    offsets = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    total = int(sizes.sum())
    cluster_type, window_type, count_type = entry_types(n, vmax, ordering)
    target = np.empty(total, cluster_type)
    window = np.empty(total, window_type)
    braked = np.empty(total, count_type)
    random = np.empty(total, count_type)
    _fill(n, vmax, r1234, s, offsets, target, window, braked, random)
    return {"target": target, "window": window, "braked": braked, "random": random}


def _key(table: str, n: int, vmax: int, ordering: str) -> str:
    """Return what a cache file of ``table`` ("W", "Wstate") records that it holds."""
    return f"nasch n-cluster {table}, format {FORMAT_VERSION}, {ordering}, vmax={vmax}, n={n}"


def _check_images(e: dict[str, np.ndarray], n: int, vmax: int, ordering: str) -> str | None:
    """Return why the arrays ``e`` are not the images of :func:`transition_entries`.

    ``None``: they may be. Checked: indices and braking counts in range, ``2**K`` images of
    each window.
    """
    s, length = n_states(vmax, ordering), n + 2 * vmax
    target, window, braked, random = (e[k] for k in ("target", "window", "braked", "random"))
    if target.size == 0:
        return "no images"
    if target.min() < 0 or target.max() >= s**n:
        return f"a target outside [0, {s**n})"
    if window.min() < 0 or window.max() >= s**length:
        return f"a window outside [0, {s**length})"
    if braked.min() < 0 or np.any(braked > random) or random.max() > length:
        return f"braking counts outside 0 <= braked <= random <= {length}"
    # Every window has one image per outcome of the braking of its K random cars ...
    counts = np.bincount(window, minlength=s**length)
    if counts.min() == 0 or np.any(counts[window] != np.left_shift(1, random.astype(np.int64))):
        return "a window without its 2**K images"
    # ... and k of them brake in C(K, k) of these: the braking counts' first two moments
    # over a window's images, K 2**(K-1) and K (K+1) 2**(K-2), are what makes every column
    # of W sum to 1 whatever p (exact in floats: integers far below 2**53).
    big_k = np.zeros(counts.size)
    big_k[window] = random
    k = braked.astype(float)
    first = np.bincount(window, weights=k, minlength=counts.size)
    second = np.bincount(window, weights=k * k, minlength=counts.size)
    if np.any(first != big_k * counts / 2) or np.any(second != big_k * (big_k + 1) * counts / 4):
        return "braking counts of a window that are not those of its 2**K outcomes"
    return None


def _check_by_state(e: dict[str, np.ndarray], n: int, vmax: int, ordering: str) -> str | None:
    """Return why ``e`` are not the counts of :func:`transition_entries_by_state`.

    ``None``: they may be. Checked: in range, none for empty cells, and summing to the images'
    own counts.
    """
    braked, random = e["braked"], e["random"]
    if braked.size == 0 or braked.min() < 0 or np.any(braked > random):
        return "braking counts outside 0 <= braked <= random"
    if np.any(random[:, 0] != 0):
        return "braking counts of empty cells"
    images = transition_entries(n, vmax, ordering)
    if braked.shape[0] != images["braked"].size:
        return f"{braked.shape[0]} images, not the {images['braked'].size} of the windows"
    if np.any(braked.sum(axis=1) != images["braked"]) or np.any(
        random.sum(axis=1) != images["random"]
    ):
        return "braking counts that do not add up to the images' own"
    return None


@functools.lru_cache(maxsize=8)
def transition_entries(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    """Return the p-independent images of every window, from the disk cache or enumerated.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.

    Returns
    -------
    dict of ndarray, each shape (E,)
        ``target`` (cluster index), ``window`` (window index), ``braked`` (k) and ``random``
        (K): the image has weight ``p**k (1 - p)**(K - k)``.

    Raises
    ------
    ParameterError
        If the window or cluster space is too large (:func:`check_size`).
    """
    check_size(n, vmax, ordering)
    path = cache_dir() / f"cluster-W-v{FORMAT_VERSION}-{ordering}-vmax{vmax}-n{n}.npz"
    cluster_type, window_type, count_type = entry_types(n, vmax, ordering)
    layout = {
        "target": (cluster_type, ()),
        "window": (window_type, ()),
        "braked": (count_type, ()),
        "random": (count_type, ()),
    }
    return load_or_build(
        path,
        _key("W", n, vmax, ordering),
        layout,
        lambda: _enumerate(n, vmax, ordering),
        lambda e: _check_images(e, n, vmax, ordering),
    )


@functools.lru_cache(maxsize=4)
def transition_entries_by_state(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    """Return the braking counts of :func:`transition_entries` split by the braking car's state.

    Only a velocity-dependent law needs them (its weight is a product over states), so
    they live in a cache file of their own and NaSch never builds them.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.

    Returns
    -------
    dict of ndarray, each shape (E, S), int8
        ``braked[e, sigma]`` and ``random[e, sigma]``: image ``e`` has weight
        ``prod_sigma p_sigma**braked (1 - p_sigma)**(random - braked)``; column 0 (empty
        cells) is zero.

    Raises
    ------
    ParameterError
        If the window or cluster space is too large (:func:`check_size`).
    """
    check_size(n, vmax, ordering)
    path = cache_dir() / f"cluster-Wstate-v{FORMAT_VERSION}-{ordering}-vmax{vmax}-n{n}.npz"

    def build() -> dict[str, np.ndarray]:
        with compile_notice(*_KERNELS):
            return _enumerate_by_state(n, vmax, ordering)

    count_type = entry_types(n, vmax, ordering)[2]
    layout = {name: (count_type, (n_states(vmax, ordering),)) for name in ("braked", "random")}
    return load_or_build(
        path,
        _key("Wstate", n, vmax, ordering),
        layout,
        build,
        lambda e: _check_by_state(e, n, vmax, ordering),
    )


def _enumerate_by_state(n: int, vmax: int, ordering: str) -> dict[str, np.ndarray]:
    s = n_states(vmax, ordering)
    sizes = _count(n, vmax, ordering == "R1234", s)
    offsets = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    total = int(sizes.sum())
    count_type = entry_types(n, vmax, ordering)[2]
    braked = np.zeros((total, s), count_type)
    random = np.zeros((total, s), count_type)
    _fill_by_state(n, vmax, ordering == "R1234", s, offsets, braked, random)
    return {"braked": braked, "random": random}


def warm_kernels() -> None:
    """Compile the enumeration kernels.

    It runs a tiny enumeration that bypasses the disk cache of windows (:func:`nasch.warmup`).
    """
    with compile_notice(*_KERNELS):
        _enumerate_windows(2, 1, "R1234")
        _enumerate_by_state(2, 1, "R1234")


def state_law(p: Braking, vmax: int, ordering: str, what: str) -> np.ndarray:
    """Return the braking probability by cell state (entry 0, the empty cell, unused).

    R1234 states are ``1 + v``; R2341 states are ``tau`` and need ``p_(vmax-1) = p_vmax``
    (:func:`nasch.theory._law.after_acceleration_law`, which raises otherwise).

    Parameters
    ----------
    p : float or tuple of float
        Braking probability, or a braking law ``p_v``, ``v = 0..vmax``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.
    what : str
        The method asking, named in the error message.

    Returns
    -------
    numpy.ndarray
        The braking probability of each cell state, shape (S,).

    Raises
    ------
    ParameterError
        In R2341, if ``p_(vmax-1) != p_vmax``.
    """
    if ordering == "R1234":
        return np.concatenate(([0.0], by_velocity(p, vmax)))
    return after_acceleration_law(p, vmax, what)


def transition_matrix(n: int, vmax: int, ordering: str, p: Braking) -> scipy.sparse.csr_matrix:
    """Return ``W(window -> cluster)`` at braking probability ``p``.

    Every column sums to 1 (each window has exactly one future cluster state per outcome of
    the random braking). Explicit zeros (``p`` = 0 or 1) are removed.

    Parameters
    ----------
    n : int
        Cluster size, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    ordering : {"R2341", "R1234"}
        Observation ordering of the cell states.
    p : float or tuple of float
        A number or a braking law ``p_v`` (a tuple, ``v = 0..vmax``): a car brakes with the
        probability of its state's velocity before R1 (:func:`state_law`).

    Returns
    -------
    scipy.sparse.csr_matrix
        ``W``, shape ``(S**n, S**(n+2 vmax))``.

    Raises
    ------
    ParameterError
        If the window or cluster space is too large (:func:`check_size`), or a law that
        ordering R2341 cannot represent (:func:`state_law`).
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
