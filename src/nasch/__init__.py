"""nasch: the Nagel-Schreckenberg traffic cellular automaton, simulated and solved.

The public API, by layer (data flows left to right)::

    Params -> simulate -> SimulationResult (Estimates) -> sweeps -> figures -> report
    Params-free theories: nasch.theory.{mean_field, paradisical_mean_field, cluster, comf, ...}
"""

from __future__ import annotations

from ._lazy import lazy_getattr
from .estimates import Estimate
from .goe import has_predecessor
from .lattice import format_configuration, parse_configuration
from .params import ORDERINGS, ParameterError, Params

__version__ = "0.1.0"

_LAZY = {
    "simulate": "simulate",
    "SimulationResult": "simulate",
    "spacetime": "simulate",
    "simulate_open_road": "open_road",
    "OpenRoadResult": "open_road",
    "free_flow_lifetime": "lifetime",
    "LifetimeResult": "lifetime",
    "warmup": "_warmup",
}

__all__ = [
    "ORDERINGS",
    "Estimate",
    "ParameterError",
    "Params",
    "__version__",
    "format_configuration",
    "has_predecessor",
    "parse_configuration",
    *_LAZY,
]


__getattr__ = lazy_getattr(
    __name__,
    {**_LAZY, **{m: m for m in ("theory", "exact", "sweeps", "figures", "report", "observables")}},
)
