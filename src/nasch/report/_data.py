"""Data of the report that are not sweep rows, and the report's point function.

Physics is called, never implemented, here: simulations through :mod:`nasch.simulate`,
theories through :mod:`nasch.theory`, the Garden-of-Eden test through :mod:`nasch.goe`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .._results import column
from ..sweeps import Point, safe_evaluate
from ._plan import SPACETIME_DENSITY, SPACETIME_P, SPACETIME_VMAX, Size

__all__ = [
    "ReportData",
    "goe_table",
    "p1_exhaustive",
    "p1_series",
    "report_point",
    "spacetime_data",
    "xi_theory",
]


@dataclass
class ReportData:
    """Everything the figures and claims read: sweep tables by name and extra data."""

    size: Size
    seed: int
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)
    missing: dict[str, str] = field(default_factory=dict)
    #: Per sweep, the densities whose theory rows only draw curves (``SweepSpec.curves``).
    curves: dict[str, tuple[float, ...]] = field(default_factory=dict)

    def table(self, name: str) -> pd.DataFrame:
        """Rows of sweep ``name`` that succeeded (error rows dropped); raises ``LookupError``
        with the reason when the sweep did not run."""
        if name not in self.tables:
            raise LookupError(self.missing.get(name, f"sweep {name} did not run"))
        table = self.tables[name]
        if "error" in table.columns:
            table = table[table["error"].isna()]
        return table.copy()

    def extra(self, name: str) -> Any:
        if name not in self.extras:
            raise LookupError(self.missing.get(name, f"{name} was not computed"))
        return self.extras[name]


def _flow_of(result: Any) -> float:
    return float(getattr(result, "flow", result))


def report_point(point: Point, seed: int) -> dict[str, Any]:
    """The report's point function: :func:`~nasch.sweeps.safe_evaluate`, plus the kind
    ``"deterministic"`` (the flow of the p = 0 limit, Sec. 5.1, or of the p = 1 metastable
    branch, Sec. 5.2), and the correlation-length groups of Sec. 4.3 (``_xi.py``). A failure
    becomes an ``error`` row."""
    from ._plan import XI_KIND

    if point.kind == XI_KIND:
        from ._xi import xi_point

        try:
            return xi_point(point, seed)
        except Exception as exc:
            return {"error": f"{type(exc).__name__}: {exc}"}
    if point.kind != "deterministic":
        return safe_evaluate(point, seed)
    try:
        from .. import theory

        if point.p == 0.0:
            return {"flow": _flow_of(theory.deterministic_flow(point.vmax, 0.0, point.density))}
        if point.p == 1.0:
            return {"flow": _flow_of(theory.p1_stationary_flow(point.vmax, point.density))}
        return {"error": f"ParameterError: deterministic needs p = 0 or 1, got {point.p}"}
    except Exception as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}


def spacetime_data(size: Size, seed: int) -> dict[float, np.ndarray]:
    """Space-time diagrams (time, cell) for the braking probabilities of the report."""
    from ..simulate import spacetime

    cells, steps = size.spacetime
    out = {}
    for k, p in enumerate(SPACETIME_P):
        out[p] = np.asarray(
            spacetime(
                SPACETIME_VMAX,
                p,
                length=cells,
                density=SPACETIME_DENSITY,
                steps=steps,
                warmup=2 * cells,
                seed=seed + k,
            )
        )
    return out


#: The metastable p = 1 state of Sec. 5.2 (vmax = 2, c = 1/3), repeated around a ring, and
#: the same ring with one car stopped.
METASTABLE = "..1" * 10
PERTURBED = "..0" + "..1" * 9


def p1_series(steps: int = 60) -> pd.DataFrame:
    """Flow per step (cars moved / cells) from the metastable state and its perturbation."""
    from ..simulate import spacetime

    frames = []
    for label, config in [(f"{METASTABLE[:9]}...", METASTABLE), ("one car stopped", PERTURBED)]:
        grid = np.asarray(spacetime(2, 1.0, init=config, steps=steps, warmup=0, seed=0))
        flow = np.where(grid > 0, grid, 0).sum(axis=1) / grid.shape[1]
        frames.append(pd.DataFrame({"time": np.arange(len(flow)), "label": label, "flow": flow}))
    return pd.concat(frames, ignore_index=True)


#: Small rings (length, cars) run from every configuration at p = 1, vmax = 2: c > 1/3, and
#: the contrast c = 1/3 where the metastable state exists.
P1_RINGS = {"tiny": ((7, 3), (8, 3), (9, 3)), "default": ((7, 3), (8, 3), (9, 3), (9, 4), (10, 4))}


def p1_exhaustive(size: Size) -> pd.DataFrame:
    """Sec. 5.2 by exhaustion: the flow reached from every configuration (all cells and all
    velocities 0..2, Garden-of-Eden states included) of small rings at p = 1, vmax = 2, after
    ``10 L`` steps, measured over ``3 L`` steps (the dynamics is deterministic)."""
    import itertools

    from ..lattice import format_configuration
    from ..simulate import spacetime

    rows = []
    for length, cars in P1_RINGS.get(size.name, P1_RINGS["default"]):
        flows = []
        for cells in itertools.combinations(range(length), cars):
            for vel in itertools.product(range(3), repeat=cars):
                cfg = format_configuration(np.array(cells), np.array(vel), length)
                grid = np.asarray(
                    spacetime(2, 1.0, init=cfg, steps=3 * length, warmup=10 * length, seed=0)
                )
                flows.append(np.where(grid > 0, grid, 0).sum() / grid.size)
        flows = np.asarray(flows)
        rows.append({"length": length, "cars": cars, "density": cars / length,
                     "configurations": flows.size, "max_flow": float(flows.max()),
                     "moving": int((flows > 0).sum())})  # fmt: skip
    return pd.DataFrame(rows)


#: Fig. 5: a car at rest with a car two cells ahead that moved two cells: both cars would
#: have come from the same cell.
GOE_CONFIG = "..0.2.."


def goe_table() -> pd.DataFrame:
    """Garden-of-Eden test of Fig. 5's window for vmax = 2..5, and of the vmax = 1
    patterns of Sec. 3.4, by :func:`nasch.goe.has_predecessor` (window of an open road)."""
    from ..goe import has_predecessor

    rows = [
        {
            "configuration": GOE_CONFIG,
            "vmax": v,
            "has_predecessor": has_predecessor(GOE_CONFIG, vmax=v, ring=False),
        }
        for v in range(2, 6)
    ]
    for pattern in ("01", "11", "10", ".1", "00"):
        cfg = f"..{pattern}.."
        rows.append(
            {
                "configuration": cfg,
                "vmax": 1,
                "has_predecessor": has_predecessor(cfg, vmax=1, ring=False),
            }
        )
    return pd.DataFrame(rows)


def xi_theory(ps: np.ndarray | None = None) -> pd.DataFrame:
    """Exact vmax = 1 correlation length at c = 1/2 (Sec. 4.3) over a range of p.

    Columns ``p`` and ``correlation_length``: the name the simulation's sweep rows use.
    """
    from ..theory import correlation_length

    ps = np.geomspace(1e-4, 0.9, 40) if ps is None else np.asarray(ps, float)
    xi = [correlation_length(float(p), 0.5) for p in ps]
    return pd.DataFrame({"p": ps, column("correlation_length"): xi})
