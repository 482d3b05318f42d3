"""The compiled kernels equal their own Python source run without numba, bit for bit.

With ``NUMBA_DISABLE_JIT=1`` every ``@njit`` function runs as plain Python (``prange`` as
``range``), so a subprocess with that setting runs the very source lines of the engine that the
compiled run executes as machine code. Equal numbers show that the compiled code does what its
source says (no integer width, wrap-around or fast-math difference), and they let line
coverage see the kernels. Only the public API is used: ``nasch.simulate.simulate`` and
``nasch.simulate.spacetime`` (and ``nasch.theory.cluster``, whose window enumeration is
compiled). Run as a script, this file prints the summaries of all cases.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import numba
import numpy as np
import pytest

ALL = ("flow", "detector", "headway", "jams", "correlation", "clusters")
TINY = dict(steps=24, warmup=6, seed=7)

#: (name, function, args, keyword arguments): every observable, both orderings, p = 0, p = 1
#: and 0 < p < 1, one replica and several, named and string starts, and the space-time diagram.
CASES = [
    ("all-r1234", "simulate", (2, 0.5), dict(length=23, density=0.35, replicas=2,
        observables=ALL, correlation_range=4, cluster_size=2, sample_every=2, **TINY)),
    ("all-r2341-one-replica", "simulate", (3, 0.25), dict(length=19, cars=6, replicas=1,
        ordering="R2341", observables=ALL, correlation_range=3, cluster_size=3,
        init="random-velocities", **TINY)),
    ("p0-megajam", "simulate", (3, 0.0), dict(length=20, cars=5, replicas=2, init="megajam",
        **TINY)),
    # Identical deterministic replicas: zero error bars (the correlation-length fit is then
    # unweighted).
    ("p1-homogeneous", "simulate", (2, 1.0), dict(length=18, cars=7, replicas=3,
        init="homogeneous", observables=ALL, correlation_range=9, cluster_size=1, **TINY)),
    ("string-start", "simulate", (2, 0.3), dict(init="..1..2...0.1....2.", replicas=2,
        **TINY)),
    # More cars than one block of random numbers, and a full ring (one jam of all cars).
    ("many-cars", "simulate", (1, 0.5), dict(length=90, cars=70, replicas=1, **TINY)),
    ("full-ring", "simulate", (2, 0.5), dict(length=9, cars=9, replicas=2, **TINY)),
    ("empty-ring", "simulate", (1, 0.5), dict(length=8, cars=0, replicas=2, **TINY)),
    # Random-sequential update: every observable it defines, p = 1 (car choices only).
    ("random-sequential", "simulate", (2, 0.5), dict(length=23, density=0.35, replicas=2,
        observables=ALL, correlation_range=4, cluster_size=2, sample_every=2,
        update="random-sequential", **TINY)),
    ("random-sequential-p1", "spacetime", (2, 1.0), dict(length=15, cars=5, steps=6,
        seed=3, update="random-sequential")),
    ("spacetime", "spacetime", (3, 0.4), dict(length=25, density=0.3, steps=12, warmup=5,
        seed=6)),
    ("spacetime-p1-string", "spacetime", (2, 1.0), dict(init="..1..1..1..0", steps=8)),
    # The n-cluster theory enumerates its window transitions with compiled kernels too.
    ("cluster-r1234", "cluster", (2, 0.5, 0.3), dict(n=2, ordering="R1234")),
    ("cluster-r2341", "cluster", (1, 0.25, [0.2, 0.6]), dict(n=3)),
]  # fmt: skip

#: Result fields beyond ``to_json()`` that come straight from the kernels' arrays.
RAW_FIELDS = ("final_positions", "final_velocities", "correlation", "clusters")


def _plain(x):
    if hasattr(x, "value") and hasattr(x, "stderr"):  # an Estimate
        return [_plain(x.value), _plain(x.stderr)]
    if isinstance(x, np.ndarray | np.generic):
        return x.tolist()
    return x


def summaries() -> dict[str, str]:
    """Each case's output as a JSON string: floats written exactly (``repr``), NaN as NaN."""
    from nasch.simulate import simulate, spacetime
    from nasch.theory import cluster

    funcs = {"simulate": simulate, "spacetime": spacetime, "cluster": cluster}
    out = {}
    with warnings.catch_warnings():
        # Pure-Python xoshiro on NumPy uint64 scalars wraps, as intended, with a warning.
        warnings.simplefilter("ignore", RuntimeWarning)
        for name, func, args, kwargs in CASES:
            result = funcs[func](*args, **kwargs)
            if func == "spacetime":
                data = result.tolist()
            elif func == "cluster":
                results = result if isinstance(result, list) else [result]
                data = [{k: v for k, v in r.to_json().items() if k != "seconds"} for r in results]
            else:
                data = result.to_json()
                data["raw"] = {f: _plain(getattr(result, f, None)) for f in RAW_FIELDS}
            out[name] = json.dumps(data, sort_keys=True, default=_plain)
    out["jit_disabled"] = bool(numba.config.DISABLE_JIT)
    return out


def test_kernels_without_jit_give_the_compiled_numbers_bit_for_bit(tmp_path, monkeypatch):
    if numba.config.DISABLE_JIT:
        pytest.skip("this process runs without numba too: nothing compiled to compare with")
    # Fresh theory caches, so that the subprocess enumerates the windows itself.
    monkeypatch.setenv("NASCH_CACHE_DIR", str(tmp_path / "compiled"))
    compiled = summaries()
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "NASCH_CACHE_DIR": str(tmp_path / "pure")}
    proc = subprocess.run(
        [sys.executable, __file__], env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    pure = json.loads(proc.stdout)
    assert pure.pop("jit_disabled") is True and compiled.pop("jit_disabled") is False
    assert pure.keys() == compiled.keys()
    for name in compiled:
        assert pure[name] == compiled[name], name
    assert list((tmp_path / "pure").glob("cluster-W-*.npz")), "the windows were not enumerated"
    # The cases are not trivial: moving cars, and different numbers for different cases.
    flows = {json.loads(compiled[n])["flow"]["value"] for n, f, _, _ in CASES if f == "simulate"}
    assert len(flows) >= 5


if __name__ == "__main__":
    print(json.dumps(summaries()))
