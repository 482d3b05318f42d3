"""The grouped arguments of the compiled driver: configuration, rule, plan and counters.

numba passes named tuples of arrays and scalars to compiled code as one argument each, so
the driver's signature stays the same when an observable, a counter or a rule parameter is
added: the new field goes into one of these tuples, and only the code that reads it changes.
Every field must have the same type from call to call (plain ``int``/``bool``, arrays of the
dtype and dimension given here), or numba compiles the driver again for the new types.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..params import ParameterError, Params

__all__ = ["Config", "Counters", "Counts", "Plan", "Rule", "no_observables"]


class Config(NamedTuple):
    """The state of ``replicas`` rings, updated in place by the driver."""

    pos: np.ndarray  # int32 (replicas, cars): cells, car i + 1 ahead of car i
    vel: np.ndarray  # int32 (replicas, cars)
    states: np.ndarray  # uint64 (replicas, 4, LANES): generator states
    last: np.ndarray  # int64 (replicas,): step of the last detector passage, -1: none yet


class Rule(NamedTuple):
    """Which update kernel runs, with its parameters (see :func:`.update.make_rule`).

    One rule for every road: a ring and an open road differ in the kernel and driver that
    read it (:mod:`.update`, :mod:`.open_road`), not in how the law is encoded.
    """

    scheme: int  # kernel id (:data:`.update.SCHEMES`, PARALLEL_BY_VELOCITY): picks the driver
    length: int
    vmax: int  # min(vmax, length): a car never moves more than length - 1 cells
    mode: int  # MODE_NEVER (p = 0), MODE_ALWAYS (p = 1) or MODE_RANDOM
    # int64 (vmax + 1,): a car whose velocity at the start of the step is v brakes when its
    # uniform 32-bit number is below thresholds[v]. NaSch brakes with one p (all entries
    # equal, entry 0 read); a velocity-dependent law p_v fills the entries from p_v, one per
    # velocity 0..params.vmax (0: never, 2**32: always).
    thresholds: np.ndarray
    # int64 thresholds of the entrance and exit probabilities of an open road (alpha, beta;
    # 0: never, 2**32: always); 0 on a ring, where no kernel reads them.
    enter: int
    leave: int


class Plan(NamedTuple):
    """What the driver measures (the counters' shapes fix the histograms' lengths)."""

    steps: int  # length of the whole measurement; step t belongs to block t*blocks//steps
    every: int  # sampled observables every every-th step
    headway: bool  # gaps histogrammed (else the histogram has one gap bin)
    do_jams: bool
    do_cells: bool  # the cell array: correlations and/or n-cell clusters
    shift_acc: bool  # n-cell cluster states after acceleration (R2341)
    cluster_size: int  # 0: no n-cell clusters
    cluster_base: int  # states per cell in the cluster code


class Counters(NamedTuple):
    """Integer accumulators of the driver, int64, each of shape ``(replicas, blocks, ...)``."""

    moved: np.ndarray  # cells travelled by all cars, every step
    hist: np.ndarray  # (vmax + 1, H): velocity x gap, every every-th step
    pairs: np.ndarray  # consecutive zero gaps
    crossings: np.ndarray  # detector passages
    time_headway: np.ndarray  # (T + 1,): steps between passages, last bin "T or more"
    headway_steps: np.ndarray  # sum of the time headways of time_headway (not clipped)
    jams: np.ndarray
    jam_distances: np.ndarray
    samples: np.ndarray  # steps at which the sampled observables were measured
    corr: np.ndarray  # (R + 1,)
    clusters: np.ndarray  # (base**size,)


@dataclass(frozen=True)
class Counts:
    """The counters of one run and the plan they were measured with.

    The estimators read a counter or a plan entry by its name (``counts.moved``,
    ``counts.do_jams``), whichever of the two holds it.

    Parameters
    ----------
    counters : Counters
        The driver's accumulators.
    plan : Plan
        What they were measured with.
    """

    counters: Counters
    plan: Plan

    def __getattr__(self, name: str):
        """Return the counter or plan entry ``name``.

        Raises
        ------
        AttributeError
            If neither the counters nor the plan has an entry ``name``.
        """
        # Only called for names that are not attributes of Counts itself; reads __dict__ so
        # that a half-built instance (copy, pickle) cannot recurse.
        for part in (self.__dict__.get("counters"), self.__dict__.get("plan")):
            if part is not None and name in part._fields:
                return getattr(part, name)
        raise AttributeError(f"Counts has no counter or plan entry {name!r}")

    @classmethod
    def allocate(
        cls,
        params: Params,
        *,
        replicas: int,
        blocks: int,
        steps: int,
        every: int,
        hist_max: int,
        headway: bool,
        jams: bool,
        correlation_range: int,
        cluster_size: int,
        ordering: str,
    ) -> Counts:
        """Allocate zeroed counters and their plan.

        Parameters
        ----------
        params : Params
            The ring: ``vmax``, ``length`` and ``cars`` fix the histograms' lengths.
        replicas, blocks : int
            The leading shape ``(replicas, blocks)`` of every counter.
        steps : int
            Length of the whole measurement; step ``t`` belongs to block
            ``t * blocks // steps``.
        every : int
            Steps between two samples of the sampled observables.
        hist_max : int
            Largest value the gap, jam and time-headway histograms keep (their last bin
            counts larger ones too).
        headway : bool
            Histogram the gaps (else the histogram has one gap bin).
        jams : bool
            Measure the jam sizes and distances.
        correlation_range : int
            Largest distance of the density correlation; ``< 0``: off.
        cluster_size : int
            Cells per n-cell cluster; ``0``: off.
        ordering : str
            ``"R2341"`` codes the n-cell cluster states after acceleration, ``"R1234"``
            after the move.

        Returns
        -------
        Counts
            The zeroed counters (int64) and the plan they are measured with.

        Raises
        ------
        ParameterError
            If the n-cell clusters need more than ``2**22`` states.
        """
        n, L = params.cars, params.length
        shift = ordering == "R2341"
        base = params.vmax + (1 if shift else 2)
        if cluster_size and base**cluster_size > 2**22:
            raise ParameterError(
                f"cluster_size={cluster_size} with vmax={params.vmax} needs "
                f"{base**cluster_size} states; allowed are at most {2**22}"
            )

        def z(*shape):
            return np.zeros((replicas, blocks, *shape), dtype=np.int64)

        counters = Counters(
            moved=z(),
            hist=z(params.vmax + 1, (min(L - n, hist_max) + 1) if headway else 1),
            pairs=z(),
            crossings=z(),
            time_headway=z(hist_max + 1),
            headway_steps=z(),
            jams=z(min(n, hist_max) + 1 if jams else 1),
            jam_distances=z(min(L, hist_max) + 1 if jams else 1),
            samples=z(),
            corr=z(correlation_range + 1),
            clusters=z(base**cluster_size if cluster_size else 1),
        )
        plan = Plan(
            steps=int(steps),
            every=int(every),
            headway=bool(headway),
            do_jams=bool(jams),
            do_cells=correlation_range >= 0 or cluster_size > 0,
            shift_acc=shift,
            cluster_size=int(cluster_size),
            cluster_base=int(base),
        )
        return cls(counters, plan)


def no_observables(replicas: int) -> Counts:
    """Return counters of the smallest shapes and a plan that measures nothing.

    For warm-up only. The arrays have the dimensions of :meth:`Counts.allocate`'s, so the
    driver compiled for a measurement serves a warm-up too.

    Parameters
    ----------
    replicas : int
        Number of replicas the warm-up runs.

    Returns
    -------
    Counts
        One block per replica, every observable off.
    """
    return Counts.allocate(
        Params(vmax=1, p=0.0, length=1, cars=0),
        replicas=replicas,
        blocks=1,
        steps=1,
        every=1,
        hist_max=0,
        headway=False,
        jams=False,
        correlation_range=-1,
        cluster_size=0,
        ordering="R1234",
    )
