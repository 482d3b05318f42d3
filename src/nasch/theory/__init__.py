"""Analytical theories of the NaSch model (Sec. 3 and 4 of the paper).

Every method is a pure function ``method(vmax, p, density, *, ...)`` returning a
:class:`TheoryResult` (or a list of them when ``density`` is an array) and shares the one
solver in :mod:`nasch.theory._solve`. ``METHODS`` maps the command-line names to them.
"""

from __future__ import annotations

from .._lazy import lazy_getattr
from ..params import ParameterError
from ._result import TheoryResult

# Public name -> private module that defines it. Loaded on first use so that importing
# nasch.theory does not pay for every solver.
_LAZY = {
    "mean_field": "_mean_field",
    "paradisical_mean_field": "_paradisical",
    "cluster": "_cluster",
    "comf": "_comf",
    "comf_finite": "_comf",
    "exact_vmax1": "_exact_vmax1",
    "correlation_function": "_exact_vmax1",
    "correlation_length": "_exact_vmax1",
    "pair_probabilities": "_exact_vmax1",
    "goe_patterns": "_paradisical",
    "deterministic_flow": "_deterministic",
    "p1_stationary_flow": "_deterministic",
    "jam_distances": "_headways",
    "time_headway": "_headways",
}

#: Command-line method names -> public function names.
METHODS = {
    "mf": "mean_field",
    "pmf": "paradisical_mean_field",
    "cluster": "cluster",
    "comf": "comf",
    "exact": "exact_vmax1",
}

__all__ = ["METHODS", "TheoryResult", "get_method", *_LAZY]

__getattr__ = lazy_getattr(__name__, _LAZY)


def get_method(name: str):
    """Return the function behind a command-line method name (``"mf"``, ``"cluster"``, ...).

    Parameters
    ----------
    name : str
        A key of :data:`METHODS`.

    Returns
    -------
    callable
        The theory function that ``name`` stands for, loaded on first use.

    Raises
    ------
    ParameterError
        If ``name`` is not a key of :data:`METHODS`.
    """
    if name not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {name!r}")
    return __getattr__(METHODS[name])
