"""The default point function: run one simulation or one theory and flatten its result.

A row is a flat dict of plain values, so that a sweep is a tidy table: one column per
scalar (``flow``, ``flow_stderr``), one column per array entry (``g_0``, ``g_0_stderr``,
``headway_3``, ``cluster3_011``, ``jam_size_2``; jam sizes are indexed by the jam length
``n >= 1``). Long distributions are cut at :data:`MAX_ARRAY` entries.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..params import ParameterError
from ._points import Point

__all__ = ["MAX_ARRAY", "evaluate_point", "flatten_result", "safe_evaluate"]

#: Entries kept of a headway or jam-size distribution (the paper's figures show n <= 20).
MAX_ARRAY = 64

#: Result attribute -> column stem. ``jam_sizes`` start at n = 1, the others at 0.
_ARRAYS = {
    "g": "g",
    "velocity_distribution": "velocity",
    "headway_distribution": "headway",
    "jam_sizes": "jam_size",
}
_SCALARS = ("flow", "mean_velocity", "correlation_length", "residual", "iterations")

_SIM_OPTIONS = ("length", "cars", "steps", "warmup", "replicas", "init", "ordering", "observables")


def _plain(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    return x


def _put(row: dict[str, Any], stem: str, value: Any, stderr: Any, offset: int) -> None:
    if value is None:
        return
    if np.ndim(value) == 0:
        row[stem] = float(value)
        if stderr is not None:
            row[f"{stem}_stderr"] = float(stderr)
        return
    values = np.asarray(value, dtype=float).ravel()[:MAX_ARRAY]
    errors = None if stderr is None else np.asarray(stderr, dtype=float).ravel()[:MAX_ARRAY]
    for i, v in enumerate(values):
        row[f"{stem}_{i + offset}"] = float(v)
        if errors is not None:
            row[f"{stem}_{i + offset}_stderr"] = float(errors[i])


def flatten_result(result: Any) -> dict[str, Any]:
    """Flatten a ``SimulationResult`` (fields are ``Estimate``) or a ``TheoryResult``
    (fields are floats and arrays) into a row of plain values; missing fields are skipped."""
    row: dict[str, Any] = {}
    names = [*_SCALARS, *_ARRAYS]
    for name in names:
        field = getattr(result, name, None)
        if field is None:
            continue
        if hasattr(field, "stderr"):
            value, stderr = field.value, field.stderr
        else:
            value, stderr = field, None
        if name == "iterations":
            row[name] = int(value)
            continue
        stem = _ARRAYS.get(name, name)
        _put(row, stem, value, stderr, 1 if name == "jam_sizes" else 0)
    # Stationarity check of a simulation: first vs second half in standard errors, and its
    # warnings, so that a table shows which points had not relaxed.
    drift = getattr(result, "drift", None)
    if isinstance(drift, dict):
        for name, value in drift.items():
            row[f"drift_{name}"] = float(value)
    warnings = getattr(result, "warnings", None)
    if warnings:
        row["warnings"] = "; ".join(str(w) for w in warnings)
    occupation = getattr(result, "cluster3_occupation", None)
    if occupation:
        for config, est in sorted(occupation.items()):
            stderr = getattr(est, "stderr", None)
            _put(row, f"cluster3_{config}", getattr(est, "value", est), stderr, 0)
    return row


def evaluate_point(point: Point, seed: int) -> dict[str, Any]:
    """Compute one point and return its flattened result.

    ``kind == "simulate"``: :func:`nasch.simulate.simulate` with the point's options
    (``length``, ``steps``, ``warmup``, ``replicas``, ``init``, ``ordering``, ...) and the
    point's ``seed``. Any other kind: the theory method of that name
    (:func:`nasch.theory.get_method`) with the point's options as keywords (``n``,
    ``ordering``, ...); ``seed`` is not used.
    """
    options = dict(point.options)
    if point.kind == "simulate":
        from ..simulate import simulate

        unknown = set(options) - set(_SIM_OPTIONS)
        if unknown:
            raise ParameterError(
                f"simulate point option must be one of {', '.join(_SIM_OPTIONS)}, "
                f"got {sorted(unknown)}"
            )
        if "observables" in options and isinstance(options["observables"], tuple):
            options["observables"] = list(options["observables"])
        if "cars" not in options:
            options["density"] = point.density
        result = simulate(point.vmax, point.p, seed=seed, **options)
    else:
        from ..theory import get_method

        result = get_method(point.kind)(point.vmax, point.p, point.density, **options)
    row = flatten_result(result)
    params = getattr(result, "params", None)
    if params is not None and hasattr(params, "density"):
        row["density_used"] = float(params.density)
    return {k: _plain(v) for k, v in row.items()}


def safe_evaluate(point: Point, seed: int) -> dict[str, Any]:
    """:func:`evaluate_point`, but a failure becomes a row ``{"error": "Type: message"}``
    instead of an exception, so one unsolvable point does not stop a whole report. Such
    rows are never cached."""
    try:
        return evaluate_point(point, seed)
    except Exception as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
