"""Analytical theories of the NaSch model (Sec. 3 and 4 of the paper).

Every method is a pure function ``method(vmax, p, density, *, ...)`` returning a
:class:`TheoryResult` (or a list of them when ``density`` is an array) and shares the one
solver in :mod:`nasch.theory._solve`. ``METHODS`` maps the command-line names to them.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

from ._result import TheoryResult

# Public name -> module that defines it. Loaded on first use so that importing nasch.theory
# does not pay for every solver.
_LAZY = {
    "mean_field": "mean_field",
    "paradisical_mean_field": "paradisical",
    "cluster": "cluster",
    "comf": "comf",
    "comf_finite": "comf",
    "exact_vmax1": "exact_vmax1",
    "correlation_function": "exact_vmax1",
    "correlation_length": "exact_vmax1",
    "pair_probabilities": "exact_vmax1",
    "goe_patterns": "paradisical",
    "deterministic_flow": "deterministic",
    "p1_stationary_flow": "deterministic",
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


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(f"{__name__}.{_LAZY[name]}")
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Package(types.ModuleType):
    """This package, keeping a function where it shares its module's name.

    Importing ``nasch.theory.mean_field`` (also indirectly) makes the import system bind the
    submodule to the package attribute ``mean_field``, shadowing the function of that name
    (likewise ``comf`` and ``cluster``); then ``from nasch.theory import mean_field`` would
    depend on import order. Binding the function instead keeps it stable.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if isinstance(value, types.ModuleType) and _LAZY.get(name) == name:
            value = getattr(value, name, value)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def get_method(name: str):
    """The function behind a command-line method name (``"mf"``, ``"cluster"``, ...)."""
    from ..params import ParameterError

    if name not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {name!r}")
    return __getattr__(METHODS[name])
