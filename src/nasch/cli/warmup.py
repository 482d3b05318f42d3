"""``nasch warmup``: compile every kernel once, with a progress line per group."""

from __future__ import annotations

import argparse
import sys
import time

from .._warmup import KERNELS, warmup
from ._common import positive_int


def register(subparsers) -> None:
    """Add the ``warmup`` sub-command to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-command table of the ``nasch`` parser.
    """
    parser = subparsers.add_parser(
        "warmup",
        help="compile every kernel into numba's cache (once per installation)",
        description=(
            "Compile the simulation, open-road and n-cluster kernels ahead of the first run, "
            "so that later runs load them from numba's disk cache in well under a second. "
            "Useful once after installing or upgrading, e.g. on a cluster before many jobs."
        ),
    )
    parser.add_argument(
        "--kernels",
        default=None,
        help=f"comma-separated groups (default: all): {', '.join(KERNELS)}",
    )
    parser.add_argument(
        "--jobs", type=positive_int, default=None, help="processes (default: the cores)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``nasch warmup`` with the parsed ``args``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        The exit code, 0; a progress line per group goes to stderr (not with ``--quiet``),
        the summary to stdout.
    """
    names = None if args.kernels is None else [k.strip() for k in args.kernels.split(",")]

    def report(result, done, total) -> None:
        what = "compiled" if result.compiled else "cached"
        print(
            f"nasch warmup: [{done}/{total}] {result.name}: {what} ({result.seconds:.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    tic = time.perf_counter()
    results = warmup(names, jobs=args.jobs, report=None if args.quiet else report)
    compiled = sum(r.compiled for r in results)
    print(
        f"{len(results)} kernel groups ready ({compiled} compiled, "
        f"{len(results) - compiled} from the cache) in {time.perf_counter() - tic:.1f} s"
    )
    return 0
