"""The ``nasch`` command line: parse, build parameters, call the library, print or write.

No physics lives here. Each sub-command is a module of this package with a
``register(subparsers)`` function that adds its parser and sets ``func``; ``func(args)``
returns the exit code. A :class:`~nasch.params.ParameterError` anywhere, like an argument
that argparse rejects, becomes a one-line message on stderr and exit code 2; a theory whose
solver does not converge (:class:`~nasch.theory._solve.ConvergenceError`) one line and exit
code 1; Ctrl-C (``KeyboardInterrupt``) one line and exit code 130. The library's log
messages (the notice before a long simulation) are printed on stderr, one line each, prefixed
with the command.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import pkgutil
import sys
from collections.abc import Sequence

from ..params import ParameterError

__all__ = ["main"]

#: Sub-commands whose finished work survives an interrupt (their cache).
_CACHING = frozenset({"reproduce", "sweep"})


class _Parser(argparse.ArgumentParser):
    """Bad arguments give one line on stderr and exit code 2, like a ``ParameterError``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command module of this package registered."""
    from .. import __version__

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (2 for bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # The library's notices (logging, e.g. "long run: ...") as one line each on stderr.
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(f"nasch {args.command}: %(message)s"))
    logger = logging.getLogger("nasch")
    logger.addHandler(handler)
    try:
        return int(args.func(args) or 0)
    except ParameterError as exc:
        print(f"nasch {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        # Imported here: the solver (and SciPy) is not loaded for commands that need none.
        from ..theory._solve import ConvergenceError

        if not isinstance(exc, ConvergenceError):
            raise
        print(f"nasch {args.command}: error: the solver did not converge: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        # Sweeps and the report cache every finished point; the other commands keep nothing.
        kept = "; finished work is kept" if args.command in _CACHING else ""
        print(f"nasch {args.command}: interrupted{kept}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout left (``nasch ... --json | head``): stop quietly, and point
        # stdout at /dev/null so that the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a command killed by the pipe
    finally:
        logger.removeHandler(handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
