"""Car-updates per second of the NaSch kernel (length 10^6, vmax 5, p 0.25, c 0.2 and 0.5).

Prints, per density: the bare update (R1-R4 with one fresh 32-bit random number per car and
step, no observables) on one thread and on all threads (one replica per thread), the same
with the default observables of ``nasch simulate`` (via :func:`nasch.simulate.simulate`
with ``warmup=0``, so only measured steps are timed), and a straightforward vectorised NumPy
implementation of the same rules with the ratio. Compilation is excluded (one untimed call
first; the kernels are cached on disk). Each figure is the best of ``--repeat`` timings, since
other load on the machine can only slow a run down.

Run: ``python benchmarks/bench_kernel.py [--steps N]``.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from nasch._driver import run_replicas
from nasch._kernels import MODE_RANDOM
from nasch._rng import brake_threshold, seed_lanes
from nasch.simulate import simulate

LENGTH, VMAX, P = 10**6, 5, 0.25
REPEAT = 3


def _best(run) -> float:
    """Shortest of ``REPEAT`` wall-clock timings of ``run()`` (other load only adds time)."""
    times = []
    for _ in range(REPEAT):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return min(times)


def _start(cars: int, replicas: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    pos = np.stack(
        [np.sort(rng.choice(LENGTH, size=cars, replace=False)) for _ in range(replicas)]
    ).astype(np.int32)
    vel = np.zeros_like(pos)
    states = np.stack([seed_lanes(s) for s in np.random.SeedSequence(seed).spawn(replicas)])
    return pos, vel, states


def bare(cars: int, steps: int, threads: int) -> float:
    """Car-updates/s of warm-up steps (the update alone), one replica per thread."""
    numba.set_num_threads(threads)
    pos, vel, states = _start(cars, threads)
    z = np.zeros((threads, 1, 1), dtype=np.int64)
    z4 = np.zeros((threads, 1, 1, 1), dtype=np.int64)
    zr = np.zeros((threads, 1), dtype=np.int64)
    last = np.full(threads, -1, dtype=np.int64)

    def go(n):
        run_replicas(
            pos, vel, states, last, LENGTH, VMAX, MODE_RANDOM, brake_threshold(P), n, 0, 0,
            1, 1, zr, z4, zr, zr, z, z, z, zr, z, z, False, 0, 1, False, False,
        )  # fmt: skip

    go(1)
    return cars * steps * threads / _best(lambda: go(steps))


def with_observables(cars: int, steps: int, threads: int) -> float:
    """Car-updates/s of ``simulate`` with its default observables, measured steps only."""
    kw = dict(length=LENGTH, cars=cars, warmup=0, replicas=threads, threads=threads, seed=1)
    simulate(VMAX, P, steps=2, **kw)
    return cars * steps * threads / _best(lambda: simulate(VMAX, P, steps=steps, **kw))


def numpy_baseline(cars: int, steps: int) -> float:
    """A straightforward vectorised NumPy implementation of R1-R4 on car arrays."""
    rng = np.random.default_rng(1)
    pos = np.sort(rng.choice(LENGTH, size=cars, replace=False))
    vel = np.zeros(cars, dtype=np.int64)

    def run():
        nonlocal pos, vel
        for _ in range(steps):
            gap = (np.roll(pos, -1) - pos - 1) % LENGTH
            vel = np.minimum(np.minimum(vel + 1, VMAX), gap)
            vel = np.where((rng.random(cars) < P) & (vel > 0), vel - 1, vel)
            pos = (pos + vel) % LENGTH

    return cars * steps / _best(run)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="timed steps per figure")
    parser.add_argument("--repeat", type=int, default=3, help="timings per figure (best kept)")
    args = parser.parse_args()
    global REPEAT
    REPEAT = args.repeat
    every = numba.config.NUMBA_NUM_THREADS
    print(f"length={LENGTH} vmax={VMAX} p={P}; threads available: {every}")
    print(f"{'density':>7} {'what':<28} {'threads':>7} {'car-updates/s':>14}")
    for c in (0.2, 0.5):
        cars = int(c * LENGTH)
        rows = []
        for threads in sorted({1, every}):
            rows.append(("bare update", threads, bare(cars, args.steps, threads)))
        for threads in sorted({1, every}):
            rate = with_observables(cars, args.steps, threads)
            rows.append(("default observables", threads, rate))
        ref = numpy_baseline(cars, max(args.steps // 20, 5))
        rows.append(("NumPy baseline", 1, ref))
        for what, threads, rate in rows:
            print(f"{c:>7} {what:<28} {threads:>7} {rate:>14.3e}")
        one = rows[0][2]
        print(f"{c:>7} {'bare / NumPy':<28} {'':>7} {one / ref:>14.1f}")
        if every > 1:
            print(f"{c:>7} {'bare, all threads / one':<28} {'':>7} {rows[1][2] / one:>14.2f}")
            print(f"{c:>7} {'observables, all / one':<28} {'':>7} {rows[3][2] / rows[2][2]:>14.2f}")
        print(f"{c:>7} {'observables / bare (1 thr)':<28} {'':>7} {rows[2][2] / one:>14.2f}")


if __name__ == "__main__":
    main()
