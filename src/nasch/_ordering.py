"""The two observation orderings of one update: R1234 and R2341.

R1234 observes after the move, R2341 after the next acceleration R1. A neutral module: the
theories and the observables both use it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["after_acceleration"]


def after_acceleration(dist: np.ndarray, axis: int = -1) -> np.ndarray:
    """Map a velocity distribution (or counts) after the move to after the next acceleration.

    R1 maps a velocity ``v`` to ``min(v + 1, vmax)``, so the weight of ``v`` moves to
    ``v + 1`` and that of ``vmax - 1`` and ``vmax`` meets at ``vmax``; velocity 0 is empty.

    Parameters
    ----------
    dist : ndarray, shape (..., vmax + 1, ...)
        Weights of the velocities ``0..vmax`` along ``axis`` (any dtype).
    axis : int
        The velocity axis.

    Returns
    -------
    ndarray
        The same shape and dtype, ordered R2341.

    Examples
    --------
    >>> after_acceleration(np.array([0.5, 0.25, 0.25])).tolist()
    [0.0, 0.5, 0.5]
    """
    c = np.moveaxis(np.asarray(dist), axis, -1)
    out = np.zeros_like(c)
    vmax = c.shape[-1] - 1
    out[..., 1:vmax] = c[..., : vmax - 1]
    out[..., vmax] = c[..., vmax - 1] + c[..., vmax]
    return np.moveaxis(out, -1, axis)
