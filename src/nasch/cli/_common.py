"""Argument helpers shared by the sub-commands (same names as the Python API and the JSON)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from fractions import Fraction
from typing import Any

import numpy as np

from .._io import check_output_dir, check_output_file
from .._limits import MAX_DENSITIES, check_count, check_memory
from ..params import ParameterError, check_braking, check_density

__all__ = [
    "add_braking_arguments",
    "braking_law",
    "check_output_dir",
    "check_output_file",
    "nonnegative_int",
    "number",
    "parse_densities",
    "positive_int",
    "print_json",
]


def parse_densities(text: str, name: str = "density") -> list[float]:
    """Parse ``"0.2"``, a list ``"0.1,0.2,0.3"`` or a range ``"start:stop:step"`` (stop included).

    Parameters
    ----------
    text : str
        The option's value.
    name : str
        The option the text was given for (``--p`` takes the same forms), so the messages
        name it.

    Returns
    -------
    list of float
        The values, in the given order; a range's values rounded to 12 decimals.

    Raises
    ------
    ParameterError
        An empty item (``"0.1,,0.2"``; one trailing comma is allowed), an empty or infinite
        range, a step that is not > 0, text that is none of the three forms, or more than
        :data:`~nasch._limits.MAX_DENSITIES` values.
    """
    if ":" not in text:
        if not text.replace(",", "").strip():
            raise ParameterError(f"{name} must name at least one value, got {text!r}")
        # One trailing comma is allowed: "0.3," is a list of one (theory prints a list).
        items = text.split(",")
        if len(items) > 1 and not items[-1].strip():
            items.pop()
        check_count(f"{name} list", len(items), MAX_DENSITIES)
        return [_real(name, item, text) for item in items]
    parts = text.split(":")
    if len(parts) != 3 or not all(x.strip() for x in parts):
        raise ParameterError(_forms(name, text))
    start, stop, step = (_real(name, x, text) for x in parts)
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise ParameterError(f"{name} range start:stop:step needs finite numbers, got {text!r}")
    if not step > 0:
        raise ParameterError(f"{name} range step must be > 0, got {step}")
    if stop < start:
        raise ParameterError(f"{name} range {text!r} is empty: stop {stop:g} < start {start:g}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    # Before the list is built: 0:1:1e-9 would be 10^9 floats and as many results.
    check_count(f"{name} range {text!r}", count, MAX_DENSITIES, "use a larger step")
    return [round(start + k * step, 12) for k in range(max(count, 0))]


def _forms(name: str, text: str) -> str:
    return f"{name} must be a number, a list a,b,c or a range start:stop:step, got {text!r}"


def _real(name: str, item: str, text: str) -> float:
    """Parse one number of a list or range ``text`` given for ``name``."""
    if not item.strip():
        # "0.1,,0.2": most likely a value lost in editing.
        raise ParameterError(f"{name} list has an empty item, got {text!r}")
    try:
        return float(item)
    except ValueError:
        raise ParameterError(_forms(name, text)) from None


def _default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def print_json(data: Any) -> None:
    """Print ``data`` as indented JSON (NumPy values converted).

    Streamed as ``json.dump`` does, but in writes of a few thousand pieces: one write per
    piece cost 12 s for the 5·10^5 entries of ``nasch exact --vmax 65535``.

    Parameters
    ----------
    data : object
        JSON-ready data; NumPy arrays and scalars are converted, NaN is refused.
    """
    encoder = json.JSONEncoder(indent=2, default=_default, allow_nan=False)
    pieces: list[str] = []
    for piece in encoder.iterencode(data):
        pieces.append(piece)
        if len(pieces) >= 4096:
            sys.stdout.write("".join(pieces))
            pieces.clear()
    sys.stdout.write("".join(pieces) + "\n")


def number(text: str) -> float:
    """Convert an argument to a real number: an argparse type (the library checks its range).

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    float
        The number.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a number.
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def positive_seconds(text: str) -> float:
    """Convert an argument to a finite number of seconds ``> 0`` (a timeout): an argparse type.

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    float
        The seconds.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a finite number ``> 0``.
    """
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is None or not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}")
    return value


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
    return value


def positive_int(text: str) -> int:
    """Convert an argument to an integer ``>= 1``: an argparse type.

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    int
        The integer.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer ``>= 1`` (``"0"`` and negatives are rejected).
    """
    return _integer(text, 1, "an integer >= 1")


def nonnegative_int(text: str) -> int:
    """Convert an argument to an integer ``>= 0``: an argparse type.

    For seeds, warm-up steps, ranges that may be 0.

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    int
        The integer.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer ``>= 0``.
    """
    return _integer(text, 0, "an integer >= 0")


def add_braking_arguments(
    parser: argparse.ArgumentParser,
    *,
    p_type: Any = None,
    p_help: str = "braking probability",
    p_default: str | None = None,
) -> None:
    """Add the options of the braking law of the library's ``p`` (see :func:`braking_law`).

    They are ``--p`` or ``--p-by-velocity`` (one of them required unless ``p_default``),
    ``--p0`` and ``--cruise-control``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    p_type : callable, optional
        The argparse type of ``--p``; ``None``: a string (e.g. a list, parsed later).
    p_help : str
        The help of ``--p``.
    p_default : str, optional
        The default of ``--p``; ``None``: ``--p`` or ``--p-by-velocity`` is required.
    """
    group = parser.add_mutually_exclusive_group(required=p_default is None)
    kwargs = {} if p_type is None else {"type": p_type}
    if p_default is not None:
        kwargs["default"] = p_default
    group.add_argument("--p", help=p_help, **kwargs)
    group.add_argument(
        "--p-by-velocity",
        metavar="P0,P1,...",
        help="braking law: vmax + 1 probabilities p_v, v = 0..vmax the velocity at the start "
        "of the step (instead of --p)",
    )
    parser.add_argument(
        "--p0",
        type=_probability,
        help="slow-to-start (VDR): cars at rest brake with P0, the others with --p",
    )
    parser.add_argument(
        "--cruise-control",
        action="store_true",
        help="cars at vmax never brake (p_vmax = 0), the others with --p",
    )


def _probability(text: str) -> float:
    """Convert ``--p0``, a number such as 0.5 or a fraction such as 1/3: an argparse type."""
    try:
        return float(Fraction(text.strip()))
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(
            f"expected a number such as 0.5 or 1/3, got {text!r}"
        ) from None


def braking_law(args: argparse.Namespace, vmax: int, p: Any = None) -> Any:
    """Return the ``p`` to pass to the library for ``vmax``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of :func:`add_braking_arguments`.
    vmax : int
        Maximum velocity: the law has ``vmax + 1`` entries.
    p : object, optional
        The braking probability to build on; ``None``: ``args.p``.

    Returns
    -------
    object
        ``p`` (default ``args.p``) unchanged, or the list ``p_0..p_vmax`` built from
        ``--p0``, ``--cruise-control`` or ``--p-by-velocity`` and validated, naming the
        option.

    Raises
    ------
    ParameterError
        ``--p0`` or ``--cruise-control`` together with ``--p-by-velocity``, a
        ``--p-by-velocity`` without ``vmax + 1`` numbers in [0, 1], a bad ``--p0`` or ``p``,
        or a law beyond the machine's memory.
    """
    p = args.p if p is None else p
    if args.p_by_velocity is not None:
        if args.p0 is not None or args.cruise_control:
            given = "--p0" if args.p0 is not None else "--cruise-control"
            raise ParameterError(
                f"{given} changes the law of --p; with --p-by-velocity give every p_v there"
            )
        items = [x.strip() for x in args.p_by_velocity.split(",")]
        if len(items) != vmax + 1:
            raise ParameterError(
                f"p-by-velocity must have vmax + 1 = {vmax + 1} values p_0..p_{vmax}, "
                f"got {len(items)} in {args.p_by_velocity!r}"
            )
        law = []
        for v, item in enumerate(items):
            try:
                value = float(Fraction(item))
            except (ValueError, ZeroDivisionError):
                raise ParameterError(
                    f"p-by-velocity[{v}] must be a number in [0, 1], got {item!r}"
                ) from None
            law.append(check_density(value, name=f"p-by-velocity[{v}]"))
        return law
    if args.p0 is None and not args.cruise_control:
        return p
    base = check_braking(p)
    # The law, its validated tuple and its JSON list: a few pointers and a float per entry.
    given = "--p0" if args.p0 is not None else "--cruise-control"
    check_memory(f"{given} with vmax={vmax} (a law of vmax + 1 entries)", 80.0 * (vmax + 1))
    law = [base] * (vmax + 1)
    if args.p0 is not None:
        law[0] = check_density(args.p0, name="p0")
    if args.cruise_control:
        law[vmax] = 0.0
    return law
