"""The :class:`SimulationResult` built from the engine's counts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._ordering import after_acceleration
from .._results import CLUSTER3_KEYS, StationaryResult
from ..engine.groups import Counts
from ..estimates import Estimate
from ..lattice import format_configuration
from ..params import ParameterError, Params
from .estimators import correlation_length, drift, normalised, ratio, samples

__all__ = ["CLUSTER3_KEYS", "DRIFT_LIMIT", "Counts", "SimulationResult"]

#: A drift (second half minus first half of the measurement) beyond this many standard
#: errors makes a warning: the run has visibly not relaxed.
DRIFT_LIMIT = 4.0


def _state_char(s: int, shift: bool) -> str:
    if s == 0:
        return "."
    v = s if shift else s - 1
    return str(v) if v <= 9 else f"[{v}]"


def _trim(est: Estimate) -> list:
    """JSON list of a distribution without the trailing bins that are zero in every sample."""
    value = np.asarray(est.value)
    nz = np.flatnonzero(np.nan_to_num(value, nan=1.0) != 0.0)
    stop = int(nz[-1]) + 1 if nz.size else 1
    return est[:stop].to_json()


@dataclass(frozen=True, eq=False)
class SimulationResult(StationaryResult):
    """Estimates of one :func:`nasch.simulate.simulate` run, with the parameters used.

    The quantities it shares with the theories and the exact results have their names
    (:data:`nasch._results.QUANTITIES`); here each is an :class:`~nasch.estimates.Estimate`.

    Every :class:`~nasch.estimates.Estimate` has its standard error from independent
    replicas (``replicas >= 2``: one sample per replica) or, for one replica, from ``blocks``
    consecutive blocks of the run (blocking). Distributions are normalised per sample.

    Attributes
    ----------
    params : Params
        The ring and the model.
    steps, warmup, replicas, sample_every, blocks, hist_max : int
        The run's options, as resolved (``blocks`` per replica; ``hist_max`` the largest
        value of the histograms' own bins).
    seed : int
        Root entropy of the replicas' streams.
    init, ordering : str
        The initial condition and the observation ordering.
    observables : tuple of str
        The observable groups measured, in the order of
        :data:`nasch.observables.OBSERVABLES`.
    flow : Estimate
        Cars passing a bond per step, averaged over the ring: ``sum v / (length * steps)``.
    mean_velocity : Estimate
        Cells per step and car, ``flow / density``.
    g : Estimate, shape (vmax + 1,)
        ``g[alpha]``: probability that a car moves ``alpha`` cells in a step.
    velocity_distribution : Estimate, shape (vmax + 1,)
        ``c_v / c`` in the requested ordering (R2341: entry 0 is 0); sums to 1.
    headway_distribution : Estimate, shape (H,)
        ``P_n``: probability of ``n`` empty cells in front of a car. ``H - 1 =
        min(length - cars, hist_max)``; when ``length - cars > hist_max`` the last bin
        counts all gaps ``>= hist_max``. This, ``headway_by_velocity``,
        ``cluster3_occupation``, ``g`` and ``velocity_distribution`` are measured every
        ``sample_every``-th step; flow, mean velocity and the detector every step.
    headway_by_velocity : Estimate, shape (vmax + 1, H)
        ``P_n(v)``: the gap distribution of cars with velocity ``v`` (ordering as above),
        conditional on ``v`` (NaN for a velocity that never occurs).
    cluster3_occupation : dict of str to Estimate
        ``P(n_j, n_{j+1}, n_{j+2})`` of occupation numbers, keyed by ``CLUSTER3_KEYS``.
    jam_sizes : Estimate
        ``C_n`` at index ``n - 1``: fraction of compact jams (runs of occupied cells) of
        ``n`` cars. Sampled every ``sample_every``-th step.
    jam_distances : Estimate
        At index ``d - 1``: fraction of distances ``d`` (cells) from a stopped car to the
        next stopped car ahead (Sec. 4.5). Sampled every ``sample_every``-th step.
    jam_spacing : Estimate or None
        At index ``d - 2``: fraction of distances ``d >= 2`` (cells) from the front car of a
        jam to the rear car of the next jam ahead, a jam being a maximal run of stopped cars
        in adjacent cells: ``jam_distances`` restricted to ``d >= 2`` and normalised again
        (a stopped car whose next stopped car is ``d >= 2`` cells ahead is a jam's front
        car). Only with the observable ``jam_spacing``.
    time_headway : Estimate or None
        At index ``t - 1``: fraction of time headways of ``t`` steps between successive
        cars passing the detector bond (cell ``length - 1`` to cell 0); last bin ``>=``.
        ``None`` under random-sequential update, where several cars can pass within one
        step (their headway is a fraction of a step that steps cannot resolve).
    mean_time_headway : Estimate or None
        Mean time headway in steps: the sum of all time headways (not clipped at the last
        bin) over their number, per sample. In a stationary run it is ``1 / local_flow`` up
        to the ends of the run. Only with the observable ``time_headway``.
    local_flow : Estimate
        Cars passing the detector bond per step.
    correlation : Estimate or None, shape (R + 1,)
        ``<n_j n_{j+r}> - c^2`` for ``r = 0..R``; ``correlation_length`` its fitted decay
        length (Eq. (corrlength)). Only with the observable ``correlation``.
    clusters : Estimate or None, shape (base,) * cluster_size
        Probabilities of the states of ``cluster_size`` consecutive cells (state 0 empty,
        then the velocities: 0..vmax in R1234, 1..vmax in R2341); see
        :meth:`cluster_probabilities`. Only with the observable ``clusters``.
    drift : dict of str to float
        Second half minus first half of the measurement, in standard errors.
    warnings : tuple of str
        One line each: a drift beyond :data:`DRIFT_LIMIT`, or a drift check that was
        impossible.
    final_positions, final_velocities : ndarray of int64, shape (replicas, cars)
        Every replica's configuration at the end of the run.
    update : str
        ``"parallel"`` or ``"random-sequential"``; in the JSON only when not parallel.

    References
    ----------
    Rules R1-R4: Sec. 2 of the paper. Cell states and the orderings R1234 / R2341: Sec. 3.2.
    Flow Eq. (v1flow) (vmax = 1), headways Eq. (gapdist), correlation Eq. (corrdef) and
    Sec. 4.3, jam sizes Sec. 4.4, jam distances and time headways Sec. 4.5, occupation
    3-clusters Fig. (fig_P3).
    """

    params: Params
    steps: int
    warmup: int
    replicas: int
    seed: int
    init: str
    ordering: str
    observables: tuple[str, ...]
    sample_every: int
    blocks: int
    hist_max: int
    flow: Estimate
    mean_velocity: Estimate
    g: Estimate
    velocity_distribution: Estimate
    local_flow: Estimate
    time_headway: Estimate | None
    mean_time_headway: Estimate | None
    headway_distribution: Estimate | None
    headway_by_velocity: Estimate | None
    cluster3_occupation: dict[str, Estimate] | None
    jam_sizes: Estimate | None
    jam_distances: Estimate | None
    jam_spacing: Estimate | None
    correlation: Estimate | None
    correlation_length: Estimate | None
    clusters: Estimate | None
    cluster_size: int
    drift: dict[str, float]
    warnings: tuple[str, ...]
    final_positions: np.ndarray = field(repr=False)
    final_velocities: np.ndarray = field(repr=False)
    update: str = "parallel"

    @property
    def density(self) -> float:
        """The density actually used, ``cars / length``."""
        return self.params.density

    def cluster_probabilities(self, n: int | None = None) -> dict[str, Estimate]:
        """Return the cell-state cluster probabilities of ``n <= cluster_size`` cells.

        A key is written like a configuration: ``.`` an empty cell, a digit a car's velocity
        in the result's ordering (``"1.0"`` is a car of velocity 1, an empty cell, a stopped
        car). Smaller clusters are marginals of the measured one.

        Parameters
        ----------
        n : int, optional
            Cells per cluster, in ``[1, cluster_size]``; ``None``: ``cluster_size``.

        Returns
        -------
        dict of str to Estimate
            The probability of each cluster state, keyed by string. The standard errors of
            a marginal sum the variances (covariances ignored): conservative only for
            positive covariance, so use the measured cluster size when the error matters.

        Raises
        ------
        ParameterError
            If the run did not measure the observable ``clusters``, or ``n`` is outside
            ``[1, cluster_size]``.
        """
        if self.clusters is None:
            raise ParameterError(
                "cluster probabilities need the observable 'clusters' (observables=[..., "
                "'clusters'], cluster_size=1..5)"
            )
        n = self.cluster_size if n is None else n
        if not 1 <= n <= self.cluster_size:
            raise ParameterError(f"n must be an integer in [1, {self.cluster_size}], got {n}")
        axes = tuple(range(n, self.cluster_size))
        value = np.asarray(self.clusters.value).sum(axis=axes)
        # Marginal errors: the marginal of the per-sample values would be exact; summing
        # variances (ignoring covariances) is conservative only for positive covariance, so
        # use the measured cluster size when the error matters.
        stderr = np.sqrt((np.asarray(self.clusters.stderr) ** 2).sum(axis=axes))
        shift = self.ordering == "R2341"
        out = {}
        for idx in np.ndindex(value.shape):
            key = "".join(_state_char(s, shift) for s in idx)
            out[key] = Estimate(float(value[idx]), float(stderr[idx]))
        return out

    def final_configurations(self) -> list[str]:
        """Return the final configuration of every replica as a string (``"..1..0"``).

        Returns
        -------
        list of str
            One string per replica (:func:`nasch.lattice.format_configuration`).
        """
        return [
            format_configuration(np.sort(x), v[np.argsort(x)], self.params.length)
            for x, v in zip(self.final_positions, self.final_velocities, strict=True)
        ]

    def to_json(self) -> dict:
        """Return the JSON of ``nasch simulate --json``: parameters used, then every estimate.

        Distributions are lists of ``{value, stderr}`` without trailing bins that are zero
        in every sample.

        Returns
        -------
        dict
            The parameters and options of the run, the estimates of the default
            observables, those of the opt-in ones that were measured, the drift (``None``
            for NaN) and the warnings; ``update`` only when not parallel.
        """
        out: dict = {
            **self.params.to_dict(),
            "steps": self.steps,
            "warmup": self.warmup,
            "replicas": self.replicas,
            "seed": self.seed,
            "init": self.init,
            "ordering": self.ordering,
            # Only for other updates: the JSON of parallel runs stays as it always was.
            **({"update": self.update} if self.update != "parallel" else {}),
            "observables": list(self.observables),
            "sample_every": self.sample_every,
            "blocks": self.blocks,
            "hist_max": self.hist_max,
            "flow": self.flow.to_json(),
            "mean_velocity": self.mean_velocity.to_json(),
            "g": self.g.to_json(),
            "velocity_distribution": self.velocity_distribution.to_json(),
            "local_flow": self.local_flow.to_json(),
            "time_headway": None if self.time_headway is None else _trim(self.time_headway),
        }
        # Opt-in observables only: the JSON of the default ones stays as it always was.
        if self.mean_time_headway is not None:
            out["mean_time_headway"] = self.mean_time_headway.to_json()
        if self.headway_distribution is not None:
            out["headway_distribution"] = _trim(self.headway_distribution)
            stop = len(out["headway_distribution"])
            out["headway_by_velocity"] = [
                self.headway_by_velocity[v, :stop].to_json() for v in range(self.params.vmax + 1)
            ]
            out["cluster3_occupation"] = {
                k: e.to_json() for k, e in self.cluster3_occupation.items()
            }
        if self.jam_sizes is not None:
            out["jam_sizes"] = _trim(self.jam_sizes)
            out["jam_distances"] = _trim(self.jam_distances)
            if self.jam_spacing is not None:
                out["jam_spacing"] = _trim(self.jam_spacing)
        if self.correlation is not None:
            out["correlation"] = self.correlation.to_json()
            out["correlation_length"] = self.correlation_length.to_json()
        if self.clusters is not None:
            out["cluster_size"] = self.cluster_size
            out["clusters"] = {k: e.to_json() for k, e in self.cluster_probabilities().items()}
        out["drift"] = {k: (None if np.isnan(z) else z) for k, z in self.drift.items()}
        out["warnings"] = list(self.warnings)
        return out

    @classmethod
    def from_counts(cls, params: Params, counts: Counts, **meta) -> SimulationResult:
        """Normalise the kernel's counts into estimates (see the class docstring).

        Parameters
        ----------
        params : Params
            The ring that was run.
        counts : Counts
            The kernel's counters and the plan they were measured with.
        **meta
            The run's ``steps``, ``warmup``, ``replicas``, ``seed``, ``init``, ``ordering``,
            ``observables``, ``sample_every``, ``final_positions``, ``final_velocities``
            and ``update``, stored as they are.

        Returns
        -------
        SimulationResult
            The estimates; the opt-in ones not chosen are ``None``, and so are the time
            headways under an update that is not parallel.
        """
        out = _estimates(params, counts, meta["steps"], meta["replicas"])
        chosen = meta.get("observables", ())
        if "time_headway" not in chosen:
            out["mean_time_headway"] = None
        if "jam_spacing" not in chosen:
            out["jam_spacing"] = None
        if meta.get("update", "parallel") != "parallel":
            # Not resolved by whole steps (class docstring).
            out["time_headway"] = out["mean_time_headway"] = None
        return cls(params=params, **meta, **out)


def _estimates(params: Params, c: Counts, steps: int, replicas: int) -> dict:
    by_rep = replicas >= 2
    blocks = c.moved.shape[1]
    n, L = params.cars, params.length
    steps_b = np.bincount(np.arange(steps) * blocks // steps, minlength=blocks).astype(float)
    steps_s = np.full(replicas, float(steps)) if by_rep else steps_b

    def S(x):
        return samples(x, by_replica=by_rep)

    nsamp = S(c.samples)
    hist = S(c.hist)  # (S, vmax + 1, H), every sample_every-th step
    vc = hist.sum(axis=2)
    cars_seen = n * nsamp
    out: dict = {
        "flow": ratio(S(c.moved), L * steps_s),
        "mean_velocity": ratio(S(c.moved), n * steps_s),
        "g": ratio(vc, cars_seen),
        "local_flow": ratio(S(c.crossings), steps_s),
        "time_headway": normalised(S(c.time_headway)[:, 1:]),
        "mean_time_headway": ratio(S(c.headway_steps), S(c.time_headway).sum(axis=1)),
        "hist_max": c.time_headway.shape[2] - 1,
        "blocks": blocks,
        "cluster_size": c.cluster_size,
    }
    shift = c.shift_acc
    out["velocity_distribution"] = ratio(after_acceleration(vc, axis=1) if shift else vc, cars_seen)
    out["headway_distribution"] = out["headway_by_velocity"] = None
    out["cluster3_occupation"] = None
    if c.headway:
        hist_o = after_acceleration(hist, axis=1) if shift else hist
        out["headway_distribution"] = ratio(hist.sum(axis=1), cars_seen)
        out["headway_by_velocity"] = normalised(hist_o, axis=2)
        gaps = hist.sum(axis=1)
        n0 = gaps[:, 0]
        n1 = gaps[:, 1] if gaps.shape[1] > 1 else np.zeros_like(n0)
        n2 = cars_seen - n0 - n1
        p111 = S(c.pairs)
        p011 = n0 - p111
        p010 = cars_seen - 2 * n0 + p111
        part = {"001": n2, "010": p010, "011": p011, "100": n2, "101": n1, "110": p011}
        part["111"] = p111
        part["000"] = L * nsamp - sum(part.values())
        out["cluster3_occupation"] = {k: ratio(part[k], L * nsamp) for k in CLUSTER3_KEYS}
    out["jam_sizes"] = out["jam_distances"] = out["jam_spacing"] = None
    if c.do_jams:
        out["jam_sizes"] = normalised(S(c.jams)[:, 1:])
        out["jam_distances"] = normalised(S(c.jam_distances)[:, 1:])
        out["jam_spacing"] = normalised(S(c.jam_distances)[:, 2:])
    out["correlation"] = out["correlation_length"] = out["clusters"] = None
    if c.corr.shape[2] > 0:
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = S(c.corr) / (L * nsamp[:, None]) - (n / L) ** 2
        out["correlation"] = Estimate.from_samples(corr, axis=0)
        out["correlation_length"] = correlation_length(corr)
    if c.cluster_size:
        k = ratio(S(c.clusters), L * nsamp)
        shape = (c.cluster_base,) * c.cluster_size
        out["clusters"] = Estimate(
            np.asarray(k.value).reshape(shape), np.asarray(k.stderr).reshape(shape)
        )
    out["drift"], out["warnings"] = _drift(c, L, steps_b, by_rep)
    return out


def _drift(c: Counts, L: int, steps_b: np.ndarray, by_rep: bool) -> tuple[dict, tuple]:
    """Flow in the first vs the second half of the blocks, in standard errors."""
    blocks = c.moved.shape[1]
    half = blocks // 2
    if (by_rep and blocks < 2) or (not by_rep and half < 2):
        return {"flow": float("nan")}, (
            "drift check impossible: too few blocks (use replicas >= 2 or blocks >= 4)",
        )
    moved = c.moved.astype(float)  # (replicas, blocks)
    parts = []
    for sl in (slice(0, half), slice(half, 2 * half)):
        if by_rep:
            parts.append(
                ratio(moved[:, sl].sum(axis=1), np.full(moved.shape[0], L * steps_b[sl].sum()))
            )
        else:
            parts.append(ratio(moved[0, sl], L * steps_b[sl]))
    z = drift(parts[0], parts[1])
    warn = ()
    if not abs(z) <= DRIFT_LIMIT:
        warn = (
            f"flow drifts by {z:.1f} standard errors between the halves of the measurement "
            f"(first {parts[0].value:.6g}, second {parts[1].value:.6g}): the run has not "
            "relaxed; increase warmup",
        )
    return {"flow": z}, warn
