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
from ..road import BOUNDARIES
from ._common import number, print_json

__all__ = ["add_open_arguments", "check_boundary", "run_exact_open", "run_simulate_open"]

#: Ring-only options of each sub-command and their defaults: (attribute, flag, default).
_RING_ONLY = {
    "simulate": (
        ("density", "--density", None),
        ("cars", "--cars", None),
        ("init", "--init", "random"),
        ("ordering", "--ordering", "R1234"),
        ("observables", "--observables", None),
        ("update", "--update", "parallel"),
        ("correlation_range", "--correlation-range", 20),
        ("cluster_size", "--cluster-size", 3),
    ),
    "exact": (
        ("cars", "--cars", None),
        ("ordering", "--ordering", "R1234"),
        ("initial", "--initial", None),
        ("update", "--update", "parallel"),
        ("closed_form", "--closed-form", False),
        ("fraction", "--fraction", False),
    ),
}


def add_open_arguments(parser: argparse.ArgumentParser) -> None:
    """``--boundary``, ``--alpha`` and ``--beta``."""
    parser.add_argument(
        "--boundary", default="ring", help="ring (default) or open (entrance and exit)"
    )
    parser.add_argument("--alpha", type=number, help="entrance probability (open road)")
    parser.add_argument("--beta", type=number, help="exit probability (open road)")


def check_boundary(args: argparse.Namespace, command: str) -> bool:
    """Validate the boundary options; ``True`` for an open road."""
    if args.boundary not in BOUNDARIES:
        raise ParameterError(
            f"boundary must be one of {', '.join(BOUNDARIES)}, got {args.boundary!r}"
        )
    if args.boundary == "ring":
        for name in ("alpha", "beta"):
            if getattr(args, name) is not None:
                raise ParameterError(f"{name} needs --boundary open (a ring has no {name})")
        return False
    for attr, flag, default in _RING_ONLY[command]:
        if getattr(args, attr) != default:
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
    """``nasch simulate --boundary open``: the Monte Carlo estimates of one road."""
    from ..open_road import simulate_open_road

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
    )
    for key in ("current", "entry_current", "mean_density", "bulk_density"):
        est = getattr(result, key)
        print(f"{key:<22}{est.value:.6f} ± {est.stderr:.6f}")
    print(f"{'drift (current, s.e.)':<22}{result.drift['current']:.2f}")
    for key in ("density_profile", "velocity_profile"):
        print(f"{key:<22}{_values(e['value'] for e in data[key])}")
    return 0


def run_exact_open(args: argparse.Namespace, p: Any) -> int:
    """``nasch exact --boundary open``: the exact stationary state of a short road."""
    from ..exact.open_road import DEFAULT_MAX_ROAD_STATES, open_road_exact

    result = open_road_exact(
        args.vmax,
        p,
        alpha=args.alpha,
        beta=args.beta,
        length=args.length,
        max_states=args.max_states or DEFAULT_MAX_ROAD_STATES,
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
