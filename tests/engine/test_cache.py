"""The disk cache of compiled code follows every engine source file, not only the caller's.

numba stamps a cached function with its own file; the driver inlines kernels of other files.
This test copies the package, runs it in a fresh interpreter (compiling and caching), edits a
kernel file that the cached driver calls but that is not the driver's file, and requires a
new interpreter to see the edited kernel instead of loading the stale machine code.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nasch

SCRIPT = (
    "import json; from nasch.simulate import spacetime; "
    "print(json.dumps(spacetime(2, 0.0, init='..1...1...', steps=3).tolist()))"
)
#: R1 in the parallel kernels; the edit stops every car but the last (handled apart).
ORIGINAL, EDITED = "vm = np.int32(vmax)", "vm = np.int32(0)"


def _run(root: Path) -> list:
    env = dict(os.environ)
    env.update(
        PYTHONPATH=str(root / "src"),
        NUMBA_CACHE_DIR=str(root / "cache"),
        NUMBA_DISABLE_JIT="0",
        PYTHONDONTWRITEBYTECODE="1",
    )
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def test_editing_an_inlined_kernel_invalidates_the_cached_driver(tmp_path):
    package = Path(nasch.__file__).parent
    shutil.copytree(
        package, tmp_path / "src" / "nasch", ignore=shutil.ignore_patterns("__pycache__")
    )
    before = _run(tmp_path)
    assert before[1] == [-1, -1, -1, -1, 2, -1, -1, -1, 2, -1]  # both cars accelerate
    cached = list((tmp_path / "cache").rglob("driver._spacetime_parallel-*.nbi"))
    assert cached, "the first run did not cache the spacetime recorder"
    assert _run(tmp_path) == before  # cached code, same result

    update = tmp_path / "src" / "nasch" / "engine" / "update.py"
    text = update.read_text()
    assert ORIGINAL in text
    update.write_text(text.replace(ORIGINAL, EDITED))
    after = _run(tmp_path)
    assert after[0] == before[0]
    # Car 0 (cell 2) can no longer move; car 1 (the last car) still accelerates.
    assert after[1] == [-1, -1, 0, -1, -1, -1, -1, -1, 2, -1]
