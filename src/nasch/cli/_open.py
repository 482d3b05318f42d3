"""``--boundary open`` of ``nasch simulate`` and ``nasch exact``: the open road's options.

The ring's sub-commands keep their behaviour with ``--boundary ring`` (the default); with
``--boundary open`` they call :func:`nasch.open_road.simulate_open_road` and
:func:`nasch.exact.open_road.open_road_exact`. Options that only a ring has, given for an
open road, and ``--alpha``/``--beta`` given for a ring, are one-line errors (exit code 2).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..params import ParameterError
from ..road import BOUNDARIES, boundary_help
from ._common import number, print_json

__all__ = [
    "RING_ONLY",
    "add_open_arguments",
    "check_boundary",
    "run_exact_open",
    "run_simulate_open",
]

#: The options of a ring that an open road does not take, by sub-command (argparse dests).
RING_ONLY = {
    "simulate": (
        "density", "cars", "init", "ordering", "observables", "correlation_range",
        "cluster_size",
    ),
    "exact": ("cars", "ordering", "initial", "closed_form", "fraction"),
}  # fmt: skip


def add_open_arguments(parser: argparse.ArgumentParser, command: str) -> None:
    """Add ``--boundary``, ``--alpha`` and ``--beta``.

    Call it after every other option of ``command``: the ring-only options' defaults are
    read from ``parser`` here, so that :func:`check_boundary` knows an option given from one
    left at its default.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    command : str
        The sub-command, a key of :data:`RING_ONLY`.
    """
    parser.add_argument("--boundary", default=next(iter(BOUNDARIES)), help=boundary_help())
    parser.add_argument("--alpha", type=number, help="entrance probability (open road)")
    parser.add_argument("--beta", type=number, help="exit probability (open road)")
    defaults = {dest: parser.get_default(dest) for dest in RING_ONLY[command]}
    parser.set_defaults(ring_only_defaults=defaults)


def check_boundary(args: argparse.Namespace, command: str) -> bool:
    """Validate the boundary options.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (with those of :func:`add_open_arguments`).
    command : str
        The sub-command, a key of :data:`RING_ONLY`.

    Returns
    -------
    bool
        ``True`` for an open road, ``False`` for a ring.

    Raises
    ------
    ParameterError
        An unknown boundary, ``--alpha`` or ``--beta`` for a ring, a ring-only option for an
        open road, or an open road without ``--alpha``, ``--beta`` or ``--length``.
    """
    if args.boundary not in BOUNDARIES:
        raise ParameterError(
            f"boundary must be one of {', '.join(BOUNDARIES)}, got {args.boundary!r}"
        )
    if args.boundary == "ring":
        for name in ("alpha", "beta"):
            if getattr(args, name) is not None:
                raise ParameterError(f"{name} needs --boundary open (a ring has no {name})")
        return False
    for attr in RING_ONLY[command]:
        if getattr(args, attr) != args.ring_only_defaults[attr]:
            flag = "--" + attr.replace("_", "-")
            raise ParameterError(
                f"{attr} ({flag}) is an option of a ring, not of an open road (--boundary open)"
            )
    for name in ("alpha", "beta", "length"):
        if getattr(args, name) is None:
            raise ParameterError(f"{name} must be given for an open road (--{name})")
    return True


def _values(values, limit: int = 12) -> str:
    text = [("nan" if v is None else f"{v:.6f}") for v in values]
    if len(text) > 2 * limit:
        text = [*text[:limit], "...", *text[-limit:]]
    return " ".join(text)


def run_simulate_open(args: argparse.Namespace, p: Any) -> int:
    """Run ``nasch simulate --boundary open``: the Monte Carlo estimates of one road.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``nasch simulate``.
    p : object
        The braking probability or law (:func:`~nasch.cli._common.braking_law`).

    Returns
    -------
    int
        The exit code, 0; warnings go to stderr, the estimates (or ``--json``) to stdout.
    """
    from ..open_road import simulate_open_road  # when it runs: see nasch.cli

    result = simulate_open_road(
        args.vmax,
        p,
        alpha=args.alpha,
        beta=args.beta,
        length=args.length,
        steps=args.steps,
        warmup=args.warmup,
        replicas=args.replicas,
        seed=args.seed,
        sample_every=args.sample_every,
        threads=args.threads,
        progress=args.progress,
        update=args.update,
    )
    for text in result.warnings:
        print(f"nasch simulate: warning: {text}", file=sys.stderr)
    data = result.to_json()
    if args.json:
        print_json(data)
        return 0
    p = result.params
    print(
        f"boundary=open vmax={p.vmax} p={p.p} length={p.length} alpha={p.alpha} "
        f"beta={p.beta} steps={result.steps} warmup={result.warmup} "
        f"replicas={result.replicas} seed={result.seed}"
        + ("" if result.update == "parallel" else f" update={result.update}")
    )
    for key in ("current", "entry_current", "mean_density", "bulk_density"):
        est = getattr(result, key)
        print(f"{key:<22}{est.value:.6f} ± {est.stderr:.6f}")
    print(f"{'drift (current, s.e.)':<22}{result.drift['current']:.2f}")
    for key in ("density_profile", "velocity_profile"):
        print(f"{key:<22}{_values(e['value'] for e in data[key])}")
    return 0


def run_exact_open(args: argparse.Namespace, p: Any) -> int:
    """Run ``nasch exact --boundary open``: the exact stationary state of a short road.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``nasch exact``.
    p : object
        The braking probability or law (:func:`~nasch.cli._common.braking_law`).

    Returns
    -------
    int
        The exit code, 0; the result (or ``--json``) goes to stdout.
    """
    from ..exact.open_road import open_road_exact  # when it runs: see nasch.cli

    result = open_road_exact(
        args.vmax,
        p,
        alpha=args.alpha,
        beta=args.beta,
        length=args.length,
        max_states=args.max_states,  # None: the default of the update scheme
        update=args.update,
    )
    data = result.to_json()
    if args.json:
        print_json(data)
        return 0
    width = max(len(k) for k in data)
    for key, value in data.items():
        if isinstance(value, list):
            value = _values(value)
        print(f"{key:<{width}}  {value}")
    return 0
