"""Cache files that cannot be trusted: opened only if they are plain files, set aside if not.

Every on-disk cache reads its files through :func:`open_regular` (a FIFO, a device or a
symlink is never opened, so a read never blocks and never reads ``/dev/zero``) and moves a
file it does not trust aside with :func:`set_aside`: renamed to ``NAME.bad-<time>``, kept for
whoever wants to know what damaged it, and reported in one line on stderr; the caller then
computes what the file held again. The sweep cache (:class:`nasch.sweeps.PointCache`) and the
n-cluster window tables (:mod:`nasch.theory._window_cache`) both read this way.
"""

from __future__ import annotations

import errno
import os
import stat
import sys
import time
from pathlib import Path
from typing import BinaryIO

__all__ = ["NotAFile", "open_regular", "set_aside"]

# Neither exists on Windows, where there are no FIFOs to block on and lstat sees the links.
_FLAGS = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
_BINARY = getattr(os, "O_BINARY", 0)


class NotAFile(OSError):
    """The cache path exists but is no plain file (its message says what it is)."""


def _what(mode: int) -> str:
    for test, name in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a plain file"


def open_regular(path: str | os.PathLike) -> BinaryIO:
    """Open ``path`` for reading (binary) if it is a plain file.

    Parameters
    ----------
    path : path
        The cache file to read.

    Returns
    -------
    BinaryIO
        The file, opened for reading in binary mode.

    Raises
    ------
    FileNotFoundError
        Nothing is there.
    NotAFile
        A symlink (even to a plain file), a FIFO, a device, a directory or a socket: it is
        not opened (``lstat`` first), or, if it was swapped in after that, not read
        (``O_NOFOLLOW``, ``O_NONBLOCK`` and ``fstat`` on what was opened).
    OSError
        It cannot be opened (permissions), or it is a symlink loop (``ELOOP``).
    """
    mode = os.lstat(path).st_mode
    if stat.S_ISLNK(mode):
        try:
            os.stat(path)
        except OSError as exc:
            if exc.errno == errno.ELOOP:  # a path that cannot be followed, not a file
                raise
    if not stat.S_ISREG(mode):
        raise NotAFile(f"{_what(mode)}, not a file")
    try:
        fd = os.open(path, _FLAGS | _BINARY)
    except OSError as exc:
        if os.path.islink(path):  # O_NOFOLLOW refused a link that appeared since lstat
            raise NotAFile("a symbolic link, not a file") from None
        raise exc from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise NotAFile(f"{_what(mode)}, not a file")
    return os.fdopen(fd, "rb")


def set_aside(path: str | os.PathLike, reason: str, redo: str) -> Path | None:
    """Rename the untrusted ``path`` to ``NAME.bad-<time>`` and say so on one stderr line.

    Parameters
    ----------
    path : path
        The cache file (or whatever stands at its name: a link is renamed, not its target).
    reason : str
        What is wrong with it; put on one line.
    redo : str
        What the caller does instead, e.g. ``"enumerating the windows again"``.

    Returns
    -------
    pathlib.Path or None
        Where the file went, or ``None`` if it could not be moved (a read-only directory:
        not fatal, the caller computes the content again and its new file, if it can
        write one, replaces this one).
    """
    path = Path(path)
    stamp = time.strftime("%Y%m%dT%H%M%S")
    target = path.with_name(f"{path.name}.bad-{stamp}")
    n = 1
    while os.path.lexists(target):
        target = path.with_name(f"{path.name}.bad-{stamp}-{n}")
        n += 1
    try:
        path.rename(target)
        moved, where = f"moved to {target.name}", target
    except OSError as exc:
        moved, where = f"could not be moved aside ({type(exc).__name__})", None
    reason = " ".join(str(reason).split())  # one line, whatever an exception said
    print(f"nasch: damaged cache file {path} ({reason}): {moved}; {redo}", file=sys.stderr)
    return where
