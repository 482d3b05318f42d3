"""The on-disk cache of finished sweep points.

One JSON file per finished point, named by a hash of the point, the base seed, the package
version and the cache format, written by :func:`nasch._io.atomic_write`: an interrupted run
leaves the old file, the new file or nothing, never a half-written result. Every file records
what it is the result of (its cache key, point, base seed, version and format), and a load
checks all of it: a file that cannot be read, is not a row of this format or belongs to
another point (one copied over another's) is moved aside with one warning line on stderr,
and the point is computed again. A path that cannot be followed (a symlink loop) is no
damaged file: it raises :class:`~nasch._io.ReadError` naming it. Temporary files of writers
that were killed before they could remove them are removed by :meth:`PointCache.remove_stale`.
``atomic_write`` is re-exported here because :mod:`nasch.sweeps` has it in its public API.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
from pathlib import Path
from typing import Any

from .._damaged import NotAFile, open_regular, set_aside
from .._io import ReadError, atomic_write, broken_link, remove_stale_temporaries
from ..params import ParameterError
from ._points import Point

__all__ = ["FORMAT", "PointCache", "atomic_write", "stored_form"]

#: The layout of a cache file. Part of every file name: files of an earlier layout (which
#: did not record their key) are never read, their points are computed again.
FORMAT = 2

_SCALARS = (str, bool, int, float, type(None))


def stored_form(value: Any) -> Any:
    """Return ``value`` as it reads back from a cache file: tuples become lists, at any depth.

    :func:`~nasch.sweeps.run_sweep` gives every computed row this form too, so a table of
    cached rows is identical to the table of the run that computed them (a point's sequence
    options, such as ``observables``, are tuples in the point and lists in JSON).

    Parameters
    ----------
    value : object
        A row, a point's dict or any value in them: plain values, and tuples, lists and
        dicts of them, at any depth.

    Returns
    -------
    object
        ``value`` with every tuple and list, at any depth, a list (dicts keep their keys).
    """
    if isinstance(value, tuple | list):
        return [stored_form(v) for v in value]
    if isinstance(value, dict):
        return {k: stored_form(v) for k, v in value.items()}
    return value


def _is_row(row: Any) -> bool:
    """Tell whether ``row`` is a row of a sweep table.

    A row is an object of plain values or lists of them.
    """
    if not isinstance(row, dict):
        return False
    for value in row.values():
        items = value if isinstance(value, list) else [value]
        if not all(isinstance(v, _SCALARS) for v in items):
            return False
    return True


class PointCache:
    """Finished points of sweeps, one JSON file each, under ``directory``.

    Parameters
    ----------
    directory : path
        Created on the first write, not before (a failed run writes nothing). A path that
        exists and is not a directory, or a dangling symlink or a loop, raises
        :class:`~nasch.params.ParameterError`.
    version : str
        Package version; part of every key, so a new version recomputes everything.

    Raises
    ------
    ParameterError
        ``directory`` exists and is not a directory, or is a dangling symlink or a loop.
    """

    def __init__(self, directory: str | os.PathLike, version: str) -> None:
        self.directory = Path(directory)
        self.version = version
        if self.directory.exists() and not self.directory.is_dir():
            raise ParameterError(f"cache directory {str(self.directory)!r} is not a directory")
        link = broken_link(self.directory)
        if link is not None:
            raise ParameterError(f"cache directory {str(self.directory)!r} cannot be used: {link}")

    def key(self, point: Point, base_seed: int) -> str:
        """Return the cache key of ``point`` in a sweep with ``base_seed``.

        The key is a hash of the point's parameters, the base seed, the package version and
        the cache format (not the point's own :attr:`~Point.key`, which seeds it).

        Parameters
        ----------
        point : Point
            The point.
        base_seed : int
            The sweep's base seed.

        Returns
        -------
        str
            24 hex digits of the SHA-256 of those values' canonical JSON.
        """
        text = json.dumps(
            {
                "format": FORMAT,
                "point": point.to_dict(),
                "seed": int(base_seed),
                "version": self.version,
            },
            sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    def path(self, point: Point, base_seed: int) -> Path:
        """Return the cache file of ``point`` in a sweep with ``base_seed``.

        Parameters
        ----------
        point : Point
            The point.
        base_seed : int
            The sweep's base seed.

        Returns
        -------
        pathlib.Path
            ``directory / "<key>.json"``, with the key of :meth:`key`; it may not exist.
        """
        return self.directory / f"{self.key(point, base_seed)}.json"

    def _header(self, point: Point, base_seed: int) -> dict[str, Any]:
        """Return what a file of ``point`` records about itself, in its stored form."""
        return {
            "format": FORMAT,
            "key": self.key(point, base_seed),
            "version": self.version,
            "seed": int(base_seed),
            "point": stored_form(point.to_dict()),
        }

    def load(self, point: Point, base_seed: int) -> dict[str, Any] | None:
        """Return the stored row of ``point``, or ``None`` when it has not been computed.

        A damaged file (unreadable, not JSON, not a row of this format, or the file of
        another point) is moved aside (see :meth:`set_aside`) and ``None`` returned, so the
        point is computed again.

        Parameters
        ----------
        point : Point
            The point whose row is wanted.
        base_seed : int
            The sweep's base seed (part of the key).

        Returns
        -------
        dict or None
            The row as stored (sequences as lists), or ``None`` when there is no file or the
            file was damaged and set aside.

        Raises
        ------
        nasch._io.ReadError
            A path that cannot be followed (a symlink loop): there is no file to set aside.
        """
        path = self.path(point, base_seed)
        try:
            with open_regular(path) as fh:
                raw = fh.read()
        except FileNotFoundError:
            return None
        except NotAFile as exc:  # a FIFO, a device, a link (to /dev/zero, say): never read
            return self.set_aside(path, str(exc))
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise ReadError(exc.errno, exc.strerror, str(path)) from None
            return self.set_aside(path, f"unreadable: {type(exc).__name__}")
        try:
            payload = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            return self.set_aside(path, "not UTF-8 text")
        except ValueError as exc:
            return self.set_aside(path, f"not valid JSON, {exc}")
        reason = self._fault(payload, point, base_seed)
        if reason is not None:
            return self.set_aside(path, reason)
        return payload["row"]

    def _fault(self, payload: Any, point: Point, base_seed: int) -> str | None:
        """Say why ``payload`` is not the stored row of ``point`` (``None``: it is)."""
        if not isinstance(payload, dict):
            return f"a JSON {type(payload).__name__}, not a cache entry"
        header = self._header(point, base_seed)
        if payload.get("format") != FORMAT:
            return f"cache format {payload.get('format')!r}, not {FORMAT}"
        if payload.get("key") != header["key"]:
            return f"the entry of another point (key {str(payload.get('key'))[:24]!r})"
        for name in ("version", "seed", "point"):
            if payload.get(name) != header[name]:
                return f"its {name} does not match its key"
        if not _is_row(payload.get("row")):
            return "no row of plain values"
        return None

    def set_aside(self, path: Path, reason: str) -> None:
        """Rename the damaged ``path`` to ``NAME.bad-<time>`` and say so on one stderr line.

        The renaming and the line are those of :func:`nasch._damaged.set_aside`. The file is
        kept, not deleted, so that whatever damaged it can be looked into; nothing reads it
        again.

        Parameters
        ----------
        path : pathlib.Path
            The damaged cache file.
        reason : str
            What is wrong with it, for the stderr line.

        Returns
        -------
        None
            The :meth:`load` of a missing point, so that ``load`` can return this call.
        """
        set_aside(path, reason, "computing the point again")
        return None

    def remove_stale(self) -> list[Path]:
        """Remove the temporary files of cache writes that no live writer will finish.

        Those are the files whose writer is gone (a run killed outright) or that are older
        than :data:`~nasch._io.STALE_SECONDS`; those of a live run into the same directory
        are kept.

        Returns
        -------
        list of pathlib.Path
            The files removed.
        """
        return remove_stale_temporaries(self.directory, "*.json")

    def store(self, point: Point, base_seed: int, row: dict[str, Any]) -> Path:
        """Store the finished ``row`` of ``point`` atomically, with the key it belongs to.

        Parameters
        ----------
        point : Point
            The point that ``row`` is the result of.
        base_seed : int
            The sweep's base seed (part of the key).
        row : dict
            The point's row of plain values (lists for sequences, :func:`stored_form`).

        Returns
        -------
        pathlib.Path
            The cache file written (:func:`nasch._io.atomic_write`).

        Raises
        ------
        nasch._io.WriteError
            The file (or the cache directory) could not be written.
        """
        payload = {**self._header(point, base_seed), "row": row}
        return atomic_write(self.path(point, base_seed), json.dumps(payload))
