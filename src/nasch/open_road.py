"""Monte Carlo simulation of an open road: validate once, allocate, run the driver, wrap.

:func:`simulate_open_road` is the open-boundary counterpart of :func:`nasch.simulate.simulate`:
independent replicas (each with its own random stream spawned from one
:class:`numpy.random.SeedSequence`, bit-identical for any thread count), a warm-up, a
measurement in blocks and a drift check, with every number an
:class:`~nasch.estimates.Estimate`. The update rule at the entrance and the exit is that of
:mod:`nasch.engine.open_road` (``docs/simulation.md``, "Open roads").

Every road starts empty. ``warmup=None`` means ``max(10000, 4 * length)``: a density
perturbation crosses the road at a speed of order one cell per step in the low- and
high-density phases, so a few road lengths relax them; in the maximal-current phase the
relaxation grows faster (as ``length**1.5``), which the drift check reports.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._limits import check_memory
from ._pacing import warm_then_measure
from ._run_options import RunOptions
from ._schemes import check_update
from .engine.backend import get_backend
from .engine.open_road import OpenPlan, allocate_open_counters, empty_roads, road_cars
from .engine.rng import seed_lanes
from .engine.update import make_rule
from .observables.open_road import OpenRoadResult
from .params import check_int
from .road import RoadParams
from .simulate import HIST_MAX, MAX_VMAX

__all__ = ["OpenRoadResult", "simulate_open_road"]


def simulate_open_road(
    vmax: int,
    p: float | Sequence[float],
    *,
    alpha: float,
    beta: float,
    length: int,
    steps: int = 20000,
    warmup: int | None = None,
    replicas: int = 4,
    seed: int | None = None,
    sample_every: int = 10,
    blocks: int | None = None,
    threads: int | None = None,
    progress: bool = False,
    update: str = "parallel",
    backend: str = "cpu",
) -> OpenRoadResult:
    """Simulate the NaSch model on an open road and estimate its stationary observables.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``1 <= vmax <= MAX_VMAX``.
    p : float or sequence of float
        Braking probability, in [0, 1], or a braking law ``p_0..p_vmax``: a car brakes with
        ``p_v`` of its velocity at the start of the step (``vmax`` for a car that entered
        in the previous step). A constant law runs exactly as its one number.
    alpha, beta : float
        Entrance and exit probabilities per step, in [0, 1].
    length : int
        Cells of the road, ``>= vmax + 1``.
    steps, warmup, replicas, seed, sample_every, blocks, threads, progress
        As for :func:`nasch.simulate.simulate`; ``warmup=None``: ``max(10000, 4 * length)``.
        The current and the mean density use every step, the profiles every
        ``sample_every``-th.
    update : str
        ``"parallel"`` (the paper's rule) or ``"random-sequential"``: each step ``length + 1``
        elementary updates of a site drawn at random, the entrance or a cell
        (:mod:`nasch.engine.open_road`; at ``vmax = 1`` the continuous-time TASEP).
    backend : str
        The engine that runs the replicas, as for :func:`nasch.simulate.simulate`.

    Returns
    -------
    OpenRoadResult
        The current, densities and profiles as estimates, with the run's parameters.

    Raises
    ------
    ParameterError
        Bad parameters or options (``vmax`` above ``MAX_VMAX``, ``length <= vmax``, a
        probability outside [0, 1], ...), or replicas beyond the machine's memory.

    References
    ----------
    vmax = 1: J. de Gier and B. Nienhuis, Phys. Rev. E 59, 4899 (1999); M. R. Evans,
    N. Rajewsky and E. R. Speer, J. Stat. Phys. 95, 45 (1999).

    Examples
    --------
    >>> r = simulate_open_road(1, 0.25, alpha=0.3, beta=0.6, length=40, steps=4000,
    ...                        warmup=1000, seed=1)
    >>> round(r.current.value, 1)
    0.2
    """
    params = RoadParams(vmax=vmax, p=p, length=length, alpha=alpha, beta=beta)
    update = check_update(update)
    options = RunOptions(
        steps=steps,
        warmup=warmup,
        replicas=replicas,
        sample_every=sample_every,
        blocks=blocks,
        threads=threads,
        seed=seed,
        progress=progress,
        backend=backend,
    )
    return _simulate_open_road(params, options, update)


def _simulate_open_road(params: RoadParams, options: RunOptions, update: str) -> OpenRoadResult:
    """Run :func:`simulate_open_road` on validated ``params`` and ``options``."""
    check_int("vmax", params.vmax, low=1, high=MAX_VMAX)
    run_open = get_backend(options.backend).run_open
    L = params.length
    warmup = options.warmup_or(max(10000, 4 * L))
    replicas, blocks, steps = options.replicas, options.blocks, options.steps
    # Per replica: two int32 buffers of road_capacity (about 2L) slots, two int64 profiles
    # per block (doubled for the estimates) and the headway histogram; per thread four int32
    # scratch buffers.
    check_memory(
        f"replicas={replicas} of an open road of length={L}",
        replicas * (16.0 * L + 32.0 * blocks * (L + HIST_MAX) + 1024) + 16.0 * 24 * L,
    )
    # The road starts empty: no stream for a start, each replica's child seeds its lanes.
    streams = options.streams(starts=False)
    config = empty_roads(np.stack([seed_lanes(s) for s in streams.lanes]), L)
    counters = allocate_open_counters(replicas, blocks, L, HIST_MAX)
    plan = OpenPlan(steps=steps, every=options.sample_every)
    rule = make_rule(params, update, alpha=params.alpha, beta=params.beta)
    warm_then_measure(
        lambda n, t0, t1: run_open(config, rule, plan, counters, n, t0, t1),
        warmup,
        steps,
        threads=options.threads,
        updates=replicas * L,
        work=replicas * 2 * L,
        progress=options.progress,
        kernels=("the open-road kernels", 10.0),
    )
    return OpenRoadResult.from_counts(
        params,
        counters,
        steps=steps,
        warmup=warmup,
        replicas=replicas,
        seed=streams.root.entropy,
        sample_every=options.sample_every,
        final_positions=[road_cars(config, r)[0].astype(np.int64) for r in range(replicas)],
        update=update,
    )
