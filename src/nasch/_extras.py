"""Optional dependencies: which extra installs each, and one message when one is missing.

The core (simulation, theories, exact enumeration) needs only NumPy, SciPy and numba. Sweeps,
figures and the report need the modules of :data:`OPTIONAL`. Where one of them is missing,
the user gets one line naming the module and the extra that installs it,
``nasch sweep needs pandas: pip install 'nasch[all]'``, instead of a traceback that ends in
``No module named 'pandas'``:

- the Python API raises :class:`MissingExtraError` (a :class:`ModuleNotFoundError`, so
  ``except ImportError`` still catches it) with that line as its message, from the packages
  and functions that need an extra (:func:`needs_extra`, :func:`require`);
- the command line prints the line with the command's name and exits with code 2
  (:func:`optional_module` tells it which errors are meant).

A missing module that is not in :data:`OPTIONAL` is not one of these: a bug or a broken
installation keeps its traceback.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = [
    "OPTIONAL",
    "MissingExtraError",
    "missing_message",
    "needs_extra",
    "optional_module",
    "require",
]

#: Top-level module of each optional dependency -> the extra of ``pyproject.toml`` that
#: installs it. ``distributed`` also brings ``dask`` (and jinja2, which the report uses).
OPTIONAL: dict[str, str] = {
    "dask": "all",
    "distributed": "all",
    "jinja2": "all",
    "matplotlib": "all",
    "pandas": "all",
    "pyarrow": "all",
    "tqdm": "all",
}


class MissingExtraError(ModuleNotFoundError):
    """An optional dependency is not installed; the message names the extra to install.

    ``name`` is the missing module, as for any :class:`ModuleNotFoundError`.
    """


def missing_message(what: str, module: str) -> str:
    """Return the one line for ``what`` (a command or function) that needs the missing ``module``.

    Parameters
    ----------
    what : str
        The command or function that needs the module, as the user called it.
    module : str
        The missing top-level module, a key of :data:`OPTIONAL`.

    Returns
    -------
    str
        The message: what needs which module, and the ``pip install`` line of its extra.

    Examples
    --------
    >>> missing_message("nasch sweep", "pandas")
    "nasch sweep needs pandas: pip install 'nasch[all]'"
    """
    return f"{what} needs {module}: pip install 'nasch[{OPTIONAL[module]}]'"


def optional_module(exc: BaseException) -> str | None:
    """Return the optional dependency whose absence raised ``exc``, or ``None`` for anything else.

    Only the top-level module itself counts (``exc.name == "pandas"``): a missing submodule
    of an installed package (``pandas.nope``) is a bug, not a missing extra.

    Parameters
    ----------
    exc : BaseException
        The error to classify.

    Returns
    -------
    str or None
        The missing module, a key of :data:`OPTIONAL`, if ``exc`` is a
        :class:`ModuleNotFoundError` for one; ``None`` otherwise.
    """
    if isinstance(exc, ModuleNotFoundError) and exc.name in OPTIONAL:
        return exc.name
    return None


@contextmanager
def needs_extra(what: str) -> Iterator[None]:
    """Turn a missing optional dependency inside the block into :class:`MissingExtraError`.

    Parameters
    ----------
    what : str
        What needs it, as the user called it (``"nasch.sweeps"``,
        ``"nasch.sweeps.run_sweep"``); the outermost block names it, so a package that
        imports another package that needs an extra reports itself.

    Yields
    ------
    None
        Control to the block.

    Raises
    ------
    MissingExtraError
        If the block raised a :class:`ModuleNotFoundError` for a module of
        :data:`OPTIONAL`; any other missing module keeps its own error and traceback.

    Examples
    --------
    >>> with needs_extra("nasch.sweeps"):
    ...     from nasch.sweeps import run_sweep
    """
    try:
        yield
    except ModuleNotFoundError as exc:
        module = optional_module(exc)
        if module is None:
            raise
        # from None: the original error says only "No module named ...", which ``name``
        # keeps; the chained traceback would bury the line that says what to do.
        raise MissingExtraError(missing_message(what, module), name=module) from None


def require(what: str, *modules: str) -> None:
    """Import ``modules`` now, so that a missing one fails before any work is done.

    For dependencies that a long run would only import at its end (the report's template
    engine, a progress bar).

    Parameters
    ----------
    what : str
        What needs the modules, as the user called it (named in the message).
    *modules : str
        The top-level modules to import.

    Raises
    ------
    MissingExtraError
        Naming the first missing one.
    """
    with needs_extra(what):
        for module in modules:
            importlib.import_module(module)
