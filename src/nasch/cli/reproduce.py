"""``nasch reproduce``: every figure and claim of the paper, as an HTML report."""

from __future__ import annotations

import argparse

from ._common import check_output_dir, nonnegative_int
from .sweep import add_dask_arguments, check_dask_arguments


def register(subparsers) -> None:
    """Add the ``reproduce`` sub-command to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-command table of the ``nasch`` parser.
    """
    parser = subparsers.add_parser(
        "reproduce",
        help="regenerate the paper's figures and claims into DIR/index.html",
        description=(
            "Run the sweeps behind every figure and claim of the paper (on a LocalCluster "
            "with all cores, or --scheduler), then write DIR/index.html with the figures "
            "(PNG, SVG, CSV), the claims table with a verdict per claim, and the run times. "
            "An existing DIR is reused; finished points are cached in DIR/cache."
        ),
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="report directory")
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--quick", dest="size", action="store_const", const="quick",
        help="smaller rings and shorter runs (under 10 minutes on 2 cores)",
    )  # fmt: skip
    size.add_argument(
        "--tiny", dest="size", action="store_const", const="tiny",
        help="smoke-test size (about a minute); numbers are rough",
    )  # fmt: skip
    size.add_argument(
        "--full", dest="size", action="store_const", const="full",
        help="the full run (default; see docs/reproduce.md for its size and time)",
    )  # fmt: skip
    add_dask_arguments(parser)
    parser.add_argument("--seed", type=nonnegative_int, default=0, help="base seed (default 0)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(func=run, size="full")


def run(args: argparse.Namespace) -> int:
    """Run ``nasch reproduce`` with the parsed ``args``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        The exit code, 0; the report's path and a summary of the claims and figures go to
        stdout.
    """
    from ..report import reproduce  # when it runs: see nasch.cli

    check_dask_arguments(args)
    # Before the run: an empty --out would be the current directory, a file cannot hold it.
    out = check_output_dir("--out", args.out)
    result = reproduce(
        out,
        size=args.size,
        seed=args.seed,
        client="serial" if args.serial else None,
        scheduler=args.scheduler,
        workers=args.workers,
        worker_timeout=args.worker_timeout,
        progress=not (args.no_progress or args.quiet),
    )
    verdicts: dict[str, int] = {}
    for claim in result.claims:
        key = "not available" if claim.verdict.startswith("not available") else claim.verdict
        verdicts[key] = verdicts.get(key, 0) + 1
    missing = [k for k, v in result.figures.items() if v != "ok"]
    print(f"{result.index} ({result.seconds:.1f} s)")
    print("claims: " + ", ".join(f"{n} {k}" for k, n in verdicts.items()))
    print(f"figures: {len(result.figures) - len(missing)}/{len(result.figures)} drawn", end="")
    print(f"; not available: {', '.join(missing)}" if missing else "")
    return 0
