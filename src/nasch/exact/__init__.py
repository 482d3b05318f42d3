"""Exact stationary states of finite rings: the ground truth for simulation and theory.

* :func:`exact_stationary`: any ``vmax``, by enumerating the Markov chain of a small ring.
* :func:`ring_vmax1`: ``vmax = 1`` on a ring of any size, in closed form.
* :mod:`nasch.exact.goe_analysis`: Garden-of-Eden counts and minimal forbidden patterns.
"""

from __future__ import annotations

from ._result import CLUSTER3_KEYS, ExactResult
from .enumerate import estimate_states, exact_stationary

__all__ = ["CLUSTER3_KEYS", "ExactResult", "estimate_states", "exact_stationary"]
