"""Lazy attributes of a package: the one mechanism behind ``nasch`` and ``nasch.theory``.

A package lists ``public name -> submodule`` and gets a module ``__getattr__`` that imports the
submodule on first use, so ``import nasch`` does not pay for numba compilation, Dask or every
solver. Submodules that hold public functions have private names (``_mean_field.py`` for
``mean_field``), so importing one never rebinds a function of the same name on the package.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_getattr"]


def lazy_getattr(package: str, names: Mapping[str, str]) -> Callable[[str], Any]:
    """Return a module ``__getattr__`` for ``package`` that resolves ``names`` on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : mapping of str to str
        Public attribute -> submodule (relative to ``package``) that defines it. A value equal
        to its key names a subpackage or submodule itself, which is returned whole.

    Returns
    -------
    callable
        The ``__getattr__(name)``: it imports the submodule of ``name`` and returns the
        attribute (or the submodule), and raises :class:`AttributeError` for a name not in
        ``names``.
    """

    def __getattr__(name: str) -> Any:
        if name not in names:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(f"{package}.{names[name]}")
        return module if names[name] == name else getattr(module, name)

    return __getattr__
