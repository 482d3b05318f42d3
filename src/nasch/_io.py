"""Atomic file writes, the one way every layer writes a file.

A file is written to a temporary name in its directory and renamed with :func:`os.replace`,
which is atomic on POSIX and Windows: an interrupted run leaves the old file, the new file or
nothing, never a half-written one. The temporary file is private (``mkstemp`` creates it with
mode 0600), so before the rename it gets the mode a plain ``open()`` would give, ``0666``
less the process umask (0644 under the usual 022), and a web server can serve a report.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write", "default_file_mode"]


def default_file_mode() -> int:
    """``0o666`` less the process umask: the mode ``open(path, "w")`` gives a new file."""
    # os.umask can only be read by setting it; set it back at once.
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        The file; missing parent directories are created.
    data : str or bytes

    Returns
    -------
    pathlib.Path
        ``path``, now holding ``data``, with the mode the umask gives.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fchmod(fh.fileno(), default_file_mode())
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        # Ctrl-C or a full disk: leave no temporary file behind.
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
