"""The on-disk cache of finished sweep points.

One JSON file per finished point, named by a hash of the point, the base seed and the
package version, written by :func:`nasch._io.atomic_write`: an interrupted run leaves the old
file, the new file or nothing, never a half-written result. ``atomic_write`` is re-exported
here because :mod:`nasch.sweeps` has it in its public API.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from .._io import atomic_write
from ._points import Point

__all__ = ["PointCache", "atomic_write"]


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
