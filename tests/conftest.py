"""Shared test configuration.

The test tree mirrors the package (``tests/engine`` for ``nasch.engine``, ``tests/theory``
for ``nasch.theory``, ...). This file's directory is put on ``sys.path`` by pytest, so every
test can import the literal reference implementation as ``from reference import ...`` and
the helpers of the kernel tests (starts, cells, the kernels' numbers, the invariants) as
``from kernel_helpers import ...``.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# The notice while numba compiles appears only on a cache miss, i.e. in whichever test first
# runs a kernel on a cold cache (CI) and in none on a warm one: off, so that every test sees
# the same stderr either way. tests/test_compile_notice.py turns it on where it is tested.
os.environ["NASCH_COMPILE_NOTICE"] = "0"

# Hypothesis: a fixed, modest budget in CI so the suite's time does not vary from run to run.
settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
