"""Every file the package writes gets the mode the umask gives (0644 under umask 022), not the
private 0600 of a temporary file: a sweep cache file, ``nasch sweep --out``, the n-cluster
W-table cache. (The report directory is checked after ``nasch reproduce --tiny`` in
tests/cli/test_cli_reproduce.py.) A file that cannot be written stops the report."""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.figure import Figure

from nasch._io import WriteError
from nasch.cli import main
from nasch.report import SIZES, SweepSpec
from nasch.report._data import ReportData
from nasch.report._figures import FigureJob
from nasch.report._stages import Plan, draw_figure, stage_sweeps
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


# A file that cannot be written (a full disk) stops the report with that error: it is not a
# sweep that failed or a figure that could not be drawn, which the page would report as
# "not available" as if the run had been fine. Simulated by ``os.fsync`` failing.


@pytest.fixture
def full_disk(monkeypatch) -> None:
    def fsync(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", fsync)


def test_a_full_disk_stops_the_report_sweeps(tmp_path, full_disk):
    spec = SweepSpec("vmax1_p0.5", "test", grid("mf", 1, 0.5, [0.2, 0.5]))
    plan = Plan(out=tmp_path, size=SIZES["tiny"], seed=0, sweeps=[spec])
    with pytest.raises(WriteError, match="No space left on device") as info:
        stage_sweeps(plan, "serial", progress=False)
    assert info.value.filename.startswith(str(tmp_path / "cache"))
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_full_disk_stops_the_report_figures(tmp_path, full_disk):
    def build(data):
        return Figure(), pd.DataFrame({"x": [1]})

    job = FigureJob("fig", "Fig. 1", "a figure", build)
    with pytest.raises(WriteError, match="No space left on device") as info:
        draw_figure(job, ReportData(size=SIZES["tiny"], seed=0), tmp_path)
    assert info.value.filename == str(tmp_path / "figures" / "fig.png")
    assert not list(tmp_path.rglob("*.tmp"))
