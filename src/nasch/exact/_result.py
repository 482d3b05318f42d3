"""The result of an exact stationary-state computation and the observables taken from it.

Field and JSON key names are those of the simulator's result, so the two can be compared
field by field; where the simulator carries an estimate ``{value, stderr}`` this carries a
plain number.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._results import CLUSTER3_KEYS, StationaryResult, plain_list
from ..params import Params
from ._space import decode

__all__ = ["CLUSTER3_KEYS", "ExactResult", "observables"]


@dataclass(frozen=True)
class ExactResult(StationaryResult):
    """Exact stationary state of one finite ring.

    The quantities it shares with the simulation and the theories have their names
    (:data:`nasch._results.QUANTITIES`); numbers are plain floats, without error bars.

    Attributes
    ----------
    params : Params
        The ring: ``vmax``, ``p`` (or the braking law), ``length`` ``L`` and ``cars`` ``N``.
    ordering : str
        ``"R1234"`` or ``"R2341"``: the observation time of ``velocity_distribution`` and
        ``headway_by_velocity`` (all other quantities are the same in both).
    flow : float
        Cars passing a bond per step, ``(1/L) sum_i v_i`` averaged over the stationary state.
    mean_velocity : float
        Mean distance moved per car and step, ``flow / density``.
    g : ndarray, shape (vmax + 1,)
        ``g[alpha]``: probability that a car moves ``alpha`` cells in a step. Above
        ``vmax = 2**16`` (:data:`nasch.exact.enumerate.PADDED_VMAX`) the velocity-resolved
        arrays end at ``L - N + 1``, the largest velocity that can occur.
    velocity_distribution : ndarray, shape (vmax + 1,)
        Probability of velocity ``v`` at the observation time of ``ordering`` (sums to 1).
    headway_distribution : ndarray, shape (L - N + 1,)
        ``P_n``: probability that a car has ``n`` empty cells in front.
    headway_by_velocity : ndarray, shape (vmax + 1, L - N + 1)
        ``P_n(v)``: probability of headway ``n`` given velocity ``v`` (NaN for a velocity
        that does not occur, as in the simulator; ``null`` in JSON).
    cluster3_occupation : dict of str to float
        ``P(n_j, n_{j+1}, n_{j+2})`` keyed by ``CLUSTER3_KEYS``, ``"000"``..``"111"``.
    jam_sizes : ndarray, shape (N,)
        ``C_n`` at index ``n - 1``: probability that a jam (a maximal run of occupied cells)
        has ``n`` cars, the expected number of such jams over the expected number of jams.
        A completely full ring counts as one jam of length ``L``.
    states : int
        Number of states enumerated, counted up to translation.
    recurrent_states : int
        Size of the recurrent class taken, up to translation.
    recurrent_configurations : int
        Size of the recurrent class as configurations of the ring (before symmetry).
    residual : float
        ``max |pi T - pi|`` of the stationary vector (``0`` for a closed form).
    seconds : float
        Wall time.
    extra : dict
        Method-specific values (closed classes found, the class taken, ...).
    """

    params: Params
    ordering: str
    flow: float
    mean_velocity: float
    g: np.ndarray
    velocity_distribution: np.ndarray
    headway_distribution: np.ndarray
    headway_by_velocity: np.ndarray
    cluster3_occupation: dict[str, float]
    jam_sizes: np.ndarray
    states: int
    recurrent_states: int
    recurrent_configurations: int
    residual: float
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict, keyed as the simulator's JSON where the quantity is the same.

        Returns
        -------
        dict
            Plain numbers and lists (NaN of ``headway_by_velocity`` as ``None``), the
            parameters' own keys, and the entries of ``extra`` that are numbers or strings.
        """
        return {
            "method": "exact",
            **self.params.to_dict(),
            "ordering": self.ordering,
            "flow": float(self.flow),
            "mean_velocity": float(self.mean_velocity),
            "g": plain_list(self.g),
            "velocity_distribution": plain_list(self.velocity_distribution),
            "headway_distribution": plain_list(self.headway_distribution),
            "headway_by_velocity": [
                [None if np.isnan(x) else float(x) for x in row] for row in self.headway_by_velocity
            ],
            "cluster3_occupation": {k: float(v) for k, v in self.cluster3_occupation.items()},
            "jam_sizes": plain_list(self.jam_sizes),
            "states": int(self.states),
            "recurrent_states": int(self.recurrent_states),
            "recurrent_configurations": int(self.recurrent_configurations),
            "residual": float(self.residual),
            "seconds": float(self.seconds),
            **{k: v for k, v in self.extra.items() if isinstance(v, int | float | str)},
        }


def occupations(d: np.ndarray) -> np.ndarray:
    """Return the occupation numbers of the rings with gaps ``d`` (car 0 in cell 0).

    Parameters
    ----------
    d : numpy.ndarray, shape (n, N)
        The gap in front of each car, one ring per row; every row has the same length
        ``L = N + sum(d[0])``.

    Returns
    -------
    numpy.ndarray of int8, shape (n, L)
        1 where a cell holds a car, else 0.
    """
    n, n_cars = d.shape
    length = n_cars + int(d[0].sum())
    pos = np.zeros((n, n_cars), dtype=np.int64)
    pos[:, 1:] = np.cumsum(d[:, :-1] + 1, axis=1)
    occ = np.zeros((n, length), dtype=np.int8)
    occ[np.arange(n)[:, None], pos] = 1
    return occ


def observables(
    rows: np.ndarray,
    weight: np.ndarray,
    params: Params,
    ordering: str,
    *,
    top: int | None = None,
) -> dict[str, Any]:
    """Return stationary averages of the quantities of :class:`ExactResult` over weighted states.

    Parameters
    ----------
    rows : ndarray, shape (n, N)
        Symbol rows of the states (ordering R1234), of radix ``params.vmax + 1``.
    weight : ndarray, shape (n,)
        Probability of every state (of its whole translation orbit); sums to 1.
    params : Params
        The parameters of the chain that produced ``rows``.
    ordering : {"R1234", "R2341"}
        The observation time of ``velocity_distribution`` and ``headway_by_velocity``.
    top : int, optional
        Largest velocity of the velocity-resolved arrays (default ``params.vmax``); a larger
        one pads them (with 0, and NaN in ``headway_by_velocity``), a smaller one must still
        hold every velocity of the states.

    Returns
    -------
    dict
        The fields ``flow``, ``mean_velocity``, ``g``, ``velocity_distribution``,
        ``headway_distribution``, ``headway_by_velocity``, ``cluster3_occupation`` and
        ``jam_sizes`` of :class:`ExactResult`.

    Raises
    ------
    RuntimeError
        If a velocity of the states is above ``top``.
    """
    vmax, length, n_cars = params.vmax, params.length, params.cars
    top = vmax if top is None else top
    d, v = decode(rows, vmax)
    gaps_max = length - n_cars
    seen = np.minimum(v + 1, vmax) if ordering == "R2341" else v
    # Histograms over the cars of all states at once (a state's cars weigh weight / N each):
    # the loops over velocities and gaps would be Python loops of L - N + 1 iterations.
    per_car = np.repeat(weight / n_cars, n_cars)
    g = np.bincount(v.ravel(), weights=per_car, minlength=top + 1)
    vel = np.bincount(seen.ravel(), weights=per_car, minlength=top + 1)
    if g.size != top + 1 or vel.size != top + 1:
        raise RuntimeError(f"a velocity of the states is above top={top}")
    headway = np.bincount(d.ravel(), weights=per_car, minlength=gaps_max + 1)
    # (velocity, gap) as one index: below (top + 1) (L - N + 1), the length of the array.
    joint = np.bincount(
        (seen * (gaps_max + 1) + d).ravel(), weights=per_car, minlength=(top + 1) * (gaps_max + 1)
    ).reshape(top + 1, gaps_max + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        by_velocity = np.where(vel[:, None] > 0, joint / vel[:, None], np.nan)
    occ = occupations(d)
    code = 4 * occ + 2 * np.roll(occ, -1, axis=1) + np.roll(occ, -2, axis=1)
    cluster3 = {
        key: float(weight @ (code == i).mean(axis=1)) for i, key in enumerate(CLUSTER3_KEYS)
    }
    return {
        "flow": float(weight @ v.sum(axis=1)) / length,
        "mean_velocity": float(g @ np.arange(top + 1)),
        "g": g,
        "velocity_distribution": vel,
        "headway_distribution": headway,
        "headway_by_velocity": by_velocity,
        "cluster3_occupation": cluster3,
        "jam_sizes": _jam_sizes(d, weight),
    }


def _jam_sizes(d: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``C_n``: expected number of jams of ``n`` cars over the expected number of jams."""
    n, n_cars = d.shape
    counts = np.zeros(n_cars, dtype=np.float64)
    full = np.all(d == 0, axis=1)
    counts[n_cars - 1] += weight[full].sum()
    # A jam ends at a car with a non-zero gap; its size is one plus the run of zero gaps
    # directly behind that car (followed cyclically).
    run = np.zeros((n, n_cars), dtype=np.int64)
    zero = d == 0
    # Two passes around the ring make the cyclic run lengths exact.
    for _ in range(2):
        for i in range(n_cars):
            run[:, i] = np.where(zero[:, i - 1], run[:, i - 1] + 1, 0) if n_cars > 1 else 0
    ends = ~zero & ~full[:, None]
    sizes = np.where(ends, run + 1, 0)
    for s in range(1, n_cars + 1):
        counts[s - 1] += weight @ (sizes == s).sum(axis=1)
    return counts / counts.sum()
