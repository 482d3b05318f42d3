"""``jit``: numba's ``njit`` with a disk cache that is keyed on the whole engine's source.

numba's cache (``cache=True``) stamps a compiled function with a hash of the one source file
that defines it. The driver inlines and calls kernels from other files (:mod:`.update`,
:mod:`.measure`, :mod:`.rng`), so after a change to one of those alone the driver's stamp
would still match and numba would load the old machine code. Every compiled function of the
engine is therefore decorated with :func:`jit`, whose cache entries carry one stamp for the
whole package: a hash of every ``*.py`` file in this directory. Any edit of any engine file
invalidates every engine entry together; functions of other packages are not affected.

How: numba picks a cache locator per function from ``CacheImpl._locator_classes``, the
first whose ``from_function`` answers. :class:`EngineLocator`, put first in that list,
answers for functions defined in this directory only, and wraps the locator numba would
have chosen (so the cache stays where it would be: ``__pycache__``, ``NUMBA_CACHE_DIR`` or
the user's cache directory), replacing only its source stamp. Setting
``NUMBA_CACHE_LOCATOR_CLASSES`` overrides the list, and with it this protection.

Compiled code of the engine must live in this directory: a kernel imported from elsewhere
would not be part of the stamp.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba import njit
from numba.core.caching import CacheImpl, _CacheLocator

__all__ = ["EngineLocator", "engine_stamp", "jit"]

_HERE = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=1)
def engine_stamp() -> str:
    """Hash the names and contents of every ``*.py`` file of the engine package.

    Returns
    -------
    str
        The SHA-256 hex digest (computed once per process).
    """
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class EngineLocator(_CacheLocator):
    """numba's own locator for an engine function, with :func:`engine_stamp` as its stamp.

    Parameters
    ----------
    inner : numba.core.caching._CacheLocator
        The locator numba would have chosen; it keeps the cache where it would be.
    """

    def __init__(self, inner: _CacheLocator) -> None:
        """Wrap ``inner``, the locator numba would have chosen."""
        self._inner = inner

    def ensure_cache_path(self) -> None:
        """Make sure the inner locator's cache directory exists and is writable."""
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        """Return the inner locator's cache directory.

        Returns
        -------
        str
            Where the cache entries go: where numba would put them.
        """
        return self._inner.get_cache_path()

    def get_source_stamp(self) -> str:
        """Return the stamp of the cache entries: the whole engine's :func:`engine_stamp`.

        Returns
        -------
        str
            The engine's hash.
        """
        return engine_stamp()

    def get_disambiguator(self) -> str:
        """Return the inner locator's disambiguator of the cache file names.

        Returns
        -------
        str
            The inner locator's disambiguator.
        """
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(cls, py_func, py_file):
        """Return a locator for functions defined in this directory; ``None`` for all others.

        Parameters
        ----------
        py_func : function
            The Python function being compiled.
        py_file : str
            The file that defines it.

        Returns
        -------
        EngineLocator or None
            The locator numba would have chosen, wrapped; ``None`` for a function defined
            elsewhere, or where no other locator answers.
        """
        if Path(py_file).resolve().parent != _HERE:
            return None
        for other in CacheImpl._locator_classes:
            if other is not cls:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
        return None


if EngineLocator not in CacheImpl._locator_classes:
    CacheImpl._locator_classes.insert(0, EngineLocator)


def jit(**options):
    """Return ``numba.njit(cache=True, **options)``, cached under :func:`engine_stamp`.

    Importing this module has registered :class:`EngineLocator`, so every function decorated
    here is stamped with the whole engine's source.

    Parameters
    ----------
    **options
        Options of ``numba.njit`` (``inline="always"``, ``nogil=True``).

    Returns
    -------
    callable
        The decorator.
    """
    return njit(cache=True, **options)
