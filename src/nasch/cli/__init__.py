"""The ``nasch`` command line: parse, build parameters, call the library, print or write.

No physics lives here. Each sub-command is a module of this package with a
``register(subparsers)`` function that adds its parser and sets ``func``; ``func(args)``
returns the exit code. A :class:`~nasch.params.ParameterError` anywhere, like an argument
that argparse rejects, becomes a one-line message on stderr and exit code 2; a theory whose
solver does not converge (:class:`~nasch.theory._solve.ConvergenceError`) one line and exit
code 1, and so does a sweep that lost its Dask scheduler or workers
(:class:`~nasch.sweeps.ClusterLost`); Ctrl-C (``KeyboardInterrupt``) one line and exit code
130, ``SIGTERM`` the same with exit code 143 (the handler raises :class:`Terminated`, a
``KeyboardInterrupt``, so the same cleanup runs); a closed pipe on stdout exit code 141,
quietly. A file that cannot be written or read during the run (a full disk, a read-only
filesystem, stdout on a full device) is one line naming the file and the errno and exit code
1; a path that is bad before the run (a dangling symlink given as ``--out``) is a
``ParameterError``, exit code 2. The library's log messages (the notice before a long
simulation, the one while numba compiles on a first run, a sweep's while no Dask worker is
alive) are printed on stderr, one line each, prefixed with the command; ``--quiet`` on any
sub-command turns them off, and with them the progress bars and summary lines.

Every start imports every sub-command's module (to build the parser), so a sub-command
imports the part of the library it runs (the engine, the sweeps with pandas, the figures
with matplotlib, the report, the exact enumeration, the theories) in the function that
runs it: ``nasch --help`` and the other sub-commands do not load it.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import logging
import os
import pkgutil
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from .. import __version__
from .._io import FileError, WriteError
from ..params import ParameterError

__all__ = ["Terminated", "main"]

#: Sub-commands whose finished work survives an interrupt (their cache).
_CACHING = frozenset({"reproduce", "sweep"})


class _Parser(argparse.ArgumentParser):
    """Bad arguments give one line on stderr and exit code 2, like a ``ParameterError``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class Terminated(KeyboardInterrupt):
    """``SIGTERM`` while a command runs.

    A ``KeyboardInterrupt``, so that every cleanup of Ctrl-C runs (temporary files removed,
    Dask futures cancelled, the cluster closed).
    """


def _on_sigterm(signum: int, frame: object) -> None:
    # A second SIGTERM while the first is cleaned up ends the process at once, as it would
    # without this handler.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    raise Terminated


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Make ``SIGTERM`` raise :class:`Terminated` within this block.

    Main thread only: a signal handler can only be set there. After the block the previous
    handler is back. A SIGTERM that the caller ignores stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is signal.SIG_IGN:
        yield
        return
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        # None: a handler set outside Python, which cannot be put back; the default is.
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


class _StdoutError(WriteError):
    """Stdout could not be written."""


class _Stdout:
    """``sys.stdout`` while a command runs.

    A write that fails (stdout on a full disk or on /dev/full) raises a
    :class:`~nasch._io.WriteError` that names it. A closed pipe stays a
    ``BrokenPipeError``.
    """

    def __init__(self, stream) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        with self._named():
            return self.stream.write(text)

    def flush(self) -> None:
        with self._named():
            self.stream.flush()

    @contextmanager
    def _named(self) -> Iterator[None]:
        try:
            yield
        except BrokenPipeError:
            raise
        except OSError as exc:
            if exc.errno is None or isinstance(exc, FileError):
                raise
            raise _StdoutError(exc.errno, exc.strerror, "stdout") from exc

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null.

    Then the interpreter's final flush of what could not be written does not fail again (a
    second message, exit code 120).
    """
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):
        return  # not a file (a test's capture): nothing is flushed at exit
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def _os_error_line(exc: OSError) -> str:
    """Say ``cannot write PATH: No space left on device (ENOSPC)``, or as near as ``exc`` says."""
    name = errno.errorcode.get(exc.errno)
    reason = f"{exc.strerror or exc}" + (f" ({name})" if name else "")
    if isinstance(exc, FileError):
        return f"cannot {exc.action} {exc.filename}: {reason}"
    if exc.filename is not None:
        return f"{exc.filename}: {reason}"
    return reason


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every sub-command module of this package registered.

    Returns
    -------
    argparse.ArgumentParser
        The ``nasch`` parser; every sub-command also takes ``--quiet``.
    """
    parser = _Parser(
        prog="nasch",
        description="Nagel-Schreckenberg model: simulation, theories and the paper's figures.",
    )
    parser.add_argument("--version", action="version", version=f"nasch {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(sub)
    for command in sub.choices.values():
        command.add_argument(
            "--quiet",
            action="store_true",
            help="nothing on stderr but errors: no notices (compiling on a first run, a "
            "long run ahead), no progress bars, no summary line",
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Errors are caught here and become one line on stderr and an exit code (module
    docstring).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name; ``None``: ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: the sub-command's (0 for success), 2 for bad input or a missing
        optional dependency, 1 for a solver that did not converge, a lost cluster or a
        file that could not be read or written, 130 on Ctrl-C, 143 on ``SIGTERM``, 141 on
        a closed pipe.

    Raises
    ------
    SystemExit
        From argparse: ``--help`` and ``--version`` (code 0), bad arguments (code 2, one
        line on stderr).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    # The library's notices (logging, e.g. "long run: ...") as one line each on stderr.
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(f"nasch {args.command}: %(message)s"))
    if args.quiet:
        handler.setLevel(logging.ERROR)
    logger = logging.getLogger("nasch")
    logger.addHandler(handler)
    stdout = sys.stdout
    if stdout is not None:  # None: no console at all (pythonw), print() writes nothing
        sys.stdout = _Stdout(stdout)
    try:
        with _sigterm_raises():
            code = int(args.func(args) or 0)
            # Here, not at exit: a failure to write what is still buffered is this command's.
            sys.stdout.flush()
        return code
    except ParameterError as exc:
        print(f"nasch {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        # An optional dependency that is not installed: one line naming the extra. Any other
        # missing module is a bug or a broken installation and keeps its traceback. (Imported
        # on this path only, so that `import nasch.cli` does not load the table of extras.)
        from .._extras import missing_message, optional_module

        module = optional_module(exc)
        if module is None:
            raise
        print(missing_message(f"nasch {args.command}", module), file=sys.stderr)
        return 2
    except RuntimeError as exc:
        # Imported here: the solver (and SciPy) is not loaded for commands that need none.
        from ..theory._solve import ConvergenceError

        if isinstance(exc, ConvergenceError):
            print(
                f"nasch {args.command}: error: the solver did not converge: {exc}", file=sys.stderr
            )
            return 1
        # Loaded if a sweep ran; if not, exc is not one of its errors (and pandas, which
        # nasch.sweeps needs, may not be installed).
        sweeps = sys.modules.get("nasch.sweeps._run")
        if sweeps is None or not isinstance(exc, sweeps.ClusterLost):
            raise
        print(f"nasch {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        # Sweeps and the report cache every finished point; the other commands keep nothing.
        kept = "; finished work is kept" if args.command in _CACHING else ""
        if isinstance(exc, Terminated):
            print(f"nasch {args.command}: terminated{kept}", file=sys.stderr)
            return 143  # 128 + SIGTERM
        print(f"nasch {args.command}: interrupted{kept}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout left (``nasch ... --json | head``): stop quietly, and point
        # stdout at /dev/null so that the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a command killed by the pipe
    except OSError as exc:
        # A file (or stdout) that could not be written or read: the environment's fault,
        # one line. An OSError without an errno (a timeout, a closed connection) is not
        # about a file and keeps its traceback.
        if exc.errno is None and not isinstance(exc, FileError):
            raise
        print(f"nasch {args.command}: error: {_os_error_line(exc)}", file=sys.stderr)
        if isinstance(exc, _StdoutError):
            _quiet_stdout()
        return 1
    finally:
        sys.stdout = stdout
        logger.removeHandler(handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
