"""The on-disk cache of finished sweep points, and atomic file writes.

One JSON file per finished point, named by a hash of the point, the base seed and the
package version. Every file is written to a temporary name in the same directory and then
renamed with :func:`os.replace`, which is atomic on POSIX and Windows: an interrupted run
leaves either the old file, the new file, or a stray ``.tmp`` file that no reader opens,
never a half-written result.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from ._points import Point

__all__ = ["PointCache", "atomic_write"]


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, :func:`os.replace`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        # Ctrl-C or a full disk: leave no temporary file behind.
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class PointCache:
    """Finished points of sweeps, one JSON file each, under ``directory``.

    Parameters
    ----------
    directory : path
        Created on the first write, not before (a failed run writes nothing).
    version : str
        Package version; part of every key, so a new version recomputes everything.
    """

    def __init__(self, directory: str | os.PathLike, version: str) -> None:
        self.directory = Path(directory)
        self.version = version

    def key(self, point: Point, base_seed: int) -> str:
        """Hash of the point's parameters, the base seed and the package version."""
        text = json.dumps(
            {"point": point.to_dict(), "seed": int(base_seed), "version": self.version},
            sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    def path(self, point: Point, base_seed: int) -> Path:
        return self.directory / f"{self.key(point, base_seed)}.json"

    def load(self, point: Point, base_seed: int) -> dict[str, Any] | None:
        """The stored row of ``point``, or ``None`` when it has not been computed."""
        path = self.path(point, base_seed)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        try:
            return json.loads(text)["row"]
        except (ValueError, KeyError):
            # Cannot happen with atomic writes; a file edited by hand is recomputed.
            return None

    def store(self, point: Point, base_seed: int, row: dict[str, Any]) -> Path:
        """Store the finished ``row`` of ``point`` atomically."""
        payload = {"point": point.to_dict(), "seed": int(base_seed), "row": row}
        return atomic_write(self.path(point, base_seed), json.dumps(payload))
