"""Wall times of the analytical theories: 50-density fundamental diagrams on one core.

Prints, per method: the time to build W (first enumeration, into an empty cache directory,
and the cached reload), the time of the whole fundamental diagram, the largest residual and
the number of solver iterations. Run with ``python benchmarks/bench_theory.py [--quick]``.
BLAS is limited to one thread so the numbers are one-core numbers.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import importlib  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from nasch.theory import _windows, cluster  # noqa: E402
from nasch.theory._cluster_system import cluster_system  # noqa: E402

DENSITIES = np.linspace(0.02, 0.98, 50)
#: (vmax, n, budget in seconds from the issue, or None where "minutes are fine").
CASES = [(2, 3, 2.0), (2, 5, 20.0), (2, 6, 60.0), (2, 7, None), (2, 8, None), (3, 3, None)]
CASES += [(3, 4, None)]


def bench_cluster(vmax: int, n: int, p: float) -> dict[str, float]:
    """Time the n-cluster approximation over a density grid; return its figures."""
    _windows.transition_entries.cache_clear()
    cluster_system.cache_clear()
    t0 = time.perf_counter()
    _windows.transition_entries(n, vmax, "R2341")  # enumerate (empty cache dir) and store
    t1 = time.perf_counter()
    _windows.transition_entries.cache_clear()
    _windows.transition_entries(n, vmax, "R2341")  # reload from disk
    t2 = time.perf_counter()
    results = cluster(vmax, p, DENSITIES, n=n)
    t3 = time.perf_counter()
    flows = np.array([r.flow for r in results])
    return {
        "build_s": t1 - t0,
        "load_s": t2 - t1,
        "diagram_s": t3 - t2,
        "residual": max(r.residual for r in results),
        "iterations": sum(r.iterations for r in results),
        "max_flow": float(flows.max()),
        "states": cluster_system(n, vmax, "R2341", p).states.size,
    }


def bench_other(name: str, vmax: int, p: float) -> str:
    """Time one other theory over a density grid; return its line of figures."""
    try:
        module = importlib.import_module("nasch.theory")
        method = getattr(module, name)
    except (ImportError, AttributeError):
        return f"{name:>10s} vmax={vmax}: not available"
    method(vmax, p, 0.3)  # compile / import once
    t0 = time.perf_counter()
    results = method(vmax, p, DENSITIES)
    dt = time.perf_counter() - t0
    res = max(r.residual for r in results)
    return f"{name:>10s} vmax={vmax}: {dt:8.3f} s  residual {res:.1e}"


def bench_law(p: float, p0: float) -> None:
    """Time VDR (p_0 = p0, the others p) against NaSch at p: MF and n = 3, 5 at vmax = 2.

    Ordering R2341. The law's W is weighted from its own per-state counts (built once, not
    timed here).
    """
    from nasch.theory import mean_field

    vdr = (p0, p, p)
    print(f"braking law, vmax=2, 50 densities in [0.02, 0.98]: NaSch p={p} vs VDR p={vdr}")
    for label, run in (
        ("mean_field", lambda law: mean_field(2, law, DENSITIES)),
        ("cluster n=3", lambda law: cluster(2, law, DENSITIES, n=3)),
        ("cluster n=5", lambda law: cluster(2, law, DENSITIES, n=5)),
    ):
        times = []
        for law in (p, vdr):
            run(law)  # W, cluster system and compilation once
            cluster_system.cache_clear()  # time the system's construction from cached W too
            t0 = time.perf_counter()
            results = run(law)
            times.append((time.perf_counter() - t0, max(r.residual for r in results)))
        (tn, rn), (tv, rv) = times
        print(f"{label:>12s}: NaSch {tn:7.3f} s (residual {rn:.0e})  VDR {tv:7.3f} s "
              f"(residual {rv:.0e})")  # fmt: skip


#: COMF diagrams: (label, vmax, braking law, densities, budget in seconds from the issue).
COMF_CASES = [
    ("NaSch 0.5", 5, 0.5, DENSITIES, 5.0),
    ("NaSch 0.1", 5, 0.1, DENSITIES, 5.0),
    ("NaSch 0.5", 5, 0.5, np.linspace(0.005, 0.02, 10), None),
    ("VDR 0.5/0.1", 5, (0.5,) + (0.1,) * 5, DENSITIES, None),
    ("cruise 0.5", 5, (0.5,) * 5 + (0.0,), np.linspace(0.2, 0.98, 40), None),
    # The report's VDR hysteresis curve (Barlovic et al.: p0 = 0.5, p = 0.01).
    ("VDR 0.5/0.01", 5, (0.5,) + (0.01,) * 5, np.linspace(0.002, 0.25, 122), None),
]


def bench_comf() -> None:
    """COMF diagrams at vmax = 5 (the issue's budget: 50 densities in under 5 s).

    Measured on the 2-core machine under load (docs/theory.md, "Speed"): NaSch p = 0.5
    2.5 s (29 s with the truncated chain, in one process), p = 0.1 2.6 s (the truncated
    chain failed at c = 0.02 on round-off), c = 0.005..0.02 2.5 s, VDR 3.6 s, cruise 1.7 s.
    """
    from nasch.theory import comf

    comf(5, 0.5, 0.3)  # imports
    for label, vmax, law, densities, budget in COMF_CASES:
        t0 = time.perf_counter()
        results = comf(vmax, law, densities)
        dt = time.perf_counter() - t0
        res = max(r.residual for r in results)
        span = f"{len(densities)} densities {densities[0]:g}..{densities[-1]:g}"
        limit = f"  budget {budget:g} s: {'met' if dt < budget else 'MISSED'}" if budget else ""
        print(f"      comf vmax={vmax} {label:11s} {span}: {dt:7.3f} s  residual {res:.1e}{limit}")


def main() -> None:
    """Print the figures of the benchmark."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--p", type=float, default=0.5)
    parser.add_argument("--quick", action="store_true", help="only the cases with a budget")
    parser.add_argument(
        "--law", action="store_true", help="only VDR (p0 = --p0) against NaSch at vmax = 2"
    )
    parser.add_argument("--p0", type=float, default=0.5, help="p_0 of the VDR law (--law)")
    parser.add_argument("--comf", action="store_true", help="only the COMF diagrams")
    args = parser.parse_args()
    if args.comf:
        bench_comf()
        return
    if args.law:
        with tempfile.TemporaryDirectory() as tmp:
            os.environ["NASCH_CACHE_DIR"] = tmp
            bench_law(args.p, args.p0)
        return
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["NASCH_CACHE_DIR"] = tmp
        cluster(2, args.p, 0.3, n=2)  # load numba-compiled enumeration once
        print(f"n-cluster (R2341), 50 densities in [0.02, 0.98], p={args.p}, one core")
        print(" vmax  n  states  build W  load W  diagram  budget  max residual  iters  max flow")
        for vmax, n, budget in CASES:
            if args.quick and budget is None:
                continue
            r = bench_cluster(vmax, n, args.p)
            limit = f"{budget:5.0f} s" if budget else "   -   "
            print(
                f" {vmax:4d} {n:2d} {r['states']:7d} {r['build_s']:7.2f}s {r['load_s']:6.2f}s "
                f"{r['diagram_s']:7.2f}s {limit} {r['residual']:12.1e} {r['iterations']:6d} "
                f"{r['max_flow']:9.5f}",
                flush=True,
            )
    for name in ("mean_field", "comf"):
        for vmax in (2, 5):
            print(bench_other(name, vmax, args.p))
    bench_comf()


if __name__ == "__main__":
    main()
