"""Monte Carlo simulation of the NaSch model: validate once, allocate, run the kernel, wrap.

:func:`simulate` runs independent replicas of a ring in parallel (one thread per replica,
each with its own random stream spawned from one :class:`numpy.random.SeedSequence`), warms
them up, measures the observables inside the compiled kernel and returns a
:class:`~nasch.observables.result.SimulationResult` whose every number is an
:class:`~nasch.estimates.Estimate`. :func:`spacetime` records a space-time diagram.

Defaults and why
----------------
``steps=20000`` and ``replicas=4``: four independent streams give a standard error from
independent samples (no autocorrelation assumption), and 2·10^4 steps put the flow error
near 10^-4 at ``length=10^4``. ``warmup=None`` means ``max(10000, 2 * length)``: from a
random start the NaSch model relaxes on a time that grows with the ring (density waves and
jams have to travel around it; near the flow maximum and for p near 0 or 1 a fixed 10^4 steps
biases the flow by a few 10^-4 at length 2·10^4), so the warm-up grows with the length. Every
result carries a drift check (first half of the measurement against the second, in standard
errors) and a warning when it exceeds :data:`DRIFT_LIMIT`; a warning means: warm up longer.

Both functions run the compiled kernel in chunks of whole steps of about 0.5 s each
(:func:`nasch._pacing.paced`): compiled code does not look at signals, so this bounds how
long Ctrl-C waits. The chunks cut one sequence of steps and do not change any result.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numba
import numpy as np

from ._limits import check_memory
from ._pacing import paced, warm_then_measure
from ._run_options import RunOptions, Streams
from ._schemes import UPDATES, check_update
from .engine import Config, Counts, get_backend, make_rule, seed_lanes
from .lattice import INITS, initial_configuration, parse_configuration
from .observables import OBSERVABLES, check_observables
from .observables.result import DRIFT_LIMIT, SimulationResult
from .params import ParameterError, Params, check_int, check_ordering

__all__ = ["DRIFT_LIMIT", "UPDATES", "SimulationResult", "make_params", "simulate", "spacetime"]

#: Histograms (gaps, jam sizes, distances, time headways) keep values up to this; their last
#: bin counts larger values too when the ring allows larger ones.
HIST_MAX = 4096

#: Largest vmax of the simulator (its velocity-resolved arrays have vmax + 1 entries).
MAX_VMAX = 2**16

#: The kernels hold positions and velocities as int32: lengths and start velocities stay
#: below this, so that a step's sums (a position plus a velocity, ``v + 1``) cannot wrap.
INT32_BOUND = 2**31 - 64


def check_int32(params: Params, init: str) -> None:
    """Refuse a ring whose cells or start velocities (``init``) the int32 kernels cannot hold.

    Only ``"random-velocities"`` starts cars at up to ``vmax``; every other start holds
    velocities below the length (a configuration string: digits), and after one step no
    velocity exceeds a gap.

    Parameters
    ----------
    params : Params
        The ring.
    init : str
        The start: a named initial condition or a configuration string.

    Raises
    ------
    ParameterError
        If ``length >= INT32_BOUND``, or ``vmax >= INT32_BOUND`` with
        ``init="random-velocities"``.
    """
    if params.length >= INT32_BOUND:
        raise ParameterError(f"length must be < {INT32_BOUND}, got {params.length}")
    if init == "random-velocities" and params.vmax >= INT32_BOUND:
        raise ParameterError(
            f"vmax must be < {INT32_BOUND} with init='random-velocities' (the start's "
            f"velocities are int32), got {params.vmax}"
        )


def make_params(
    vmax: int,
    p: float | Sequence[float],
    *,
    length: int | None = None,
    density: float | None = None,
    cars: int | None = None,
    init: str = "random",
) -> tuple[Params, np.ndarray | None, np.ndarray | None]:
    """Return validated parameters, and the configuration if ``init`` is a configuration string.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or sequence of float
        Braking probability or braking law, as for :func:`simulate`.
    length : int, optional
        Ring length in cells; required unless ``init`` is a configuration string, which
        fixes it (a given one must agree).
    density, cars : float or int, optional
        Exactly one of them, unless ``init`` is a configuration string (which fixes the
        cars; a given value must agree). A density is rounded to a whole number of cars.
    init : str
        One of :data:`nasch.lattice.INITS`, or a configuration string such as
        ``"..1..1.."``.

    Returns
    -------
    params : Params
        The validated ring.
    positions, velocities : ndarray of int64 or None
        The configuration of a configuration string ``init``; ``None`` for a named one.

    Raises
    ------
    ParameterError
        A bad parameter, an ``init`` that is neither a named start nor a configuration
        string, a missing ``length``, not exactly one of ``density`` and ``cars``, or a
        ``length``, ``cars`` or ``density`` that contradicts the configuration string.
    """
    if isinstance(init, str) and init not in INITS:
        if init and not any(ch == "." or ch.isdigit() for ch in init):
            raise ParameterError(
                f"init must be one of {', '.join(INITS)} or a configuration string such as "
                f"'..1..1..', got {init!r}"
            )
        vmax = check_int("vmax", vmax, low=1)
        pos, vel = parse_configuration(init, vmax=vmax)
        for name, given, actual in (("length", length, len(init)), ("cars", cars, pos.size)):
            if given is not None and given != actual:
                raise ParameterError(
                    f"{name}={given} contradicts the configuration string ({name} {actual})"
                )
        if density is not None and abs(density - pos.size / len(init)) > 0.5 / len(init):
            raise ParameterError(
                f"density={density} contradicts the configuration string "
                f"(density {pos.size / len(init)})"
            )
        return Params(vmax=vmax, p=p, length=len(init), cars=pos.size), pos, vel
    if not isinstance(init, str):
        raise ParameterError(
            f"init must be one of {', '.join(INITS)} or a configuration string, got {init!r}"
        )
    if length is None:
        raise ParameterError("length must be given (an integer >= 1), got None")
    if (density is None) == (cars is None):
        raise ParameterError(
            f"give exactly one of density (in [0, 1]) and cars, got density={density!r}, "
            f"cars={cars!r}"
        )
    if cars is not None:
        length = check_int("length", length, low=1)
        cars = check_int("cars", cars, low=0, high=length)
        return Params(vmax=vmax, p=p, length=length, cars=cars), None, None
    return Params.from_density(vmax=vmax, p=p, length=length, density=density), None, None


def ring_config(
    params: Params,
    init: str,
    streams: Streams,
    configuration: tuple[np.ndarray, np.ndarray] | None = None,
) -> Config:
    """Build the rings of all replicas at the start, with their kernel's generator lanes seeded.

    Replica ``r`` starts from ``configuration`` (positions, velocities) where one is given,
    else from ``init`` drawn with ``streams.starts[r]``; its lanes are seeded from
    ``streams.lanes[r]``. :func:`simulate` and :func:`nasch.lifetime.free_flow_lifetime`
    start alike, so the same seed runs the same trajectories in both.

    Parameters
    ----------
    params : Params
        The ring.
    init : str
        A named initial condition, drawn for each replica when no ``configuration`` is
        given.
    streams : Streams
        The replicas' random streams (:meth:`nasch._run_options.RunOptions.streams`).
    configuration : (positions, velocities), optional
        One start for every replica.

    Returns
    -------
    Config
        Positions and velocities (int32, one row per replica), the generator states and
        each replica's step of the last detector passage (``-1``: none yet).
    """
    replicas, n = len(streams.lanes), params.cars
    pos = np.empty((replicas, n), dtype=np.int32)
    vel = np.empty((replicas, n), dtype=np.int32)
    for r, start in enumerate(streams.starts):
        if configuration is not None:
            pos[r], vel[r] = configuration
        else:
            pos[r], vel[r] = initial_configuration(params, init, np.random.default_rng(start))
    states = np.stack([seed_lanes(k) for k in streams.lanes])
    return Config(pos, vel, states, np.full(replicas, -1, dtype=np.int64))


def simulate(
    vmax: int,
    p: float | Sequence[float],
    *,
    length: int | None = None,
    density: float | None = None,
    cars: int | None = None,
    steps: int = 20000,
    warmup: int | None = None,
    replicas: int = 4,
    seed: int | None = None,
    init: str = "random",
    ordering: str = "R1234",
    observables: Iterable[str] | None = None,
    correlation_range: int = 20,
    cluster_size: int = 3,
    sample_every: int = 10,
    blocks: int | None = None,
    threads: int | None = None,
    progress: bool = False,
    update: str = "parallel",
    backend: str = "cpu",
) -> SimulationResult:
    """Simulate the NaSch model on a ring and estimate its stationary observables.

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``1 <= vmax <= MAX_VMAX``.
    p : float or sequence of float
        Braking probability of R3, in [0, 1]; p = 0 and p = 1 draw no random numbers. Or a
        braking law: ``vmax + 1`` probabilities ``p_v``, a car braking with ``p_v`` when its
        velocity at the start of the step (before R1) is ``v`` (VDR: ``[p0, p, ..., p]``;
        cruise control: ``[p, ..., p, 0]``). A constant law is NaSch, bit for bit.
    length : int, optional
        Ring length in cells (fixed by ``init`` when that is a configuration string).
    density, cars : float or int, optional
        Exactly one of them; a density is rounded to a whole number of cars (reported in
        ``result.params``).
    steps : int
        Measured time steps per replica, ``>= 1``.
    warmup : int, optional
        Steps discarded before measuring; ``None``: ``max(10000, 2 * length)`` (module
        docstring).
    replicas : int
        Independent rings, each with its own random stream, run in parallel; ``>= 2`` gives
        error bars from independent samples, 1 from ``blocks`` blocks of the single run.
    seed : int or numpy.random.SeedSequence, optional
        Root of the ``SeedSequence`` from which every replica's stream is spawned; the same
        seed gives bit-identical results for any ``threads``. ``None``: fresh entropy (the
        seed used is reported in ``result.seed``).
    init : str
        ``"random"`` (random cells, velocity 0), ``"random-velocities"``, ``"homogeneous"``
        (gaps differ by at most one), ``"megajam"``, ``"free-flow"`` (as ``"homogeneous"``,
        each car at velocity ``min(vmax, gap)``) or a configuration string such as
        ``"..1..1..1.."``, which fixes ``length`` and ``cars``.
    ordering : {"R1234", "R2341"}
        Observation ordering for the velocity-resolved observables: after the move
        (velocities 0..vmax) or after acceleration (no car at rest).
    observables : iterable of str, optional
        Among :data:`nasch.observables.OBSERVABLES`; ``None``: the defaults
        (``flow, detector, headway, jams``); ``time_headway`` and ``jam_spacing`` (which
        implies ``jams``) add the mean time headway and the distances between jams.
    correlation_range : int
        Largest distance ``r`` of the density correlation (observable ``correlation``),
        at most ``length // 2`` (on a ring, distance ``r`` is distance ``length - r``).
    cluster_size : int
        Cells per cluster, 1..5, for the cell-state cluster probabilities (``clusters``).
    sample_every : int
        Everything except flow, mean velocity and the detector observables (which use every
        step) is measured every ``sample_every``-th step: ``g``, velocity and headway
        distributions, 3-clusters, jams, correlations, cell clusters. Their error bars come
        from the same independent samples, so they account for the sampling; consecutive
        configurations are strongly correlated, so little information is lost.
    blocks : int, optional
        Blocks per replica (even, >= 2); ``None``: 2 with several replicas (halves for the
        drift check), 10 with one replica (blocking error bars).
    threads : int, optional
        Threads for the replicas; ``None``: numba's current setting.
    progress : bool
        Show a progress bar (tqdm, of the ``all`` extra; without it an ``ImportError``
        before the first step) on stderr. Either way the run goes in chunks of about
        0.5 s, so Ctrl-C stops it within a second or so; a run expected to last longer than
        10 s is announced first (a warning of the ``nasch.simulate`` logger).
    update : {"parallel", "random-sequential"}
        ``"parallel"``: R1-R4 for all cars at once (the NaSch model). ``"random-sequential"``:
        one time step is ``N`` elementary updates, each applying R1-R4 to one car drawn
        uniformly at random, against the current positions; ``ordering`` must be R1234, the
        velocity of a car is the distance of its last elementary update, and the detector's
        time headway is not defined (``None``); see ``docs/simulation.md``.
    backend : str
        The engine that runs the replicas, a key of :data:`nasch.engine.backend.BACKENDS`:
        ``"cpu"`` (the default, and the only one so far), the compiled kernels on threads.

    Returns
    -------
    SimulationResult
        The chosen observables as estimates, with the run's parameters, seed, drift check
        and final configurations.

    Raises
    ------
    ParameterError
        Bad parameters or options (``vmax`` above ``MAX_VMAX``, not exactly one of
        ``density`` and ``cars``, an unknown observable, ``correlation_range`` beyond
        ``length // 2``, ``ordering="R2341"`` with random-sequential update, ...), or a run
        beyond the machine's memory.
    MissingExtraError
        If ``progress`` is true and tqdm is not installed (before the first step).

    References
    ----------
    Rules R1-R4 of the paper's Sec. 2; observables of Secs. 3.2, 4 and 5.

    Examples
    --------
    >>> r = simulate(1, 0.5, length=200, density=0.5, steps=2000, warmup=500, seed=1)
    >>> round(r.flow.value, 2)
    0.15
    """
    params, cfg_pos, cfg_vel = make_params(
        vmax, p, length=length, density=density, cars=cars, init=init
    )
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
    return _simulate(
        params,
        options,
        init=init,
        configuration=None if cfg_pos is None else (cfg_pos, cfg_vel),
        ordering=ordering,
        update=update,
        observables=observables,
        correlation_range=correlation_range,
        cluster_size=cluster_size,
    )


def _simulate(
    params: Params,
    options: RunOptions,
    *,
    init: str,
    configuration: tuple[np.ndarray, np.ndarray] | None,
    ordering: str,
    update: str,
    observables: Iterable[str] | None,
    correlation_range: int,
    cluster_size: int,
) -> SimulationResult:
    """Run :func:`simulate` on validated ``params`` and ``options``.

    The ring's own arguments (those of :func:`simulate`, ``configuration`` the start a
    configuration string gives) are checked here.
    """
    # The velocity-resolved arrays have vmax + 1 entries (times vmax + 1 for P_n(v)).
    check_int("vmax", params.vmax, low=1, high=MAX_VMAX)
    warmup = options.warmup_or(max(10000, 2 * params.length))
    ordering = check_ordering(ordering)
    update = check_update(update, ordering)
    get_backend(options.backend)  # a bad name is refused before anything is allocated
    chosen = check_observables(observables)
    correlation_range = check_int("correlation_range", correlation_range, low=0)
    if "correlation" in chosen and correlation_range > params.length // 2:
        # On a ring distance r is distance length - r: beyond half the ring values repeat.
        raise ParameterError(
            f"correlation_range must be <= length // 2 = {params.length // 2} on a ring of "
            f"{params.length} cells (longer distances wrap around), got {correlation_range}"
        )
    cluster_size = check_int("cluster_size", cluster_size, low=1, high=5)
    replicas, steps = options.replicas, options.steps
    check_int32(params, init)
    _check_memory(
        params, replicas, options.blocks, options.threads, chosen, correlation_range, cluster_size
    )
    streams = options.streams()
    config = ring_config(params, init, streams, configuration)
    counts = Counts.allocate(
        params,
        replicas=replicas,
        blocks=options.blocks,
        steps=steps,
        every=options.sample_every,
        hist_max=HIST_MAX,
        headway="headway" in chosen,
        jams="jams" in chosen,
        correlation_range=correlation_range if "correlation" in chosen else -1,
        cluster_size=cluster_size if "clusters" in chosen else 0,
        ordering=ordering,
    )
    _run(params, config, counts, warmup, steps, options, update)
    return SimulationResult.from_counts(
        params,
        counts,
        steps=steps,
        warmup=warmup,
        replicas=replicas,
        seed=streams.root.entropy,
        init=init,
        ordering=ordering,
        observables=tuple(o for o in OBSERVABLES if o in chosen),
        sample_every=options.sample_every,
        final_positions=config.pos.astype(np.int64),
        final_velocities=config.vel.astype(np.int64),
        update=update,
    )  # fmt: skip


def _check_memory(params, replicas, blocks, threads, chosen, correlation_range, cluster_size):
    """Estimate the run's memory before anything is allocated (floats: no overflow).

    Per replica: positions and velocities (int32, then int64 copies in the result), its
    seed sequences (~1 KB measured) and its counters (int64, every block; doubled for the
    estimates made from them); per thread the kernel's scratch arrays; once the initial
    configuration's draw over the ring.
    """
    n, length, vmax = float(params.cars), float(params.length), params.vmax
    hist = (vmax + 1.0) * (min(length - n, HIST_MAX) + 1) if "headway" in chosen else 1.0
    jams = min(n, HIST_MAX) + min(length, HIST_MAX) + 2 if "jams" in chosen else 2.0
    corr = correlation_range + 1.0 if "correlation" in chosen else 1.0
    cells = (vmax + 2.0) ** cluster_size if "clusters" in chosen else 1.0
    counters = blocks * (4 + hist + HIST_MAX + 1 + jams + corr + cells)
    per_replica = 24 * n + 1024 + 2 * 8 * counters
    scratch = (threads or numba.get_num_threads()) * (16 * n + 8 * length)
    check_memory(
        f"replicas={replicas} of length={params.length} with {params.cars} cars",
        replicas * per_replica + scratch + 16 * length,
    )


def _run(params, config, counts, warmup, steps, options, update) -> None:
    """Run the backend: the warm-up, then the measurement, each in chunks (``paced``)."""
    run_replicas = get_backend(options.backend).run_replicas
    rule = make_rule(params, update)
    plan, counters = counts.plan, counts.counters
    replicas = config.pos.shape[0]
    warm_then_measure(
        lambda n, t0, t1: run_replicas(config, rule, plan, counters, n, t0, t1),
        warmup,
        steps,
        threads=options.threads,
        updates=replicas * params.cars,
        work=replicas * (params.cars + params.length),
        progress=options.progress,
    )


def spacetime(
    vmax: int,
    p: float | Sequence[float],
    *,
    length: int | None = None,
    density: float | None = None,
    cars: int | None = None,
    steps: int = 200,
    warmup: int = 0,
    seed: int | None = None,
    init: str = "random",
    update: str = "parallel",
    backend: str = "cpu",
) -> np.ndarray:
    """Record the space-time diagram of one ring.

    ``update`` is the update scheme and ``p`` the braking probability or law, as for
    :func:`simulate` (under random-sequential update a row is the state after each whole
    step of ``N`` elementary updates).

    Parameters
    ----------
    vmax : int
        Maximum velocity, ``>= 1``.
    p : float or sequence of float
        Braking probability or braking law, as for :func:`simulate`.
    length : int, optional
        Ring length in cells (fixed by ``init`` when that is a configuration string).
    density, cars : float or int, optional
        Exactly one of them, as for :func:`simulate`.
    steps : int
        Rows of the diagram, ``>= 1``.
    warmup : int
        Steps run before row 0, ``>= 0``.
    seed : int or numpy.random.SeedSequence, optional
        Seeds the ring as :func:`simulate` seeds its first replica; ``None``: fresh
        entropy.
    init : str
        A named initial condition or a configuration string, as for :func:`simulate`.
    update : {"parallel", "random-sequential"}
        The update scheme, as for :func:`simulate`.
    backend : str
        The engine that runs the ring, as for :func:`simulate`.

    Returns
    -------
    ndarray of int8 (int32 where a velocity above 127 can occur), shape (steps, length)
        ``out[t, x]``: the velocity of the car in cell ``x`` at time ``t`` (after the move,
        R1234), or -1 for an empty cell. Row 0 is the state after ``warmup`` steps.

    Raises
    ------
    ParameterError
        Bad parameters (as for :func:`simulate`), or a diagram beyond the machine's memory.

    Examples
    --------
    >>> spacetime(2, 1.0, init="..1..1..1..", steps=3).tolist()[0]
    [-1, -1, 1, -1, -1, 1, -1, -1, 1, -1, -1]
    """
    params, cfg_pos, cfg_vel = make_params(
        vmax, p, length=length, density=density, cars=cars, init=init
    )
    steps = check_int("steps", steps, low=1)
    warmup = check_int("warmup", warmup, low=0)
    update = check_update(update)
    run_spacetime = get_backend(backend).run_spacetime
    check_int32(params, init)
    # The diagram (int32, then its int8 copy) is steps x length cells.
    check_memory(
        f"spacetime of steps={steps} x length={params.length}", 5.0 * steps * params.length
    )
    # The ring is seeded as simulate's first replica.
    streams = RunOptions(replicas=1, seed=seed).streams()
    if cfg_pos is None:
        cfg_pos, cfg_vel = initial_configuration(
            params, init, np.random.default_rng(streams.starts[0])
        )
    config = Config(
        cfg_pos.astype(np.int32)[None],
        cfg_vel.astype(np.int32)[None],
        seed_lanes(streams.lanes[0])[None],
        np.full(1, -1, dtype=np.int64),
    )
    out = np.empty((steps, params.length), dtype=np.int32)
    rule = make_rule(params, update)

    def warm(t: int, n: int) -> None:
        run_spacetime(config, rule, n, out[:0])

    def record(t: int, n: int) -> None:
        # Row 0 is the state after the warm-up; each later row, the first of a chunk
        # included, is one step on.
        run_spacetime(config, rule, 1 if t else 0, out[t : t + n])

    paced(
        [("warm-up", warmup, warm), ("diagram", steps, record)],
        updates=params.cars,
        work=params.cars + params.length,
    )
    # int8 when no velocity can exceed 127: vmax < 128, or a ring of at most 128 cells (a
    # velocity is at most a gap) whose start has no faster car (random-velocities draws up
    # to vmax, and row 0 may be the start itself).
    short = params.length <= 128 and int(cfg_vel.max(initial=0)) < 128
    return out.astype(np.int8 if params.vmax < 128 or short else np.int32)
