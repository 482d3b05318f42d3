"""The tests that depend on LAPACK's last bits also pass with another OpenBLAS kernel set.

OpenBLAS picks its kernels for the processor at run time (``OPENBLAS_CORETYPE`` overrides the
choice), and the kernel sets round differently: a test that pins a solver's output tighter
than the problem's conditioning allows passes on one machine and fails on the next (a fit in
the golden outputs and COMF's free-flow sum rules did). This module reruns such tests in a
subprocess under a core type that this CPU can run and that differs from the one in use.

The numba kernels are not exercised this way: they count in integers, so the CPU they are
compiled for (``NUMBA_CPU_NAME``) cannot change a Monte Carlo number, and testing that would
cost a cold compile.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The reruns: the golden outputs that pass through LAPACK (the fit of the correlation length,
#: the exact chain's sparse LU, the theories' Newton solves) and COMF's checks in free flow,
#: where ``(I - R)^-1`` has condition 1e9. About 30 s on a warm numba cache.
_GOLDEN = "tests/golden/test_golden.py::"
_SMALL_P = "tests/theory/test_comf_small_p.py::"
SELECTION = [
    _GOLDEN + "test_monte_carlo_and_exact_output_is_bit_identical[sim-all-r1234]",
    _GOLDEN + "test_monte_carlo_and_exact_output_is_bit_identical[exact-ring]",
    _GOLDEN + "test_theory_output_is_unchanged",
    _GOLDEN + "test_dispatched_tolerance_covers_the_fit",
    _SMALL_P + "test_free_flow_sum_rules_and_self_consistency",
    _SMALL_P + "test_g_is_stochastic_near_null_recurrence",
]

#: OpenBLAS core types to try, by architecture, each with the CPU features (numpy's names) it
#: needs: a kernel set the CPU lacks would die of an illegal instruction. The first that runs
#: and differs from the one in use is taken (SkylakeX last: where it is the default, Haswell
#: is the natural other choice).
CORE_TYPES: dict[str, list[tuple[str, tuple[str, ...]]]] = {
    "x86_64": [
        ("Haswell", ("AVX2", "FMA3")),
        ("Sandybridge", ("AVX",)),
        ("Nehalem", ("SSE42",)),
        ("Prescott", ("SSE3",)),
        ("SkylakeX", ("AVX512F", "AVX512_SKX")),
    ],
    "aarch64": [("NEOVERSEN1", ("ASIMD",)), ("ARMV8", ())],
}
CORE_TYPES["AMD64"] = CORE_TYPES["x86_64"]
CORE_TYPES["arm64"] = CORE_TYPES["aarch64"]

#: Prints, as JSON, the core types of the OpenBLAS libraries that numpy and scipy load, after
#: running LAPACK through both (so that a kernel set this CPU cannot run fails here).
_PROBE = r"""
import ctypes, json
from pathlib import Path
import numpy as np
import scipy, scipy.linalg

np.linalg.lstsq(np.vander(np.arange(6.0), 2), np.arange(6.0), rcond=None)
scipy.linalg.solve(np.diag([2.0, 3.0, 4.0]), np.ones(3))
try:
    from threadpoolctl import threadpool_info
except ImportError:
    threadpool_info = None
names = set()
if threadpool_info is not None:
    names = {i.get("architecture") or "?" for i in threadpool_info()
             if i.get("internal_api") == "openblas"}
else:
    # The libraries bundled with the wheels (what threadpoolctl would find).
    for pkg in (np, scipy):
        root = Path(pkg.__file__).parent
        libs = [*root.parent.glob(root.name + ".libs/*openblas*"), *root.glob(".dylibs/*openblas*")]
        for lib in libs:
            try:
                handle = ctypes.CDLL(str(lib))
            except OSError:
                continue
            for symbol in ("openblas_get_corename", "openblas_get_corename64_",
                           "scipy_openblas_get_corename", "scipy_openblas_get_corename64_"):
                get = getattr(handle, symbol, None)
                if get is not None:
                    get.restype = ctypes.c_char_p
                    names.add(get().decode())
                    break
print(json.dumps(sorted(names)))
"""


def _environment(core: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    if core is not None:
        env["OPENBLAS_CORETYPE"] = core
    return env


def _core_names(core: str | None) -> list[str] | None:
    """Lower-case core types loaded under ``OPENBLAS_CORETYPE=core``; None if that crashed."""
    run = subprocess.run(
        [sys.executable, "-c", _PROBE],
        env=_environment(core),
        capture_output=True,
        text=True,
        timeout=120,
    )
    if run.returncode != 0:
        return None
    return [name.lower() for name in json.loads(run.stdout)]


def _cpu_has(features: tuple[str, ...]) -> bool:
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as known
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as known
    return all(known.get(name, False) for name in features)


def other_core_type() -> tuple[str, list[str], list[str]]:
    """``(core type, default core names, its core names)``, or a skip saying why there is none."""
    default = _core_names(None)
    if not default:
        pytest.skip(f"numpy and scipy load no OpenBLAS whose core type can be read ({default})")
    candidates = CORE_TYPES.get(platform.machine())
    if candidates is None:
        pytest.skip(f"no OpenBLAS core types listed for the architecture {platform.machine()}")
    tried = []
    for core, features in candidates:
        if core.lower() in default or not _cpu_has(features):
            continue
        names = _core_names(core)
        tried.append(f"{core}: {names}")
        # Accepted when every library switched (an unknown name would keep the default).
        if names and not set(names) & set(default):
            return core, default, names
    pytest.skip(f"no OpenBLAS core type other than {default} runs on this CPU (tried {tried})")


def test_lapack_dependent_tests_pass_with_another_openblas_kernel_set():
    core, default, names = other_core_type()
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *SELECTION],
        cwd=ROOT,
        env=_environment(core),
        capture_output=True,
        text=True,
        timeout=600,
    )
    report = f"OPENBLAS_CORETYPE={core} ({default} -> {names}):\n{run.stdout[-4000:]}"
    assert run.returncode == 0, report
    assert " passed" in run.stdout and "skipped" not in run.stdout, report
