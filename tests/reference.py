"""A slow, literal NumPy implementation of rules R1-R4 for testing the compiled kernel.

It works cell by cell on the occupation picture the paper uses (Sec. 2) and takes the
randomisation decisions as an explicit boolean array, so the kernel can be driven by the same
random numbers and compared step by step.
"""

from __future__ import annotations

import numpy as np


def reference_step(
    cells: np.ndarray, vmax: int, brake: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One parallel update of a ring given as cells.

    Parameters
    ----------
    cells : ndarray of int, shape (length,)
        -1 for an empty cell, else the velocity of the car in it.
    vmax : int
    brake : ndarray of bool, shape (cars,)
        ``brake[k]``: the k-th car from the left (by cell index) brakes in R3.

    Returns
    -------
    new_cells : ndarray of int, shape (length,)
    moved : ndarray of int, shape (cars,)
        Distance moved by each car, in the same order as ``brake``.
    """
    length = cells.shape[0]
    occupied = np.flatnonzero(cells >= 0)
    new = np.full(length, -1, dtype=np.int64)
    moved = np.zeros(occupied.size, dtype=np.int64)
    for k, x in enumerate(occupied):
        v = int(cells[x])
        v = min(v + 1, vmax)  # R1 acceleration
        d = 0  # headway: empty cells in front, counted literally
        while d < length - 1 and cells[(x + d + 1) % length] < 0:
            d += 1
        v = min(d, v)  # R2 braking
        if brake[k]:
            v = max(v - 1, 0)  # R3 randomisation
        moved[k] = v
    for k, x in enumerate(occupied):  # R4 driving, all cars at once
        new[(x + moved[k]) % length] = moved[k]
    return new, moved
