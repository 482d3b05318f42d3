"""Lifetime of a state without stopped cars: steps until the first car at rest, per replica.

From the free-flow start (:func:`nasch.lattice.initial_configuration`, ``"free-flow"``) a
model with a slow-to-start rule (VDR: ``p_0 > p``) stays in a homogeneous, metastable free
flow until a car comes to rest; that car is the seed of a jam, which a large ``p_0`` keeps
alive (Barlovic et al. 1998). :func:`free_flow_lifetime` runs independent replicas until
their first stopped car and estimates the mean lifetime with :func:`lifetime_estimate`.

A replica with no car at rest within the run is *censored*: its lifetime is only known to
exceed the run. The estimator never counts such a replica as if it had stopped at the end.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from ._limits import check_memory
from ._pacing import numba_threads, paced
from ._run_options import RunOptions
from ._schemes import check_update
from .engine import get_backend, make_rule
from .estimates import Estimate
from .params import ParameterError, Params
from .simulate import check_int32, make_params, ring_config

__all__ = ["LifetimeResult", "free_flow_lifetime", "lifetime_estimate"]


@dataclass(frozen=True)
class LifetimeResult:
    """Lifetimes of replicas and their estimate (see :func:`lifetime_estimate`).

    Attributes
    ----------
    params : Params
        The ring and the model.
    steps : int
        Longest run of a replica: a replica with no car at rest by then is censored.
    replicas : int
        Number of independent replicas.
    seed : int
        Root entropy of the replicas' streams.
    init, update : str
        The initial condition and the update scheme.
    times : ndarray of int64, shape (replicas,)
        Steps after which the first car had velocity 0 (0: a car at rest at the start);
        ``steps`` for a censored replica.
    censored : ndarray of bool, shape (replicas,)
        Whether a replica had no car at rest within ``steps``.
    mean : Estimate
        Mean lifetime in steps (method in :func:`lifetime_estimate`).
    median : float
        Kaplan-Meier median; NaN when at least half the replicas are censored.
    censored_fraction : float
        Fraction of the replicas that are censored.
    restricted_mean : float
        Area under the Kaplan-Meier survival curve up to ``steps``: a lower bound of the mean.
    """

    params: Params
    steps: int
    replicas: int
    seed: int
    init: str
    update: str
    times: np.ndarray
    censored: np.ndarray
    mean: Estimate
    median: float
    censored_fraction: float
    restricted_mean: float


def _kaplan_meier(times: np.ndarray, censored: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the event times and the survival function just after each.

    Censored replicas count as at risk at their time, the usual convention.
    """
    events = np.unique(times[~censored])
    surv, s = [], 1.0
    for t in events:
        at_risk = np.count_nonzero(times >= t)
        s *= 1.0 - np.count_nonzero((times == t) & ~censored) / at_risk
        surv.append(s)
    return events.astype(float), np.asarray(surv, dtype=float)


def lifetime_estimate(times: Sequence[int], censored: Sequence[bool], *, horizon: int) -> dict:
    """Estimate the mean and median lifetime of replicas, some of them censored.

    Parameters
    ----------
    times : sequence of int, shape (replicas,)
        Observed lifetime of each replica, or, for a censored one, the time it was last
        seen without an event (at most ``horizon``).
    censored : sequence of bool, shape (replicas,)
        Whether replica ``i`` had no event by ``times[i]``.
    horizon : int
        Length of the observation (the restricted mean integrates up to it).

    Returns
    -------
    dict
        ``mean`` (:class:`~nasch.estimates.Estimate`): with no replica censored the mean
        over replicas and its standard error ``std / sqrt(n)``; with some censored the
        maximum-likelihood mean of an exponential lifetime, ``sum(times) / events``, with
        standard error ``mean / sqrt(events)`` (a constant decay rate: a jam nucleates
        anywhere on the ring at any time); with all censored NaN. ``median`` (Kaplan-Meier;
        NaN when the survival never falls to 1/2), ``censored_fraction`` and
        ``restricted_mean`` (area under the Kaplan-Meier curve up to ``horizon``, a lower
        bound of the mean whatever the distribution).

    Raises
    ------
    ParameterError
        If ``times`` and ``censored`` are not two sequences of the same length ``>= 1``,
        or a time lies outside ``[0, horizon]``.

    Examples
    --------
    >>> est = lifetime_estimate([10, 20, 50], [False, False, True], horizon=50)
    >>> est["mean"].value, est["median"], round(est["censored_fraction"], 3)
    (40.0, 20.0, 0.333)
    """
    t = np.asarray(times, dtype=float)
    c = np.asarray(censored, dtype=bool)
    if t.ndim != 1 or t.shape != c.shape or t.size == 0:
        raise ParameterError(
            f"times and censored must be two sequences of the same length >= 1, got shapes "
            f"{t.shape} and {c.shape}"
        )
    if np.any(t < 0) or np.any(t > horizon):
        raise ParameterError(f"times must lie in [0, horizon={horizon}], got {t.tolist()}")
    n, events = t.size, int(np.count_nonzero(~c))
    if events == n:
        err = float(t.std(ddof=1) / np.sqrt(n)) if n >= 2 else np.nan
        mean = Estimate(float(t.mean()), err)
    elif events > 0:
        value = float(t.sum() / events)
        mean = Estimate(value, value / np.sqrt(events))
    else:
        mean = Estimate(np.nan, np.nan)
    at, surv = _kaplan_meier(t, c)
    below = np.nonzero(surv <= 0.5)[0]
    median = float(at[below[0]]) if below.size else np.nan
    # The survival is a step function: 1 up to the first event, surv[k] from at[k] on.
    edges = np.concatenate([[0.0], at, [float(horizon)]])
    levels = np.concatenate([[1.0], surv])
    restricted = float(np.sum(levels * np.diff(np.minimum(edges, horizon))))
    return {
        "mean": mean,
        "median": median,
        "censored_fraction": float(np.count_nonzero(c) / n),
        "restricted_mean": restricted,
    }


def free_flow_lifetime(
    vmax: int,
    p: float | Sequence[float],
    *,
    length: int,
    density: float | None = None,
    cars: int | None = None,
    steps: int = 100000,
    replicas: int = 16,
    seed: int | None = None,
    init: str = "free-flow",
    update: str = "parallel",
    threads: int | None = None,
    backend: str = "cpu",
) -> LifetimeResult:
    """Count the steps until the first car at rest, for independent replicas from one start.

    Parameters
    ----------
    vmax, p, length, density, cars
        As for :func:`nasch.simulate.simulate` (``p`` a number or a braking law).
    steps : int
        Longest run per replica; a replica with no car at rest by then is censored.
    replicas : int
        Independent replicas (the error bar comes from them), ``>= 1``; their memory is
        checked against the machine's first.
    seed
        As for :func:`nasch.simulate.simulate`. Each replica's streams are spawned from
        ``seed`` as ``simulate`` spawns them, so the replicas run the same trajectories as
        ``simulate(..., warmup=0)`` from that seed.
    init : str
        A named initial condition (``"free-flow"``: evenly spaced cars at velocity
        ``min(vmax, gap)``).
    update, threads, backend
        As for :func:`nasch.simulate.simulate`.

    Returns
    -------
    LifetimeResult
        The lifetime counts the steps after which a car first has velocity 0 (velocities
        after the move, R1234); 0 when the start has one (``free-flow`` at density > 1/2).

    Raises
    ------
    ParameterError
        Bad parameters, no car on the ring (``cars`` or ``density`` giving 0: a ring without
        cars has no car to come to rest), or replicas beyond the machine's memory.

    References
    ----------
    R. Barlovic, L. Santen, A. Schadschneider, M. Schreckenberg, Eur. Phys. J. B 5, 793
    (1998): metastable states of the VDR model.

    Examples
    --------
    >>> r = free_flow_lifetime(5, [0.5] + [0.01] * 5, length=500, density=0.2, steps=20000,
    ...                        replicas=4, seed=1)
    >>> bool(r.mean.value > 0)
    True
    """
    if not isinstance(init, str) or init.strip(".0123456789") == "":
        raise ParameterError(f"init must be a named initial condition, got {init!r}")
    params, _, _ = make_params(vmax, p, length=length, density=density, cars=cars, init=init)
    if params.cars == 0:
        given = f"cars={cars}" if cars is not None else f"density={density} gives 0 cars"
        raise ParameterError(
            f"cars must be an integer in [1, {params.length}] for a lifetime (a ring without "
            f"cars has no car to stop), got {given}"
        )
    options = RunOptions(
        steps=steps, replicas=replicas, threads=threads, seed=seed, backend=backend
    )
    return _free_flow_lifetime(params, options, init=init, update=update)


def _free_flow_lifetime(
    params: Params, options: RunOptions, *, init: str, update: str
) -> LifetimeResult:
    """Run :func:`free_flow_lifetime` on validated ``params`` and ``options``.

    ``params`` has at least one car; of ``options`` it uses ``steps``, ``replicas``,
    ``threads``, ``seed`` and ``backend``.
    """
    steps, replicas, threads = options.steps, options.replicas, options.threads
    update = check_update(update)
    run_until_stop = get_backend(options.backend).run_until_stop
    check_int32(params, init)
    _check_memory(params, replicas, threads)
    # The same streams and start as simulate's replicas.
    streams = options.streams()
    config = ring_config(params, init, streams)
    n = params.cars
    first = np.full(replicas, -1, dtype=np.int64)
    rule = make_rule(params, update)

    def run(t: int, k: int) -> None:
        if np.any(first < 0):
            run_until_stop(config, rule, t, t + k, first)

    with numba_threads(threads):
        paced(
            [("lifetime", steps, run)],
            updates=replicas * n,
            work=replicas * (n + params.length),
        )
    censored = first < 0
    times = np.where(censored, steps, first).astype(np.int64)
    est = lifetime_estimate(times, censored, horizon=steps)
    return LifetimeResult(
        params=params,
        steps=steps,
        replicas=replicas,
        seed=streams.root.entropy,
        init=init,
        update=update,
        times=times,
        censored=censored,
        **est,
    )


def _check_memory(params: Params, replicas: int, threads: int | None) -> None:
    """Estimate the memory of :func:`free_flow_lifetime` before anything is allocated.

    Per replica: its seed sequences (~1 KB, as for :func:`nasch.simulate.simulate`), the
    generator state (4 x 16 uint64), positions and velocities (int32, their int64 start
    first) and the lifetime arrays and their estimate (a few int64 and floats); per thread
    the kernel's scratch (as for ``simulate``).
    """
    n, length = float(params.cars), float(params.length)
    per_replica = 1024.0 + 512.0 + 24.0 * n + 64.0
    scratch = (threads or numba.get_num_threads()) * (16.0 * n + 8.0 * length)
    check_memory(
        f"replicas={replicas} of length={params.length} with {params.cars} cars",
        replicas * per_replica + scratch + 16.0 * length,
    )
