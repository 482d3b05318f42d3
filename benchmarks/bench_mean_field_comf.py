"""Timings of the non-cluster theories: a 50-density fundamental diagram each.

Run: ``python benchmarks/bench_mean_field_comf.py``. Prints method, vmax, p, wall time and the
largest residual. Targets: MF (any vmax) and COMF (vmax = 2) under 1 s for the 50 densities;
the wall-clock checks live here, not in the test suite, because they depend on the load.
"""

from __future__ import annotations

import time

import numpy as np

from nasch.theory import comf, exact_vmax1, mean_field, paradisical_mean_field

DENSITIES = np.linspace(0.02, 0.98, 50)


def bench(name, func, vmax: int, p: float, target: float | None = None) -> None:
    """Time one theory over a density grid and print its wall time and residual."""
    start = time.perf_counter()
    results = func(vmax, p, DENSITIES)
    seconds = time.perf_counter() - start
    residual = max(r.residual for r in results)
    note = (
        ""
        if target is None
        else f"  (target < {target:g} s: {'met' if seconds < target else 'MISSED'})"
    )
    print(f"{name:6s} vmax={vmax} p={p}: {seconds:7.3f} s, max residual {residual:.1e}{note}")


def main() -> None:
    """Print the figures of the benchmark."""
    for vmax in (1, 2, 5):
        bench("mf", mean_field, vmax, 0.5, target=1.0)
    bench("exact", exact_vmax1, 1, 0.5)
    for vmax in (1, 2, 3, 5):
        bench("pmf", paradisical_mean_field, vmax, 0.5)
    for p in (0.1, 0.5, 0.9):
        bench("comf", comf, 2, p, target=1.0)
    for vmax in (1, 3, 4):
        bench("comf", comf, vmax, 0.5)


if __name__ == "__main__":
    main()
