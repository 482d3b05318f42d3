"""Every file the package writes gets the mode the umask gives (0644 under umask 022), not the
private 0600 of a temporary file: a sweep cache file, ``nasch sweep --out``, the n-cluster
W-table cache. (The report directory is checked after ``nasch reproduce --tiny`` in
tests/cli/test_cli_reproduce.py.)"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from nasch.cli import main
from nasch.sweeps import grid, run_sweep
from nasch.theory._windows import transition_entries


@pytest.fixture
def umask_022() -> Iterator[None]:
    """Run the test under umask 022 and restore the caller's umask afterwards."""
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_sweep_cache_files_are_0644(tmp_path, umask_022):
    run_sweep(grid("mf", 1, 0.5, [0.2, 0.4]), client="serial", cache_dir=tmp_path, progress=False)
    files = list(tmp_path.glob("*.json"))
    assert len(files) == 2
    assert {mode(f) for f in files} == {0o644}


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_sweep_out_is_0644(tmp_path, umask_022, suffix):
    out = tmp_path / f"mf{suffix}"
    args = ["sweep", "--kind", "mf", "--vmax", "1", "--p", "0.5", "--density", "0.2"]
    assert main([*args, "--out", str(out), "--serial", "--no-progress"]) == 0
    assert mode(out) == 0o644


def test_cluster_table_cache_is_0644(tmp_path, monkeypatch, umask_022):
    monkeypatch.setenv("NASCH_CACHE_DIR", str(tmp_path))
    # The uncached function: the in-memory cache must not hide the disk write.
    transition_entries.__wrapped__(1, 1, "R2341")
    files = list(tmp_path.glob("cluster-W-*.npz"))
    assert len(files) == 1 and mode(files[0]) == 0o644
    assert not list(tmp_path.glob("*.tmp"))
