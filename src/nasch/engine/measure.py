"""Compiled measurement passes over one configuration (car arrays as in :mod:`.update`).

Each pass adds counts to integer histograms; normalisation and error bars happen in
:mod:`nasch.observables`. All indices are clipped to the histogram's last bin, which therefore
counts "this value or more" when a histogram is shorter than the largest possible value.
Loops index with uint64 where they should vectorise (see :mod:`.update`).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["compute_gaps", "measure_cars", "measure_cells", "measure_jams"]


@jit()
def compute_gaps(pos, length, gaps):
    """Write into ``gaps[i]`` the empty cells in front of car ``i``.

    Parameters
    ----------
    pos : ndarray of int32, shape (cars,)
        Positions, car ``i + 1`` (cyclically) ahead of car ``i``.
    length : int
        Ring length.
    gaps : ndarray of int32, shape (cars,)
        Receives the gaps (``length - 1`` for a single car).
    """
    n = pos.shape[0]
    if n == 0:
        return
    one = np.uint64(1)
    i32 = np.int32
    L = i32(length)
    for i in range(np.uint64(0), np.uint64(n - 1)):
        g = i32(pos[i + one] - pos[i] - i32(1))
        gaps[i] = i32(g + L * i32(g < 0))
    g = pos[0] - pos[n - 1] - 1
    gaps[n - 1] = g + length if g < 0 else g


@jit()
def measure_cars(gaps, vel, hist):
    """Count (velocity, gap) pairs and the consecutive zero-gap pairs.

    Parameters
    ----------
    gaps, vel : ndarray of int32, shape (cars,)
        Gaps (:func:`compute_gaps`) and velocities of the cars.
    hist : ndarray of int64, shape (vmax + 1, H)
        ``hist[v, min(gap, H - 1)] += 1`` for every car. Its marginals are the velocity
        distribution (R1234: velocity = distance moved) and the headway distribution.

    Returns
    -------
    int
        Cars ``i`` with ``gap[i - 1] == 0`` and ``gap[i] == 0``: the occupation 3-cluster
        ``111`` (the other seven 3-clusters follow from the gap histogram and this count).
    """
    n = gaps.shape[0]
    if n == 0:
        return 0
    width = hist.shape[1]
    flat = hist.reshape(-1)
    hmax = width - 1
    for i in range(np.uint64(0), np.uint64(n)):
        flat[vel[i] * width + min(gaps[i], hmax)] += 1
    pairs = np.int64((gaps[n - 1] == 0) & (gaps[0] == 0))
    for i in range(np.uint64(1), np.uint64(n)):
        pairs += (gaps[i - np.uint64(1)] == 0) & (gaps[i] == 0)
    return pairs


@jit(inline="always")
def _spread(sub, values, k, length, cap):
    """Histogram of cyclic differences of ``values[:k]`` into 4 interleaved rows of ``sub``.

    The difference ``values[m] - values[m - 1]`` (``length`` added when it is not positive)
    goes to row ``m & 3``: four independent chains of increments instead of one, since most
    differences are equal (1) and would otherwise wait on each other's stores.
    """
    d = values[0] - values[k - 1]
    if d <= 0:
        d += length
    sub[0, min(d, cap)] += 1
    for m in range(1, k):
        d = values[m] - values[m - 1]
        if d <= 0:
            d += length
        sub[m & 3, min(d, cap)] += 1


@jit()
def measure_jams(gaps, pos, vel, length, jam_hist, dist_hist, idx, sub):
    """Count compact jams (runs of consecutive occupied cells) and stopped-car distances.

    ``jam_hist[min(n, last)] += 1`` for every run of ``n`` occupied cells bounded by empty
    cells (a full ring counts as one run of ``length``). ``dist_hist[min(d, last)] += 1`` for
    every stopped car (velocity 0) and the distance ``d`` in cells to the next stopped car
    ahead (``length`` if it is the only one), as in the paper's Sec. 4.5.

    ``idx`` (int32, shape (cars,)) and ``sub`` (int64, shape (4, >= both histogram
    lengths), zero) are scratch. The runs end at the cars with a non-empty gap, so a jam's
    size is the difference of the indices of two consecutive such cars; both scans first
    compact the cars of interest (branch-free), then histogram the differences.

    Parameters
    ----------
    gaps : ndarray of int32, shape (cars,)
        Gaps of the cars (:func:`compute_gaps`).
    pos, vel : ndarray of int32, shape (cars,)
        Positions and velocities of the cars.
    length : int
        Ring length.
    jam_hist : ndarray of int64
        Jam sizes, added to; the last bin counts larger jams too.
    dist_hist : ndarray of int64
        Distances between stopped cars, added to; the last bin counts larger ones too.
    idx : ndarray of int32, shape (cars,)
        Scratch.
    sub : ndarray of int64, shape (4, >= both histogram lengths)
        Scratch, zero on entry and left zero.
    """
    n = pos.shape[0]
    if n == 0:
        return
    k = 0
    for j in range(n):  # indices of the cars that end a jam
        idx[k] = j
        k += gaps[j] != 0
    if k == 0:  # full ring: one jam of all cars
        jam_hist[min(n, jam_hist.shape[0] - 1)] += 1
    else:
        _spread(sub, idx, k, n, jam_hist.shape[0] - 1)
        _fold(sub, jam_hist)
    k = 0
    for j in range(n):  # positions of the stopped cars
        idx[k] = pos[j]
        k += vel[j] == 0
    if k > 0:
        _spread(sub, idx, k, length, dist_hist.shape[0] - 1)
        _fold(sub, dist_hist)


@jit(inline="always")
def _fold(sub, hist):
    for b in range(hist.shape[0]):
        hist[b] += sub[0, b] + sub[1, b] + sub[2, b] + sub[3, b]
        sub[0, b] = 0
        sub[1, b] = 0
        sub[2, b] = 0
        sub[3, b] = 0


@jit()
def measure_cells(pos, vel, length, shift_acc, vmax, cells, corr, clusters, size, base):
    """Count the cell-based observables: density correlations and n-cluster states.

    Parameters
    ----------
    pos, vel : ndarray of int32, shape (cars,)
        Positions and velocities of the cars.
    length : int
        Ring length.
    shift_acc : bool
        Code the cluster states after acceleration (R2341).
    vmax : int
        Maximum velocity (caps ``v + 1`` in the R2341 states).
    cells : ndarray of int64, shape (length + pad,)
        Scratch; ``pad`` is at least ``max(len(corr) - 1, size - 1)``.
    corr : ndarray of int64, shape (R + 1,)
        ``corr[r] += sum_j n_j n_{j+r}`` (occupation numbers, periodic).
    clusters : ndarray of int64, shape (base**size,)
        Counts of the states of ``size`` consecutive cells, the code being the base-``base``
        number with the leftmost cell most significant. A cell state is 0 for an empty cell,
        else ``v + 1`` (R1234, ``base = vmax + 2``) or ``min(v + 1, vmax)`` (R2341, the state
        after acceleration, ``base = vmax + 1``; ``shift_acc`` true).
    size : int
        Cells per cluster; ``0``: no cluster counts.
    base : int
        States per cell in the cluster code.
    """
    n = pos.shape[0]
    pad = cells.shape[0] - length
    cells[:] = 0
    for i in range(n):
        v = vel[i]
        cells[pos[i]] = min(v + 1, vmax) if shift_acc else v + 1
    for j in range(pad):
        cells[length + j] = cells[j % length]
    rmax = corr.shape[0] - 1
    if rmax >= 0:
        for i in range(n):
            x = pos[i]
            for r in range(rmax + 1):
                corr[r] += cells[x + r] != 0
    if size > 0:
        top = base ** (size - 1)
        code = 0
        for j in range(size - 1):
            code = code * base + cells[j]
        for j in range(size - 1, length + size - 1):
            code = (code % top) * base + cells[j]
            clusters[code] += 1
