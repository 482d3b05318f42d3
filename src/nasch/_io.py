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

from .params import ParameterError

__all__ = ["atomic_write", "check_output_dir", "check_output_file", "default_file_mode"]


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


# Output paths are checked before any computation, so a bad one costs nothing and
# leaves nothing behind: one line (CLI: exit code 2) instead of a traceback after the work.


def check_output_file(option: str, text: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """The file ``text`` given for ``option``, if it can be written; else a ParameterError.

    ``suffixes`` (lower case, with the dot): the file name must end in one of them. The
    file's directory may be missing (the writer creates it).
    """
    path = _given(option, text)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        shown = ", ".join(suffixes)
        raise ParameterError(f"{option} must end in one of {shown}, got {text!r}")
    if path.is_dir():
        raise ParameterError(f"{option} must be a file, got the directory {text!r}")
    _check_creatable(option, text, path.parent)
    return path


def check_output_dir(option: str, text: str) -> Path:
    """The directory ``text`` given for ``option``, if it is one or can be created."""
    path = _given(option, text)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{option} must be a directory, got the file {text!r}")
    _check_creatable(option, text, path)
    return path


def _given(option: str, text: str) -> Path:
    # Path("") is ".": an empty argument (an unset shell variable) would write here.
    if not text.strip():
        raise ParameterError(f"{option} must be a path, got {text!r}")
    return Path(text)


def _check_creatable(option: str, text: str, directory: Path) -> None:
    """``directory`` exists and is writable, or can be made in its nearest existing parent."""
    base = directory.absolute()
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ParameterError(f"{option} {text!r} cannot be written: {str(base)!r} is a file")
    # os.access trusts permission bits, which root ignores while /proc or a read-only mount
    # still refuse: creating (and removing at once) a file is the one honest test.
    try:
        fd, probe = tempfile.mkstemp(prefix=".nasch-write-check.", dir=base)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError(
            f"{option} {text!r} cannot be written: no new file in {str(base)!r} ({reason})"
        ) from None
    os.close(fd)
    os.unlink(probe)
