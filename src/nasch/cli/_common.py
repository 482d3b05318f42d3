"""Argument helpers shared by the sub-commands (same names as the Python API and the JSON)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from .._limits import MAX_DENSITIES, check_count
from ..params import ParameterError

__all__ = ["nonnegative_int", "number", "parse_densities", "positive_int", "print_json"]


def parse_densities(text: str) -> list[float]:
    """``"0.2"``, a list ``"0.1,0.2,0.3"`` or a range ``"start:stop:step"`` (stop included)."""
    try:
        if ":" in text:
            start, stop, step = (float(x) for x in text.split(":"))
        else:
            values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ParameterError(
            f"density must be a number, a list a,b,c or a range start:stop:step, got {text!r}"
        ) from None
    if ":" not in text:
        check_count("density list", len(values), MAX_DENSITIES)
        return values
    # Outside the try: a ParameterError is a ValueError and would be reworded above.
    if not step > 0:
        raise ParameterError(f"density range step must be > 0, got {step}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    # Before the list is built: 0:1:1e-9 would be 10^9 floats and as many results.
    check_count(f"density range {text!r}", count, MAX_DENSITIES, "use a larger step")
    return [round(start + k * step, 12) for k in range(max(count, 0))]


def _default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def print_json(data: Any) -> None:
    """Print ``data`` as indented JSON (NumPy values converted)."""
    json.dump(data, sys.stdout, indent=2, default=_default, allow_nan=False)
    sys.stdout.write("\n")


def number(text: str) -> float:
    """argparse type for a real number (its range is checked by the library)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
    return value


def positive_int(text: str) -> int:
    """argparse type for an integer ``>= 1`` (``"0"`` and negatives are rejected)."""
    return _integer(text, 1, "an integer >= 1")


def nonnegative_int(text: str) -> int:
    """argparse type for an integer ``>= 0`` (seeds, warm-up steps, ranges that may be 0)."""
    return _integer(text, 0, "an integer >= 0")
