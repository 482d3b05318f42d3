"""The Monte Carlo engine: compiled update, measurement and replica driver.

=================  ==========================================================================
``rng``            lane-parallel xoshiro256++ streams, seeded from a ``SeedSequence``
``update``         the per-car loops and the ring's kernels (R1-R4), the scheme table and
                   :func:`~.update.make_rule`, the one rule of every road
``measure``        measurement passes over one configuration (histograms of counts)
``driver``         ``run_replicas`` (replicas on threads, warm-up, measurement) and
                   ``run_spacetime`` (one ring, recorded step by step), ``run_until_stop``
                   (replicas until the first car at rest: the free-flow lifetime)
``open_road``      the open road's kernels and its driver ``run_open``
``backend``        the seam to the layers above: :class:`~.backend.Backend`, ``BACKENDS``
``groups``         the driver's grouped arguments: ``Config``, ``Rule``, ``Plan``,
                   ``Counters`` (and ``Counts``, the counters with their plan)
``_jit``           ``jit``: ``njit`` with a disk cache keyed on all engine sources
=================  ==========================================================================

Everything here is private to the package: :mod:`nasch.simulate`, :mod:`nasch.lifetime` and
:mod:`nasch.open_road` are the public entry points, and they advance a road only through a
:class:`~.backend.Backend`.
See ``docs/architecture.md`` for how to add an update scheme or a braking law.
"""

from __future__ import annotations

from .backend import BACKENDS, CPU, Backend, get_backend
from .driver import run_replicas, run_spacetime, run_until_stop
from .groups import Config, Counters, Counts, Plan, Rule, no_observables
from .rng import seed_lanes
from .update import SCHEMES, make_rule

__all__ = [
    "BACKENDS",
    "CPU",
    "SCHEMES",
    "Backend",
    "Config",
    "Counters",
    "Counts",
    "Plan",
    "Rule",
    "get_backend",
    "make_rule",
    "no_observables",
    "run_replicas",
    "run_spacetime",
    "run_until_stop",
    "seed_lanes",
]
