"""The disk cache of the n-cluster window tables (:mod:`._windows`).

The tables are stored with what they are, and checked before they are used.

A file is an ``.npz`` of the table's arrays and two entries of its own: ``__key__``, the
text that names the table (which table, the format version, ordering, vmax and n), and
``__sha256__``, the SHA-256 of the key and of every array's name, dtype, shape and bytes.
A load trusts the file only if it is a plain file (never a FIFO, device or symlink: it is
not even opened), holds exactly these entries, its key is the one asked for, its digest
matches its content, every array has the dtype and shape of the table, and the values are
in range (each table says how: :data:`Check`). Anything else (unreadable bytes, another
table's file copied over this one, an array altered after it was written) sets the file
aside (:func:`nasch._damaged.set_aside`, one line on stderr) and the table is enumerated
again and stored in its place. A table that cannot be stored costs time, not correctness.
"""

from __future__ import annotations

import hashlib
import io
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from .._damaged import NotAFile, open_regular, set_aside
from .._io import atomic_write

__all__ = ["Check", "Layout", "digest", "load_or_build"]

#: Per array: its dtype and its shape after the first axis (which all arrays share).
Layout = Mapping[str, tuple[np.dtype, tuple[int, ...]]]
#: The values check of a table: why its arrays are not the table (``None``: they are).
Check = Callable[[dict[str, np.ndarray]], "str | None"]

_KEY, _DIGEST = "__key__", "__sha256__"
_REDO = "enumerating the windows again"


def digest(key: str, arrays: Mapping[str, np.ndarray]) -> str:
    """Return the SHA-256 of ``key`` and of each array's name, dtype, shape and bytes.

    Parameters
    ----------
    key : str
        The text that names the table.
    arrays : mapping of str to numpy.ndarray
        The table's arrays, hashed in the order of their sorted names.

    Returns
    -------
    str
        The hexadecimal digest.
    """
    h = hashlib.sha256(key.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(memoryview(a).cast("B"))
    return h.hexdigest()


def _text(entry: np.ndarray) -> str | None:
    """Return the string a 0-d text entry holds (``None`` for anything else)."""
    if entry.shape != () or entry.dtype.kind != "U":
        return None
    return str(entry[()])


def _read(path: Path) -> dict[str, np.ndarray] | None:
    """Return every entry of the file at ``path``; ``None`` if nothing is there.

    Raises
    ------
    ValueError
        With the reason the file is not readable as such.
    """
    try:
        fh = open_regular(path)
    except FileNotFoundError:
        return None
    except NotAFile as exc:
        raise ValueError(str(exc)) from None
    except OSError as exc:
        raise ValueError(f"unreadable: {type(exc).__name__}") from None
    with fh:
        try:
            # allow_pickle=False: a file can hold no object that runs code when loaded.
            with np.load(fh, allow_pickle=False) as data:
                return {name: data[name] for name in data.files}
        except Exception as exc:  # whatever np.load makes of bytes that are no .npz
            raise ValueError(f"not a readable .npz: {type(exc).__name__}") from None


def _fault(entries: dict[str, np.ndarray], key: str, layout: Layout, check: Check) -> str | None:
    """Return why ``entries`` are not the table ``key`` of ``layout`` (``None``: they are)."""
    names = set(layout) | {_KEY, _DIGEST}
    if set(entries) != names:
        return f"holds {sorted(entries)}, not {sorted(names)}"
    stored = _text(entries.pop(_KEY))
    if stored != key:
        return f"the file of another table ({str(stored)[:80]!r})"
    if _text(entries.pop(_DIGEST)) != digest(key, entries):
        return "its content does not match its SHA-256"
    size = None
    for name, (dtype, tail) in layout.items():
        a = entries[name]
        if a.dtype != dtype or a.ndim != 1 + len(tail) or a.shape[1:] != tail:
            return f"{name} is {a.dtype}{list(a.shape)}, not {np.dtype(dtype)}[E, {tail}]"
        if size is not None and a.shape[0] != size:
            return f"{name} has {a.shape[0]} entries, not {size}"
        size = a.shape[0]
    return check(entries)


def load_or_build(
    path: Path, key: str, layout: Layout, build: Callable[[], dict], check: Check
) -> dict[str, np.ndarray]:
    """Return the table ``key`` from the file at ``path`` if it can be trusted, else build it.

    A table that is built (``build()``) is then stored at ``path``, atomically; a file that
    cannot be trusted is set aside first.

    Parameters
    ----------
    path : pathlib.Path
        The cache file.
    key : str
        Names the table: its kind, the format version and the parameters it depends on.
    layout : mapping
        The arrays of the table: name -> (dtype, shape after the first axis).
    build : callable
        Computes the table, a dict of the arrays of ``layout``.
    check : callable
        The table's check of values (ranges, counts), see :data:`Check`.

    Returns
    -------
    dict of str to numpy.ndarray
        The arrays of ``layout``, read or built. A table that cannot be stored is returned
        all the same (it costs time, not correctness).
    """
    try:
        entries = _read(path)
        reason = None if entries is None else _fault(entries, key, layout, check)
    except ValueError as exc:
        entries, reason = {}, str(exc)
    if entries is not None and reason is None:
        return entries
    if reason is not None:
        set_aside(path, reason, _REDO)
    table = build()
    try:
        # Atomic: readers never see a half-written cache, and concurrent writers just
        # replace each other's equal result.
        buffer = io.BytesIO()
        np.savez(buffer, **table, **{_KEY: np.array(key), _DIGEST: np.array(digest(key, table))})
        atomic_write(path, buffer.getvalue())
    except OSError:
        pass  # an unwritable cache costs time, not correctness
    return table
