"""Two facts of small Markov chains that several theories use.

They are the stationary vector of a dense transition matrix and the geometric tail of a run
length, cut off at one rule.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_TAIL", "TAIL", "geometric_tail", "stationary_vector"]

#: A geometric tail is kept down to the first power of its ratio at or below this.
TAIL = 1e-16
#: Longest geometric tail stored in a result (``None`` beyond: a ratio within ~4e-5 of 1).
MAX_TAIL = 1_000_000


def stationary_vector(trans: np.ndarray) -> np.ndarray:
    """Return the stationary row vector ``pi = pi T`` (summing to 1) of a small stochastic matrix.

    Solves ``pi (T - I) = 0`` with the last equation replaced by ``sum(pi) = 1`` (dense).

    Parameters
    ----------
    trans : ndarray, shape (m, m)
        Row-stochastic transition matrix.

    Returns
    -------
    ndarray, shape (m,)
        The stationary vector ``pi``, summing to 1.

    Raises
    ------
    numpy.linalg.LinAlgError
        If the stationary vector is not unique (several closed classes).

    Examples
    --------
    >>> stationary_vector(np.array([[0.5, 0.5], [0.25, 0.75]])).round(12).tolist()
    [0.333333333333, 0.666666666667]
    """
    n = trans.shape[0]
    a = trans.T - np.eye(n)
    a[-1, :] = 1.0
    b = np.zeros(n)
    b[-1] = 1.0
    pi = np.linalg.solve(a, b)
    if np.linalg.cond(a) > 1e12:
        raise np.linalg.LinAlgError("stationary vector not unique")
    return pi


def geometric_tail(first: float, ratio: float) -> np.ndarray | None:
    """Return ``first * ratio**k`` for ``k = 0..K``, where ``ratio**K`` is the first power <= TAIL.

    The one cut-off rule of every geometric distribution in a :class:`TheoryResult` (headways,
    jam sizes): the last term kept is the first whose power of the ratio is at or below
    ``TAIL = 1e-16``, so a normalised tail ``(1 - r) r^k`` misses less than ``TAIL`` of its
    mass. ``ratio = 0`` keeps the one term ``first``.

    Parameters
    ----------
    first : float
        The term ``k = 0``.
    ratio : float
        In [0, 1).

    Returns
    -------
    ndarray, shape (K + 1,), or None
        ``None`` where the tail does not decay (``ratio >= 1``) or would be longer than
        ``MAX_TAIL`` terms.

    Examples
    --------
    >>> geometric_tail(0.5, 0.5).size   # 0.5**54 ~ 5.6e-17 is the first power below 1e-16
    55
    """
    if ratio >= 1.0:
        return None
    terms = 1 if ratio <= 0.0 else int(np.ceil(np.log(TAIL) / np.log(ratio))) + 1
    if terms > MAX_TAIL:
        return None
    return first * ratio ** np.arange(terms)
