"""Size limits: every size-like input is checked before anything is allocated.

A size is checked either against a stated limit (a count whose cost is time, not memory:
densities, grid points, worker processes, the vmax of the dense theories) or against an
estimate of the memory it needs and the physical memory of this machine. Either way the
error is one :class:`~nasch.params.ParameterError` line that gives the size and the limit.
The limits are listed in ``docs/simulation.md``, ``docs/theory.md`` and ``docs/exact.md``.
"""

from __future__ import annotations

import os

import numpy as np

from .params import ParameterError

__all__ = [
    "MAX_DENSITIES",
    "MAX_POINTS",
    "MAX_VMAX_MEAN_FIELD",
    "MAX_VMAX_PMF",
    "WORKERS_PER_CORE",
    "check_count",
    "check_memory",
    "format_bytes",
    "int_dtype",
    "machine_memory",
    "max_workers",
]

#: Most values in one density (or p) list or range: a fundamental diagram needs hundreds.
MAX_DENSITIES = 10**6
#: Most points of one sweep grid (kinds x vmax x p x density).
MAX_POINTS = 10**6
#: Mean field builds dense (vmax + 1)^2 matrices in Python loops: 3 s per density at 2000.
MAX_VMAX_MEAN_FIELD = 2000
#: pMF's Newton step costs ~vmax^3 Python operations (numerical Jacobian of a vmax^2 step).
MAX_VMAX_PMF = 100
#: Local worker processes per core: more only oversubscribe the cores and cost memory.
WORKERS_PER_CORE = 4


def machine_memory() -> int:
    """Return the physical memory of this machine in bytes (the limit of :func:`check_memory`).

    Total, not currently free, memory: the check must give the same answer for the same
    input on the same machine whatever else runs.

    Returns
    -------
    int
        Bytes of physical memory; ``2**40`` where the system cannot tell (not POSIX).
    """
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 2**40


def format_bytes(size: float) -> str:
    """Format a size in bytes in the unit that gives a number of at most four digits.

    Parameters
    ----------
    size : float
        Bytes.

    Returns
    -------
    str
        The size with three significant digits and its unit: ``1.5 GiB``, ``12 MiB``
        (``PiB`` for anything larger).
    """
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024 or unit == "PiB":
            return f"{size:.3g} {unit}"
        size /= 1024
    raise AssertionError("unreachable")  # pragma: no cover


def check_memory(what: str, needed: float) -> None:
    """Raise if ``needed`` bytes exceed this machine's memory.

    Parameters
    ----------
    what : str
        The input that needs it, with its sizes (``"replicas=1000000000 of 500 cars"``).
    needed : float
        Estimated bytes (a float: estimates of absurd sizes overflow no integer type).

    Raises
    ------
    ParameterError
        If ``needed`` exceeds :func:`machine_memory`; the message gives both sizes.
    """
    limit = machine_memory()
    if needed > limit:
        raise ParameterError(
            f"{what} needs about {format_bytes(needed)} of memory, more than the "
            f"{format_bytes(limit)} of this machine"
        )


def check_count(name: str, value: int, limit: int, hint: str = "", *, unit: str = "values") -> None:
    """Raise if a count ``value`` (of ``unit``) exceeds its stated ``limit``.

    Parameters
    ----------
    name : str
        The input that has the count, named in the message.
    value : int
        The count.
    limit : int
        The largest count allowed.
    hint : str
        Appended to the message after a semicolon, if not empty (what to do instead).
    unit : str
        What is counted, for the message.

    Raises
    ------
    ParameterError
        If ``value > limit``.
    """
    if value > limit:
        raise ParameterError(
            f"{name} has {value} {unit}, more than the limit of {limit}{hint and '; ' + hint}"
        )


def int_dtype(top: int, what: str) -> np.dtype:
    """Return the narrowest of int8, int16, int32, int64 holding every value in ``[-top, top]``.

    For arrays whose values are bounded by the sizes that made them: the bound is checked
    once here, so a value cannot wrap.

    Parameters
    ----------
    top : int
        The largest magnitude the values can reach.
    what : str
        Names the values for the error beyond int64.

    Returns
    -------
    numpy.dtype
        The signed integer dtype.

    Raises
    ------
    ParameterError
        If ``top`` exceeds what int64 holds.
    """
    for dtype in (np.int8, np.int16, np.int32, np.int64):
        if top <= np.iinfo(dtype).max:
            return np.dtype(dtype)
    raise ParameterError(f"{what} reach {top}, more than int64 holds")


def max_workers() -> int:
    """Return the most local worker processes: :data:`WORKERS_PER_CORE` times the cores.

    Returns
    -------
    int
        The limit (one core where the count is unknown).
    """
    return WORKERS_PER_CORE * (os.cpu_count() or 1)
