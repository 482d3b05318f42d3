"""The Monte Carlo engine: compiled update, measurement and replica driver.

=================  ==========================================================================
``rng``            lane-parallel xoshiro256++ streams, seeded from a ``SeedSequence``
``update``         the update kernels (R1-R4), the scheme table and :func:`~.update.step`,
                   the one place where a rule chooses its kernel; :func:`~.update.make_rule`
``measure``        measurement passes over one configuration (histograms of counts)
``driver``         ``run_replicas`` (replicas in ``prange``, warm-up, measurement) and
                   ``run_spacetime`` (one ring, recorded step by step), ``run_until_stop``
                   (replicas until the first car at rest: the free-flow lifetime)
``groups``         the driver's grouped arguments: ``Config``, ``Rule``, ``Plan``,
                   ``Counters`` (and ``Counts``, the counters with their plan)
``_jit``           ``jit``: ``njit`` with a disk cache keyed on all engine sources
=================  ==========================================================================

Everything here is private to the package: :mod:`nasch.simulate` is the public entry point.
See ``docs/architecture.md`` for how to add an update scheme or a braking law.
"""

from __future__ import annotations

from .driver import run_replicas, run_spacetime, run_until_stop
from .groups import Config, Counters, Counts, Plan, Rule, no_observables
from .rng import seed_lanes
from .update import SCHEMES, make_rule

__all__ = [
    "SCHEMES",
    "Config",
    "Counters",
    "Counts",
    "Plan",
    "Rule",
    "make_rule",
    "no_observables",
    "run_replicas",
    "run_spacetime",
    "run_until_stop",
    "seed_lanes",
]
