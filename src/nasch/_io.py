"""Atomic file writes, the one way every layer writes a file.

A file is written to a temporary name in its directory and renamed with :func:`os.replace`,
which is atomic on POSIX and Windows: an interrupted run leaves the old file, the new file or
nothing, never a half-written one. The temporary file is private (``mkstemp`` creates it with
mode 0600), so before the rename it gets the mode a plain ``open()`` would give, ``0666``
less the process umask (0644 under the usual 022), and a web server can serve a report.

A write that fails (a full disk, a read-only filesystem) raises :class:`WriteError`, an
``OSError`` with the errno of the fault and the file that was being written, after its
temporary file is removed. A process killed outright (``SIGKILL``) cannot remove its own:
the temporary name records the writer (``.NAME.<pid>-<host>.XXXXXXXX.tmp``), so
:func:`remove_stale_temporaries` can tell a dead writer's file from a live one's.
"""

from __future__ import annotations

import errno
import fnmatch
import hashlib
import os
import re
import socket
import tempfile
import time
from pathlib import Path

from .params import ParameterError

__all__ = [
    "STALE_SECONDS",
    "FileError",
    "ReadError",
    "WriteError",
    "atomic_write",
    "broken_link",
    "check_output_dir",
    "check_output_file",
    "default_file_mode",
    "remove_stale_temporaries",
]

#: Age after which any temporary file of :func:`atomic_write` is stale, whoever wrote it: a
#: write takes milliseconds, and the margin covers the clock of another host (a shared disk)
#: whose writers cannot be asked whether they are alive.
STALE_SECONDS = 30 * 60


class FileError(OSError):
    """A file of ours could not be read or written.

    ``errno`` and ``strerror`` are the fault's, ``filename`` the file. :attr:`action` says
    which (``"read"`` or ``"write"``).
    """

    action = "use"


class WriteError(FileError):
    """A file could not be written (a full disk, a read-only filesystem, ...)."""

    action = "write"


class ReadError(FileError):
    """A file could not be read, for a reason that is not its content (a symlink loop)."""

    action = "read"


def default_file_mode() -> int:
    """Return ``0o666`` less the process umask: the mode ``open(path, "w")`` gives a new file.

    Returns
    -------
    int
        The permission bits of a new file.
    """
    # os.umask can only be read by setting it; set it back at once.
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        The file; missing parent directories are created. A symlink is followed: the file
        it names is replaced and the link kept, as the shell's ``>`` would.
    data : str or bytes
        The content; text is written as UTF-8.

    Returns
    -------
    pathlib.Path
        The file now holding ``data`` (``path``, or the file a symlink ``path`` names), with
        the mode the umask gives.

    Raises
    ------
    WriteError
        The file (or its directory) could not be written; no temporary file is left.
    """
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    tmp = None
    try:
        if path.is_symlink():
            path = _followed(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=_temporary_prefix(path.name), suffix=".tmp",
                                   dir=path.parent)  # fmt: skip
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fchmod(fh.fileno(), default_file_mode())
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        # Ctrl-C, SIGTERM or a full disk: leave no temporary file behind.
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, FileError):
            # The file meant, not the temporary one: that is the name the user knows.
            raise WriteError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise
    return path


def _followed(link: Path) -> Path:
    """Return the file ``link`` names.

    A dangling link or a loop is a :class:`WriteError`, not a file made elsewhere (see
    :func:`check_output_file`).
    """
    try:
        return Path(os.path.realpath(link, strict=True))
    except OSError as exc:
        reason = f"a symlink that cannot be followed ({exc.strerror})"
        raise WriteError(exc.errno, reason, str(link)) from None


def _writer() -> str:
    """Name this process as temporary names record it: ``<pid>-<hash of the host name>``."""
    host = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]
    return f"{os.getpid()}-{host}"


def _temporary_prefix(name: str) -> str:
    return f".{name}.{_writer()}."


#: A temporary name of :func:`atomic_write`: the target, the writer (if recorded), mkstemp's
#: random part. Temporary files of an earlier version recorded no writer.
_TEMPORARY = re.compile(r"^\.(?P<name>.+?)(\.(?P<pid>[1-9][0-9]*)-(?P<host>[0-9a-f]{8}))?"
                        r"\.[a-z0-9_]{8}\.tmp$")  # fmt: skip


def _alive(pid: int) -> bool:
    """Whether process ``pid`` of this host exists (``True`` where that cannot be asked)."""
    if os.name != "posix":
        return True  # os.kill(pid, 0) would terminate the process on Windows
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # another user's process: alive
    return True


def remove_stale_temporaries(
    directory: str | os.PathLike, names: str = "*", max_age: float = STALE_SECONDS
) -> list[Path]:
    """Remove the temporary files of :func:`atomic_write` that no live writer will rename.

    Those are the temporary files in ``directory`` of a process of this host that has ended,
    and any older than ``max_age`` seconds.

    Parameters
    ----------
    directory : path
        Searched, not its subdirectories; a missing one has none.
    names : str
        A glob pattern the target's name must match (``"*.json"``: a sweep cache's files).
    max_age : float
        Seconds since the last change after which a temporary file is stale, whoever wrote
        it (another host's writers cannot be asked).

    Returns
    -------
    list of pathlib.Path
        The files removed. One that cannot be removed (a read-only directory) is left, and
        so are the temporary files of a live run (another run into the same directory).
    """
    this_host = _writer().split("-")[1]
    now = time.time()
    removed = []
    try:
        candidates = sorted(Path(directory).glob(".*.tmp"))
    except OSError:
        return removed
    for path in candidates:
        match = _TEMPORARY.match(path.name)
        if match is None or not fnmatch.fnmatchcase(match["name"], names):
            continue
        try:
            age = now - path.lstat().st_mtime
        except OSError:
            continue  # gone already: its writer renamed it, or another run removed it
        dead = match["host"] == this_host and not _alive(int(match["pid"]))
        if dead or age > max_age:
            try:
                path.unlink()
            except OSError:
                continue
            removed.append(path)
    return removed


# Output paths are checked before any computation, so a bad one costs nothing and
# leaves nothing behind: one line (CLI: exit code 2) instead of a traceback after the work.
# A symlink is followed, to the file or directory it names. A dangling one is refused, not
# followed and created: its target is most often a directory that is gone or a disk that is
# not mounted, and a file made there would be one nobody looks for. A loop is refused too.


def check_output_file(option: str, text: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """Return the file ``text`` given for ``option``, if it can be written.

    The file's directory may be missing (the writer creates it). A symlink to a file is
    written through; a dangling symlink or a loop, at the path or at a missing parent, is
    refused.

    Parameters
    ----------
    option : str
        The option or argument the path was given for, named in the error message.
    text : str
        The path as given.
    suffixes : tuple of str, optional
        Lower case, with the dot: the file name must end in one of them. ``None`` allows any.

    Returns
    -------
    pathlib.Path
        The path ``text`` (a symlink not resolved).

    Raises
    ------
    ParameterError
        If the path is empty, has none of ``suffixes``, is a directory, is or passes a
        dangling symlink or a loop, or the file cannot be created in its directory.
    """
    path = _given(option, text)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        shown = ", ".join(suffixes)
        raise ParameterError(f"{option} must end in one of {shown}, got {text!r}")
    _check_links(option, text, path)
    if path.is_dir():
        raise ParameterError(f"{option} must be a file, got the directory {text!r}")
    # Through a symlink the file is written in its target's directory: check that one.
    _check_creatable(option, text, Path(os.path.realpath(path)).parent)
    return path


def check_output_dir(option: str, text: str) -> Path:
    """Return the directory ``text`` given for ``option``, if it is one or can be created.

    A dangling symlink or a loop, at the path or at a missing parent, is refused.

    Parameters
    ----------
    option : str
        The option or argument the path was given for, named in the error message.
    text : str
        The path as given.

    Returns
    -------
    pathlib.Path
        The path ``text``.

    Raises
    ------
    ParameterError
        If the path is empty, is a file, is or passes a dangling symlink or a loop, or the
        directory can neither be written nor created.
    """
    path = _given(option, text)
    _check_links(option, text, path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{option} must be a directory, got the file {text!r}")
    _check_creatable(option, text, path)
    return path


def _given(option: str, text: str) -> Path:
    # Path("") is ".": an empty argument (an unset shell variable) would write here.
    if not text.strip():
        raise ParameterError(f"{option} must be a path, got {text!r}")
    return Path(text)


def broken_link(path: str | os.PathLike) -> str | None:
    """Say why ``path`` cannot be reached through a symlink, or return ``None``.

    Parameters
    ----------
    path : path-like
        The path to check.

    Returns
    -------
    str or None
        A phrase naming the link, if the path or its nearest missing parent is a dangling
        symlink or a loop; ``None`` otherwise.
    """
    # os.path, not Path: Path.exists raises on a parent without search permission.
    here = os.path.abspath(path)
    while not os.path.exists(here):
        if os.path.islink(here):
            try:
                os.stat(here)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    return f"{here!r} is a symlink loop"
                if exc.errno == errno.ENOENT:
                    target = os.readlink(here)
                    return f"{here!r} is a symlink to {target!r}, which does not exist"
                return f"{here!r} is a symlink that cannot be followed ({exc.strerror})"
        parent = os.path.dirname(here)
        if parent == here:
            break
        here = parent
    return None


def _check_links(option: str, text: str, path: Path) -> None:
    reason = broken_link(path)
    if reason is not None:
        raise ParameterError(f"{option} {text!r} cannot be written: {reason}")


def _check_creatable(option: str, text: str, directory: Path) -> None:
    """``directory`` exists and is writable, or can be made in its nearest existing parent."""
    base = directory.absolute()
    while not os.path.exists(base) and base != base.parent:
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
