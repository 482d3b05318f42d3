"""Compiled work in chunks of bounded wall time: Ctrl-C, progress and a notice for long runs.

Compiled code does not look at signals, so :func:`nasch.simulate.simulate` and
:func:`~nasch.simulate.spacetime` call the driver many times on consecutive stretches of the
same step sequence (the results do not depend on where the calls cut it), each sized by the
rate the previous one measured. Python handles Ctrl-C and moves the progress bar between
calls.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numba

from ._compiling import compile_notice
from ._extras import require
from .params import check_int

__all__ = [
    "CHUNK_SECONDS",
    "FIRST_CHUNK_WORK",
    "LONG_RUN_SECONDS",
    "SIMULATION_KERNELS",
    "check_threads",
    "numba_threads",
    "paced",
    "warm_then_measure",
]

#: Wall time aimed at per call of the compiled driver. Compiled code does not look at
#: signals, so Python sees Ctrl-C only between calls: this bounds the delay of an interrupt
#: and the time between updates of the progress bar. A call costs about half a step besides
#: its steps (it copies the configurations in and out; 0.5 ms for four rings of 2·10^5 cars
#: on two threads), i.e. about 0.1 % of a chunk of this length.
CHUNK_SECONDS = 0.5

#: Work (car and cell updates per step, times steps) of the first chunk, which measures
#: the rate: about 10^-3 s.
FIRST_CHUNK_WORK = 10**6

#: What a first run compiles, and its CPU seconds (measured: docs/simulation.md).
SIMULATION_KERNELS = ("the simulation kernels", 10.0)

#: A run estimated to take longer than this is announced first (:func:`_announce`).
LONG_RUN_SECONDS = 10.0

# The notice belongs to simulate() and spacetime(), whose logger users know.
_log = logging.getLogger("nasch.simulate")


def check_threads(threads: object) -> int | None:
    """Return ``threads`` as given, checked.

    Parameters
    ----------
    threads : int or None
        The thread count; ``None`` means numba's current count.

    Returns
    -------
    int or None
        ``None``, or an int in 1..the threads numba was started with
        (``NUMBA_NUM_THREADS``).

    Raises
    ------
    ParameterError
        If ``threads`` is not such an int (nor ``None``).
    """
    if threads is None:
        return None
    return check_int("threads", threads, low=1, high=numba.config.NUMBA_NUM_THREADS)


@contextmanager
def numba_threads(threads: int | None) -> Iterator[None]:
    """Set numba's thread count to ``threads`` inside the block, and restore it after.

    The count is restored also on an interrupt.

    Parameters
    ----------
    threads : int or None
        The thread count inside the block; ``None`` leaves it as it is.

    Yields
    ------
    None
        Control to the block.
    """
    old = numba.get_num_threads()
    try:
        if threads is not None:
            numba.set_num_threads(threads)
        yield
    finally:
        numba.set_num_threads(old)


def warm_then_measure(
    run: Callable[[int, int, int], None],
    warmup: int,
    steps: int,
    *,
    threads: int | None,
    updates: int,
    work: int,
    progress: bool = False,
    kernels: tuple[str, float] = SIMULATION_KERNELS,
) -> None:
    """Run a driver's warm-up, then its measurement, each :func:`paced`, on ``threads`` threads.

    Parameters
    ----------
    run : callable
        ``run(n, t0, t1)`` is the driver's call: ``n`` unmeasured steps, or (``n = 0``) the
        measured steps ``t0 .. t1 - 1``.
    warmup : int
        Unmeasured steps, run first.
    steps : int
        Measured steps.
    threads : int or None
        The thread count of numba for the run (:func:`numba_threads`); ``None`` leaves it.
    updates : int
        As for :func:`paced`.
    work : int
        As for :func:`paced`.
    progress : bool
        As for :func:`paced`.
    kernels : tuple of (str, float)
        As for :func:`paced`.
    """
    with numba_threads(threads):
        paced(
            [
                ("warm-up", warmup, lambda t, n: run(n, 0, 0)),
                ("measurement", steps, lambda t, n: run(0, t, t + n)),
            ],
            updates=updates,
            work=work,
            progress=progress,
            kernels=kernels,
        )


def paced(
    phases,
    *,
    updates: int,
    work: int,
    progress: bool = False,
    kernels: tuple[str, float] = SIMULATION_KERNELS,
) -> None:
    """Run ``phases``, ``(name, steps, call)``, as calls ``call(t, n)`` of ``n`` whole steps.

    ``call(t, n)`` advances steps ``t .. t + n - 1`` of its phase. The first call covers
    about :data:`FIRST_CHUNK_WORK` (``work`` per step; it also compiles the kernel if
    needed); each later one about :data:`CHUNK_SECONDS` at the rate the previous call
    measured (at most 1024 times the previous size, in case a call was too short to time);
    a remainder of up to two chunks is one call (at most about 1 s), which keeps short runs
    at two or three calls. A new phase may cost more per step (the measurement samples
    observables), so its first call is a quarter of the size.
    The calls cut one sequence of steps, so the result does not depend on where they cut.
    After the first call from the second on (the first one's time may include compiling)
    that lasts a quarter of a chunk, long enough for the per-call cost not to matter, a run
    expected to last longer than :data:`LONG_RUN_SECONDS` is announced, with ``updates``
    car-updates per step, and the progress bar starts (after the notice, so that the notice
    does not cut through the bar's line). A compilation of the kernels (a cache miss) is
    announced (:func:`nasch._compiling.compile_notice` with ``kernels``, what is compiled
    and its expected seconds); it happens in the first call, so neither the rate nor the
    progress bar count it.

    Parameters
    ----------
    phases : sequence of (str, int, callable)
        The phases in turn: a name (for the notice), a number of steps, and
        ``call(t, n)``.
    updates : int
        Car-updates per step, for the long-run notice.
    work : int
        Car and cell updates per step, which sizes the first call.
    progress : bool
        Show a progress bar (needs tqdm, checked before the first step) once the run has
        shown itself to be long.
    kernels : tuple of (str, float)
        What a cache miss compiles and its expected CPU seconds, for the compile notice.

    Raises
    ------
    MissingExtraError
        If ``progress`` is true and tqdm is not installed.
    """
    if progress:
        # Checked before the first step: the bar starts only once a run has shown itself to
        # be long, and a missing tqdm then would throw away the steps already done.
        require("progress=True", "tqdm")
    total = sum(steps for _, steps, _ in phases)
    size = max(1, FIRST_CHUNK_WORK // max(1, work))
    done = calls = 0
    bar = None
    timed = False
    try:
        with compile_notice(*kernels):
            for _, steps, call in phases:
                if calls:
                    size = max(1, size // 4)
                t = 0
                while t < steps:
                    n = steps - t if steps - t <= 2 * size else size
                    tic = time.perf_counter()
                    call(t, n)
                    seconds = time.perf_counter() - tic
                    t += n
                    done += n
                    calls += 1
                    rate = n / max(seconds, 1e-9)  # steps per second
                    size = max(1, int(min(1024 * size, rate * CHUNK_SECONDS)))
                    if bar is not None:
                        bar.update(n)
                    elif not timed and calls >= 2 and seconds >= CHUNK_SECONDS / 4:
                        timed = True
                        if (total - done) / rate > LONG_RUN_SECONDS:
                            _announce(phases, updates, rate)
                        if progress:
                            # Optional (the `all` extra): only a run with a progress bar
                            # needs it, and require() checked for it at the start.
                            from tqdm import tqdm

                            bar = tqdm(total=total, initial=done, unit="step", leave=False)
    finally:
        if bar is not None:
            bar.close()


def _announce(phases, updates: int, rate: float) -> None:
    """Log one line: each phase's car-updates, the time they take, the options that set them."""
    parts = [
        f"{name} {steps * updates:.3g} car-updates ({steps} steps x {updates})"
        for name, steps, _ in phases
    ]
    seconds = sum(steps for _, steps, _ in phases) / rate
    _log.warning(
        "long run: %s, about %s at %.3g car-updates/s; --warmup, --steps and --length change "
        "them (warmup, steps, length in Python)",
        ", ".join(parts),
        _duration(seconds),
        rate * updates,
    )


def _duration(seconds: float) -> str:
    for unit, size in (("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.0f} s"
