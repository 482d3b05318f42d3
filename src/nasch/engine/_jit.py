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
    """SHA-256 of the names and contents of every ``*.py`` file of the engine package."""
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class EngineLocator(_CacheLocator):
    """numba's own locator for an engine function, with :func:`engine_stamp` as its stamp."""

    def __init__(self, inner: _CacheLocator) -> None:
        self._inner = inner

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._inner.get_cache_path()

    def get_source_stamp(self) -> str:
        return engine_stamp()

    def get_disambiguator(self) -> str:
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(cls, py_func, py_file):
        """A locator for functions defined in this directory; ``None`` for all others."""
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
    """``numba.njit(cache=True, **options)``, cached under :func:`engine_stamp`.

    Importing this module has registered :class:`EngineLocator`, so every function decorated
    here is stamped with the whole engine's source.
    """
    return njit(cache=True, **options)
