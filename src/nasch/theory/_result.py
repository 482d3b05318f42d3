"""The one result type that every analytical method returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._results import StationaryResult, plain_list

__all__ = ["TheoryResult"]


@dataclass(frozen=True)
class TheoryResult(StationaryResult):
    """Stationary state of one analytical method at one (vmax, p, density).

    The quantities it shares with the simulation and the exact results have their names
    (:data:`nasch._results.QUANTITIES`); numbers are plain floats, without error bars.

    Attributes
    ----------
    method : str
        ``"mf"``, ``"pmf"``, ``"cluster"``, ``"comf"``, ``"exact"``, ...
    vmax, p, density : int, float, float
        Maximum velocity, braking probability (or the braking law ``p_v``, a tuple, where
        the method took one) and car density of the point.
    flow : float
        Cars passing a bond per step, ``density * sum(alpha * g[alpha])``.
    g : ndarray, shape (vmax + 1,)
        ``g[alpha]``: probability that a car moves ``alpha`` cells in a step.
    velocity_distribution : ndarray, shape (vmax + 1,)
        Probability that a car has velocity ``v`` in the result's ``ordering`` (sums to 1;
        in ``"R1234"`` it equals ``g``, in ``"R2341"`` entry 0 is 0).
    ordering : str
        ``"R1234"`` or ``"R2341"``: the observation ordering of ``velocity_distribution`` and
        of the method's own cluster probabilities.
    residual : float
        Max-norm residual of the method's stationary equations at the returned solution.
    iterations : int
        Solver iterations (0 for a closed form).
    seconds : float
        Wall time of this density point.
    headway_distribution : ndarray or None
        ``P_n``, probability that a car has ``n`` empty cells in front, ``n = 0, 1, ...``
        (truncated where the tail is below 1e-16).
    cluster3_occupation : dict or None
        ``P(n_j, n_{j+1}, n_{j+2})`` keyed by ``CLUSTER3_KEYS``, ``"000"``..``"111"``.
    jam_sizes : ndarray or None
        ``C_n`` for ``n = 1, 2, ...`` stored at index ``n - 1`` (Sec. 4.4).
    extra : dict
        The method's own probabilities (cluster probabilities, ``P_n(v)``, ...), by name.
    """

    method: str
    vmax: int
    p: float
    density: float
    flow: float
    g: np.ndarray
    velocity_distribution: np.ndarray
    ordering: str = "R1234"
    residual: float = 0.0
    iterations: int = 0
    seconds: float = 0.0
    headway_distribution: np.ndarray | None = None
    cluster3_occupation: dict[str, float] | None = None
    jam_sizes: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def mean_velocity(self) -> float:
        """Mean distance moved per car and step (``flow / density``)."""
        return float(np.dot(np.arange(self.vmax + 1), self.g))

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict with the keys the command line prints.

        Returns
        -------
        dict
            Plain numbers and lists; ``headway_distribution``, ``cluster3_occupation`` and
            ``jam_sizes`` only where the method gives them, ``extra`` never.
        """
        out: dict[str, Any] = {
            "method": self.method,
            "vmax": self.vmax,
            "p": self.p,
            "density": self.density,
            "ordering": self.ordering,
            "flow": float(self.flow),
            "mean_velocity": self.mean_velocity,
            "g": plain_list(self.g),
            "velocity_distribution": plain_list(self.velocity_distribution),
            "residual": float(self.residual),
            "iterations": int(self.iterations),
            "seconds": float(self.seconds),
        }
        if self.headway_distribution is not None:
            out["headway_distribution"] = plain_list(self.headway_distribution)
        if self.cluster3_occupation is not None:
            out["cluster3_occupation"] = {k: float(v) for k, v in self.cluster3_occupation.items()}
        if self.jam_sizes is not None:
            out["jam_sizes"] = plain_list(self.jam_sizes)
        return out
