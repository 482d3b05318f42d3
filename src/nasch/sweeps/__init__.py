"""Sweeps: grids of simulation or theory points, run serially or on Dask, cached, resumable.

A sweep is a list of :class:`Point` (kind, vmax, p, density, options). :func:`run_sweep`
computes each point once (the theory points of one curve together, so that the method
warm-starts along the densities) (with a seed derived from the base seed and the point, so the
result does not depend on where it ran), stores every finished point atomically in a cache
directory as soon as it completes, and returns a tidy :class:`pandas.DataFrame`.

Examples
--------
>>> from nasch.sweeps import grid, run_sweep
>>> table = run_sweep(grid("mf", 1, 0.5, [0.2, 0.5]), client="serial", progress=False)
>>> list(table["density"])
[0.2, 0.5]
"""

from __future__ import annotations

from .._extras import needs_extra

# A sweep's table is a pandas DataFrame: without the extra, importing this package names the
# extra to install rather than ending in "No module named 'pandas'".
with needs_extra("nasch.sweeps"):
    from ._cache import PointCache, atomic_write
    from ._correlation import XI_ENV
    from ._evaluate import MAX_ARRAY, evaluate_point, flatten_result, safe_evaluate
    from ._kinds import P1_EXHAUSTIVE_KIND, XI_KIND
    from ._points import Point, grid, law_label, point_seed
    from ._run import (
        ClientHandle,
        ClusterLost,
        SchedulerUnreachable,
        compute_point,
        compute_task,
        open_client,
        run_sweep,
    )

__all__ = [
    "MAX_ARRAY",
    "P1_EXHAUSTIVE_KIND",
    "XI_ENV",
    "XI_KIND",
    "ClientHandle",
    "ClusterLost",
    "Point",
    "PointCache",
    "SchedulerUnreachable",
    "atomic_write",
    "compute_point",
    "compute_task",
    "evaluate_point",
    "flatten_result",
    "grid",
    "law_label",
    "open_client",
    "point_seed",
    "run_sweep",
    "safe_evaluate",
]
