"""Timings of the exact stationary states (the issue's two targets, and a few more).

Run: ``python benchmarks/bench_exact.py``. Prints one line per case: parameters, wall time,
state counts, residual and flow.
"""

from __future__ import annotations

import time

from nasch.exact import exact_stationary
from nasch.exact.ring_vmax1 import ring_vmax1


def bench_enumeration(vmax: int, p: float, length: int, cars: int) -> None:
    """Time the exact enumeration of one ring and print its size, residual and flow."""
    r = exact_stationary(vmax, p, length=length, cars=cars)
    print(
        f"enumeration vmax={vmax} p={p} L={length} N={cars}: {r.seconds:.2f} s, "
        f"{r.states} states up to translation, recurrent class {r.recurrent_states} "
        f"({r.recurrent_configurations} configurations), residual {r.residual:.1e}, "
        f"flow {r.flow:.12f}"
    )


def bench_closed_form(p: float, length: int, cars: int, fraction: bool) -> None:
    """Time the vmax=1 closed form of one ring (floats or exact fractions) and print it."""
    start = time.perf_counter()
    r = ring_vmax1(p, length=length, cars=cars, fraction=fraction)
    seconds = time.perf_counter() - start
    kind = "Fraction" if fraction else "float"
    print(
        f"closed form vmax=1 p={p} L={length} N={cars} ({kind}): {seconds:.3f} s, "
        f"flow {float(r.flow):.15f}"
    )


def main() -> None:
    """Print the figures of the benchmark."""
    bench_enumeration(2, 0.5, 14, 7)  # target: < 30 s
    bench_closed_form(0.5, 10_000, 5_000, fraction=False)  # target: < 1 s
    bench_closed_form(0.5, 10_000, 5_000, fraction=True)
    bench_enumeration(3, 0.5, 14, 5)
    bench_enumeration(2, 0.5, 16, 8)


if __name__ == "__main__":
    main()
