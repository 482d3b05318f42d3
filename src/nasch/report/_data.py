"""Data of the report that are not sweep rows, and :class:`ReportData`, which holds them.

:class:`ReportData` holds them with the sweep tables. Physics is called, never implemented,
here: simulations through :mod:`nasch.simulate`, theories through :mod:`nasch.theory`, the
Garden-of-Eden test through :mod:`nasch.goe`. The report's point function, which makes the
sweep rows, is :func:`nasch.report._stages.report_point`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .._results import column
from ..goe import has_predecessor
from ..lattice import format_configuration
from ..simulate import spacetime
from ..theory import correlation_length
from ._plan import SPACETIME_DENSITY, SPACETIME_P, SPACETIME_VMAX
from ._spec import Size

__all__ = [
    "ReportData",
    "goe_table",
    "p1_exhaustive",
    "p1_series",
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
        """Return the rows of sweep ``name`` that succeeded (error rows dropped), as a copy.

        Parameters
        ----------
        name : str
            Name of the sweep.

        Returns
        -------
        DataFrame
            A copy of the sweep's table without its error rows.

        Raises
        ------
        LookupError
            With the reason (from ``missing``) when the sweep did not run.
        """
        if name not in self.tables:
            raise LookupError(self.missing.get(name, f"sweep {name} did not run"))
        table = self.tables[name]
        if "error" in table.columns:
            table = table[table["error"].isna()]
        return table.copy()

    def extra(self, name: str) -> Any:
        """Return the extra data ``name`` (not sweep rows: ``"goe"``, ``"p1_series"``, ...).

        Parameters
        ----------
        name : str
            Key of :attr:`extras`.

        Returns
        -------
        object
            The data, as computed (the object itself, not a copy).

        Raises
        ------
        LookupError
            With the reason (from ``missing``) when they were not computed.
        """
        if name not in self.extras:
            raise LookupError(self.missing.get(name, f"{name} was not computed"))
        return self.extras[name]


def spacetime_data(size: Size, seed: int) -> dict[float, np.ndarray]:
    """Compute the space-time diagrams (time, cell) for the braking probabilities of the report.

    One diagram per p of ``SPACETIME_P`` at ``SPACETIME_VMAX`` and ``SPACETIME_DENSITY``,
    after a warm-up of twice the ring length.

    Parameters
    ----------
    size : Size
        Report size; its ``spacetime`` gives the cells and the steps shown.
    seed : int
        Base seed; the k-th braking probability uses ``seed + k``.

    Returns
    -------
    dict of float to ndarray
        Braking probability -> diagram of shape (steps, cells) (``-1`` empty, else velocity).
    """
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
    """Compute the flow per step (cars moved / cells) from the metastable state and its variant.

    vmax = 2, p = 1, from :data:`METASTABLE` and from :data:`PERTURBED` (its perturbation:
    one car stopped), without warm-up.

    Parameters
    ----------
    steps : int, default 60
        Steps run from each start.

    Returns
    -------
    DataFrame
        Columns ``time``, ``label`` (the start) and ``flow``, one row per step and start.
    """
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
    """Compute Sec. 5.2 by exhaustion: the flow reached from every configuration of small rings.

    Every configuration (all cells and all velocities 0..2, Garden-of-Eden states included)
    of the rings of :data:`P1_RINGS` is run at p = 1, vmax = 2: after ``10 L`` steps, the flow
    is measured over ``3 L`` steps (the dynamics is deterministic).

    Parameters
    ----------
    size : Size
        Report size; its name picks the rings (``"default"`` for a size not listed).

    Returns
    -------
    DataFrame
        One row per ring: ``length``, ``cars``, ``density``, ``configurations``,
        ``max_flow`` and ``moving`` (configurations whose flow stays positive).
    """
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
    """Run the Garden-of-Eden test of Fig. 5's window for vmax = 2..5 and of Sec. 3.4's patterns.

    The vmax = 1 patterns are ``01``, ``11``, ``10``, ``.1`` and ``00``, each inside
    ``..<pattern>..``; the test is :func:`nasch.goe.has_predecessor` on the window of an
    open road.

    Returns
    -------
    DataFrame
        Columns ``configuration``, ``vmax`` and ``has_predecessor``, one row per test.
    """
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
    """Compute the exact vmax = 1 correlation length at c = 1/2 (Sec. 4.3) over a range of p.

    Parameters
    ----------
    ps : array_like, optional
        Braking probabilities; by default 40 values geometrically spaced from 1e-4 to 0.9.

    Returns
    -------
    DataFrame
        Columns ``p`` and ``correlation_length``: the name the simulation's sweep rows use.
    """
    ps = np.geomspace(1e-4, 0.9, 40) if ps is None else np.asarray(ps, float)
    xi = [correlation_length(float(p), 0.5) for p in ps]
    return pd.DataFrame({"p": ps, column("correlation_length"): xi})
