"""The import contracts of ``pyproject.toml`` (``[tool.importlinter]``): the layer rules of
``docs/architecture.md``, checked by import-linter's ``lint-imports`` on this source tree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTRACTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
    "contracts"
]


def _lint_imports() -> str:
    # This interpreter's environment first (a virtual environment need not be on PATH).
    path = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    found = shutil.which("lint-imports", path=path)
    if found is None:
        pytest.fail("lint-imports not found: it comes with the dev extra (pip install -e '.[dev]')")
    return found


def test_the_import_contracts_hold():
    # The package of this tree (src/), whatever else is installed; no cache written into it.
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(ROOT / "src"), os.environ.get("PYTHONPATH")) if p
    )}  # fmt: skip
    out = subprocess.run(
        [_lint_imports(), "--config", "pyproject.toml", "--no-cache"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, f"lint-imports failed:\n{out.stdout}\n{out.stderr}"
    assert f"Contracts: {len(CONTRACTS)} kept, 0 broken." in out.stdout, out.stdout


def test_every_contract_is_in_the_architecture_document():
    text = (ROOT / "docs" / "architecture.md").read_text()
    assert len(CONTRACTS) >= 5
    missing = [c["id"] for c in CONTRACTS if f"`{c['id']}`" not in text]
    assert missing == [], "docs/architecture.md, section 'Import contracts', lacks these"


def test_every_docstring_of_the_package_follows_the_numpy_convention():
    # pydocstyle's rules only (ruff's D, numpy convention, as pyproject.toml selects them):
    # the other rule sets grow with ruff's releases, this one is fixed.
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if ruff is None:
        pytest.fail("ruff not found: it comes with the dev extra (pip install -e '.[dev]')")
    out = subprocess.run(
        [ruff, "check", "--select", "D", "--output-format", "concise", "src", "benchmarks"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, f"ruff D:\n{out.stdout}\n{out.stderr}"
