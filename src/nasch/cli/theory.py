"""``nasch theory METHOD``: an analytical method at one density or a fundamental diagram."""

from __future__ import annotations

import argparse
import inspect

import numpy as np

from .._limits import check_memory
from ..params import ParameterError
from ..theory import METHODS
from ._common import (
    add_braking_arguments,
    braking_law,
    nonnegative_int,
    number,
    parse_densities,
    positive_int,
    print_json,
)

#: Command-line method names, in the order of the paper: the theories' own table.
CHOICES = tuple(METHODS)


def register(subparsers) -> None:
    """Add the ``theory`` sub-command to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-command table of the ``nasch`` parser.
    """
    parser = subparsers.add_parser(
        "theory",
        help="analytical theories: mean field, pMF, n-cluster, COMF, exact vmax=1",
        description=(
            "Stationary state of an analytical method (Sec. 3-4 of the paper): flow, g, "
            "velocity distribution, cluster probabilities, solver residual and time. "
            "--density takes a number, a list a,b,c or a range start:stop:step."
        ),
    )
    parser.add_argument("method", choices=CHOICES, help="the method")
    parser.add_argument("--vmax", type=positive_int, required=True, help="maximum velocity")
    add_braking_arguments(parser, p_type=number)
    parser.add_argument("--density", required=True, help="density, list a,b,c or range a:b:step")
    parser.add_argument("--n", type=positive_int, help="cluster size (method cluster only)")
    parser.add_argument("--ordering", help="R1234 or R2341 (default: the method's own)")
    parser.add_argument(
        "--goe",
        help=(
            "method pmf only: the Garden-of-Eden states excluded, one-step (no predecessor; "
            "the default) or n-step (every state that cannot recur)"
        ),
    )
    parser.add_argument(
        "--correlation-range",
        type=nonnegative_int,
        metavar="R",
        help=(
            "method exact only: also print correlation_length and the connected density "
            "correlation C(r) = <n_j n_(j+r)> - c^2, r = 0..R, as correlation"
        ),
    )
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``nasch theory METHOD`` with the parsed ``args``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        The exit code, 0; the table (or ``--json``) goes to stdout.
    """
    from ..theory import get_method  # when it runs: see nasch.cli

    densities = parse_densities(args.density)
    if not densities:
        raise ParameterError(f"density must name at least one value, got {args.density!r}")
    func = get_method(args.method)
    options = {}
    if args.n is not None:
        if "n" not in inspect.signature(func).parameters:
            raise ParameterError(f"n applies only to method cluster, not {args.method}")
        options["n"] = args.n
    if args.ordering is not None:
        options["ordering"] = args.ordering
    if args.goe is not None:
        if "goe" not in inspect.signature(func).parameters:
            raise ParameterError(f"goe applies only to method pmf, not {args.method}")
        options["goe"] = args.goe
    if args.correlation_range is not None and args.method != "exact":
        raise ParameterError(f"correlation-range applies only to method exact, not {args.method}")
    if args.correlation_range is not None:
        # Per distance and density: the arrays of C(r), its list of floats and its printed
        # text (55 bytes measured at R = 4·10^6).
        values = f"{len(densities)} value{'s' if len(densities) > 1 else ''}"
        check_memory(
            f"correlation-range={args.correlation_range} with --density of {values}",
            64.0 * (args.correlation_range + 1) * len(densities),
        )
    single = len(densities) == 1 and "," not in args.density and ":" not in args.density
    # A velocity-dependent law reaches the method, which refuses it (ParameterError).
    results = func(
        args.vmax, braking_law(args, args.vmax), densities[0] if single else densities, **options
    )
    records = [results] if single else results
    rows = [r.to_json() for r in records]
    if args.correlation_range is not None:
        for row, r in zip(rows, records, strict=True):
            row.update(_correlations(r.p, r.density, args.correlation_range))
    if args.json:
        print_json(rows[0] if single else rows)
        return 0
    vmax = records[0].vmax
    head = ["density", "flow"] + [f"g{a}" for a in range(vmax + 1)]
    head += ["residual", "iter", "seconds"]
    print(f"{args.method}  vmax={vmax}  p={records[0].p}  ordering={records[0].ordering}")
    print("  ".join(f"{h:>10}" for h in head))
    for r in records:
        row = [f"{r.density:10.4f}", f"{r.flow:10.6f}"]
        row += [f"{x:10.6f}" for x in r.g]
        row += [f"{r.residual:10.1e}", f"{r.iterations:10d}", f"{r.seconds:10.4f}"]
        print("  ".join(row))
    if args.correlation_range is not None:
        print("correlation C(r), r = 0..R, and correlation_length xi")
        for row in rows:
            values = " ".join(f"{x:.6g}" for x in row["correlation"])
            xi = row["correlation_length"]
            print(f"{row['density']:10.4f}  xi={'inf' if xi is None else f'{xi:.6g}'}  {values}")
    return 0


def _correlations(p: float, density: float, reach: int) -> dict:
    """Return the correlations of the exact vmax=1 measure, as the simulation's JSON names them.

    The keys are ``correlation_length`` and ``correlation`` (C(r), r = 0..reach).

    ``correlation_length`` is ``None`` (JSON null) where it is infinite: at p = 0, c = 1/2
    the measure alternates car and gap, so ``C(r) = (-1)^r / 4`` never decays.
    """
    from ..theory import correlation_function, correlation_length  # when it runs: see nasch.cli

    connected = correlation_function(p, density, np.arange(reach + 1)) - density * density
    xi = float(correlation_length(p, density))
    return {
        "correlation_length": xi if np.isfinite(xi) else None,
        "correlation": [float(x) for x in np.atleast_1d(connected)],
    }
