"""State space of a small ring up to translation: necklaces of (gap, velocity) pairs.

A configuration of ``N`` cars on a ring of ``L`` cells, observed after the move (ordering
R1234), is the cyclic sequence of pairs ``(d_i, v_i)``: the gap in front of car ``i`` and its
velocity, plus the position of one car. Every observable of the stationary state is
translation invariant, so the position is dropped and a state is the class of the sequence
under cyclic relabelling of the cars (a necklace). Its representative is the
lexicographically smallest rotation of the symbol sequence ``s_i = d_i (vmax + 1) + v_i``.

Symbols are stored as big-endian unsigned integers so that the bytes of a row, viewed as one
``numpy.void`` item, compare like the row itself: sorting and binary search then work on
whole rows without packing a row into one integer. The type is the narrowest of ``>u2``,
``>u4``, ``>u8`` that holds the ring's largest symbol, ``(L - N) (vmax + 1) + vmax``
(:func:`symbol_dtype`), and :func:`pack` checks every symbol against it: a symbol never
wraps.
"""

from __future__ import annotations

import itertools
from math import comb

import numpy as np

from ..params import ParameterError

__all__ = [
    "canonical",
    "count_sequences",
    "count_sequences_slow",
    "decode",
    "enumerate_necklaces",
    "pack",
    "row_keys",
    "symbol_dtype",
]

#: Symbol types, narrowest first; big-endian, so that a row's bytes compare like the row.
SYMBOL_TYPES = (np.dtype(">u2"), np.dtype(">u4"), np.dtype(">u8"))


def symbol_dtype(length: int, cars: int, vmax: int) -> np.dtype:
    """Return the narrowest of :data:`SYMBOL_TYPES` that holds every symbol of the ring.

    A gap is at most ``L - N`` and a velocity at most ``vmax``, so the largest symbol is
    ``(L - N) (vmax + 1) + vmax``. Symbols are computed in int64 first, so one that needs
    64 bits is refused rather than wrapped (``vmax`` is capped by the caller, see
    :func:`nasch.exact.enumerate.exact_stationary`; only a start velocity near ``2**63``
    gets here).

    Parameters
    ----------
    length : int
        Ring length ``L``.
    cars : int
        Number of cars ``N``.
    vmax : int
        Largest velocity a symbol holds.

    Returns
    -------
    numpy.dtype
        ``>u2``, ``>u4`` or ``>u8``.

    Raises
    ------
    ParameterError
        If the largest symbol needs 64 bits.
    """
    top = (length - cars) * (vmax + 1) + vmax
    for dtype in SYMBOL_TYPES:
        if top <= min(np.iinfo(dtype).max, np.iinfo(np.int64).max):
            return dtype
    raise ParameterError(
        f"the states of vmax={vmax}, length={length}, cars={cars} need symbols up to {top}, "
        f"more than the {np.iinfo(np.int64).max} of 63 bits"
    )


def pack(d: np.ndarray, v: np.ndarray, vmax: int, dtype: np.dtype) -> np.ndarray:
    """Return the symbols ``d (vmax + 1) + v`` as ``dtype``; raise instead of wrapping.

    Parameters
    ----------
    d, v : numpy.ndarray
        Gaps and velocities, int64 with ``0 <= v <= vmax``, of one shape.
    vmax : int
        The radix of the symbols is ``vmax + 1``.
    dtype : numpy.dtype
        From :func:`symbol_dtype` for the same ring; the result is its big-endian form.

    Returns
    -------
    numpy.ndarray
        The symbols, the shape of ``d``.

    Raises
    ------
    RuntimeError
        If a symbol is out of the range of ``dtype``: ``dtype`` comes from
        :func:`symbol_dtype` for the same ring, so a failure here is a programming error.
    """
    sym = np.asarray(d, dtype=np.int64) * (vmax + 1) + np.asarray(v, dtype=np.int64)
    dtype = np.dtype(dtype).newbyteorder(">")
    if sym.size and (sym.min() < 0 or sym.max() > np.iinfo(dtype).max):
        raise RuntimeError(
            f"a state symbol in [{sym.min()}, {sym.max()}] does not fit {dtype} (vmax={vmax})"
        )
    return sym.astype(dtype)


def count_sequences(
    length: int, cars: int, vmax: int, *, image: bool, weight2: bool = False
) -> int:
    """Count the (gap, velocity) sequences with car 0 marked, without enumerating them.

    The count is the coefficient of ``x^M`` (``M = L - N``) in ``W(x)^N``, where
    ``W(x) = sum_d w(d) x^d`` is the number of choices a gap of ``d`` cells leaves.
    ``image=True`` counts only sequences that satisfy the predecessor condition for
    ``0 < p < 1`` (``v_{i+1} <= d_i``, :mod:`nasch.goe`): each gap ``d`` allows
    ``min(vmax, d) + 1`` velocities of the car ahead, and
    ``W = (1 + x + ... + x^vmax) / (1 - x) = (1 - x^(vmax+1)) / (1 - x)^2``. Otherwise
    ``W = (vmax + 1) / (1 - x)``. ``weight2=True`` weights every sequence by
    ``2**(number of non-zero gaps)``, the number of random-decision patterns of rule R3
    that one update has to enumerate: ``W -> 2 W - w(0)``. Expanding these powers by the
    binomial theorem gives short exact sums. :func:`count_sequences_slow` is the direct
    convolution they are tested against.

    Parameters
    ----------
    length : int
        Ring length ``L``.
    cars : int
        Number of cars ``N``, ``0 <= N <= L``.
    vmax : int
        Maximum velocity, ``>= 1``.
    image : bool
        Count only the sequences with a predecessor for ``0 < p < 1``.
    weight2 : bool
        Weight every sequence by ``2**(number of non-zero gaps)``.

    Returns
    -------
    int
        The exact count (1 for ``N = 0``).
    """
    m, n = length - cars, cars
    if n == 0:
        return 1
    if not image:
        if not weight2:
            return comb(m + n - 1, n - 1) * (vmax + 1) ** n
        # ((vmax + 1) (1 + x) / (1 - x))^N
        return (vmax + 1) ** n * sum(
            comb(n, i) * comb(m - i + n - 1, n - 1) for i in range(min(n, m) + 1)
        )
    if not weight2:
        return _image_power(n, m, vmax)
    # (2 W - 1)^N = sum_k C(N, k) 2^k W^k (-1)^(N - k)
    return sum(comb(n, k) * 2**k * (-1) ** (n - k) * _image_power(k, m, vmax) for k in range(n + 1))


def _image_power(k: int, m: int, vmax: int) -> int:
    """``[x^m] ((1 - x^(vmax+1)) / (1 - x)^2)^k`` by inclusion-exclusion."""
    if k == 0:
        return int(m == 0)
    step = vmax + 1
    return sum(
        (-1) ** i * comb(k, i) * comb(m - i * step + 2 * k - 1, 2 * k - 1)
        for i in range(min(k, m // step) + 1)
    )


def count_sequences_slow(
    length: int, cars: int, vmax: int, *, image: bool, weight2: bool = False
) -> int:
    """Count as :func:`count_sequences` does, by repeated truncated convolution.

    It costs ``O(N M^2)``: a test reference.

    Parameters
    ----------
    length, cars, vmax : int
        The ring and its maximum velocity, as for :func:`count_sequences`.
    image, weight2 : bool
        As for :func:`count_sequences`.

    Returns
    -------
    int
        The same count as :func:`count_sequences`.
    """
    m = length - cars
    if cars == 0:
        return 1
    w = [
        ((min(vmax, d) + 1) if image else (vmax + 1)) * (2 if (weight2 and d > 0) else 1)
        for d in range(m + 1)
    ]
    poly = [1] + [0] * m
    for _ in range(cars):
        poly = [sum(poly[k] * w[j - k] for k in range(j + 1)) for j in range(m + 1)]
    return poly[m]


def canonical(rows: np.ndarray) -> np.ndarray:
    """Return the lexicographically smallest rotation of every row.

    Parameters
    ----------
    rows : numpy.ndarray, shape (n, N)
        Symbol rows.

    Returns
    -------
    numpy.ndarray
        The canonical rows, shape and symbol type kept.
    """
    rows = np.asarray(rows)
    best = rows.copy()
    n_cars = best.shape[1]
    if best.shape[0] == 0:
        return best
    idx = np.arange(best.shape[0])
    for r in range(1, n_cars):
        rot = np.roll(rows, -r, axis=1)
        diff = rot != best
        first = np.argmax(diff, axis=1)
        less = diff[idx, first] & (rot[idx, first] < best[idx, first])
        best[less] = rot[less]
    return best


def row_keys(rows: np.ndarray) -> np.ndarray:
    """Return one ``void`` item per row, ordered like the rows (lexicographically).

    Parameters
    ----------
    rows : numpy.ndarray, shape (n, N)
        Symbols of an unsigned type (NumPy's concatenation may have turned a big-endian one
        native); their big-endian bytes compare like the values.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The keys, for sorting and binary search on whole rows.

    Raises
    ------
    TypeError
        If ``rows`` does not hold unsigned symbols.
    """
    rows = np.asarray(rows)
    if rows.dtype.kind != "u":
        raise TypeError(f"rows must hold unsigned symbols, got {rows.dtype}")
    rows = np.ascontiguousarray(rows, dtype=rows.dtype.newbyteorder(">"))
    return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()


def decode(rows: np.ndarray, vmax: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the gaps and velocities of symbol rows.

    Parameters
    ----------
    rows : numpy.ndarray, shape (n, N)
        Symbol rows.
    vmax : int
        The radix of the symbols is ``vmax + 1``.

    Returns
    -------
    d, v : numpy.ndarray
        Gaps and velocities, ``int64`` arrays of shape ``(n, N)``.
    """
    sym = np.asarray(rows).astype(np.int64)
    return sym // (vmax + 1), sym % (vmax + 1)


def _compositions(total: int, parts: int) -> np.ndarray:
    """Return all ways to write ``total`` as an ordered sum of ``parts`` non-negative integers."""
    if parts == 1:
        return np.array([[total]], dtype=np.int64)
    bars = np.array(
        list(itertools.combinations(range(total + parts - 1), parts - 1)), dtype=np.int64
    )
    edges = np.hstack(
        [np.full((len(bars), 1), -1), bars, np.full((len(bars), 1), total + parts - 1)]
    )
    return np.diff(edges, axis=1) - 1


def enumerate_necklaces(
    length: int, cars: int, vmax: int, *, image: bool, chunk: int = 1_000_000
) -> np.ndarray:
    """Return the canonical symbol rows of every state, sorted.

    Parameters
    ----------
    length : int
        Ring length ``L``.
    cars : int
        Number of cars ``N``, ``>= 1``.
    vmax : int
        Maximum velocity, ``>= 1``.
    image : bool
        Keep only states with a predecessor for ``0 < p < 1``: these contain every recurrent
        state at every ``p`` and are closed under the update.
    chunk : int
        Sequences are generated about ``chunk`` at a time, so memory follows the number of
        necklaces, not the ``N`` times larger number of sequences.

    Returns
    -------
    numpy.ndarray, shape (n_states, cars)
        The rows, sorted by :func:`row_keys`; the symbol type is :func:`symbol_dtype`'s.

    Raises
    ------
    ParameterError
        If ``cars`` is 0, or the symbols need 64 bits (:func:`symbol_dtype`).
    """
    if cars == 0:
        raise ParameterError("cars must be >= 1 for the exact enumeration, got 0")
    dtype = symbol_dtype(length, cars, vmax)
    d_all = _compositions(length - cars, cars)
    # Velocity of car i ranges over 0..cap[i]; car i's constraint comes from the gap behind it.
    cap = np.minimum(np.roll(d_all, 1, axis=1), vmax) if image else np.full_like(d_all, vmax)
    radix_all = cap + 1
    per_all = np.prod(radix_all, axis=1)
    # Split the compositions so that every piece generates about `chunk` sequences.
    cuts = np.searchsorted(np.cumsum(per_all), np.arange(chunk, per_all.sum(), chunk))
    kept = []
    for piece in np.split(np.arange(len(d_all)), np.unique(cuts)):
        if piece.size == 0:
            continue
        d, radix, per = d_all[piece], radix_all[piece], per_all[piece]
        which = np.repeat(np.arange(len(d)), per)
        # Index of each sequence within its composition, decoded in mixed radix.
        local = np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per)
        v = np.empty((len(which), cars), dtype=np.int64)
        rad = radix[which]
        for i in range(cars):
            v[:, i] = local % rad[:, i]
            local //= rad[:, i]
        rows = pack(d[which], v, vmax, dtype)
        # Every sequence is generated once; exactly one rotation of a necklace is its minimum.
        kept.append(rows[np.all(canonical(rows) == rows, axis=1)])
    rows = np.concatenate(kept)
    order = np.argsort(row_keys(rows), kind="stable")
    return rows[order]
