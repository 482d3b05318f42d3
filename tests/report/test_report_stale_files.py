"""A report never keeps an earlier run's figure or table next to a page that calls it
unavailable, and never deletes a file the user put in its directory."""

from __future__ import annotations

from nasch.report import FIGURES, SIZES, SweepSpec
from nasch.report._stages import Plan, SweepRun, stage_figures, stage_tables
from nasch.sweeps import grid

SWEEP = "vmax1_p0.5"


def _plan(tmp_path) -> Plan:
    spec = SweepSpec(SWEEP, "test", grid("mf", 1, 0.5, [0.2, 0.5]))
    return Plan(out=tmp_path, size=SIZES["tiny"], seed=0, sweeps=[spec])


def _earlier_run(out) -> list:
    """The files an earlier, complete run left: every figure's and the sweep's table."""
    (out / "figures").mkdir()
    (out / "tables").mkdir()
    stale = [out / "tables" / f"{SWEEP}.csv"]
    for job in FIGURES:
        stale += [out / "figures" / f"{job.stem}.{ext}" for ext in ("png", "svg", "csv")]
    for path in stale:
        path.write_text("from an earlier run")
    return stale


def _user_files(out) -> dict:
    files = {
        out / "my-notes.txt": "keep me",
        out / "figures" / "mine.png": "not ours",
        out / "tables" / "mine.csv": "a,b",
        out / "figures" / f"{FIGURES[0].stem}.pdf": "a format the report does not write",
    }
    for path, text in files.items():
        path.write_text(text)
    return files


def test_a_failed_sweep_and_undrawn_figures_leave_no_earlier_files(tmp_path):
    plan = _plan(tmp_path)
    stale = _earlier_run(tmp_path)
    user = _user_files(tmp_path)
    runs = [SweepRun(plan.sweeps[0], missing=f"sweep {SWEEP} failed: boom")]
    data, _ = stage_tables(plan, runs, progress=False)
    assert not (tmp_path / "tables" / f"{SWEEP}.csv").exists()
    figures = stage_figures(plan, data)
    assert any(f.files is None for f in figures)
    for fig in figures:
        files = [tmp_path / "figures" / f"{fig.stem}.{ext}" for ext in ("png", "svg", "csv")]
        if fig.files is None:
            assert not any(p.exists() for p in files), fig.stem
        else:  # drawn from the extra data: this run's files
            assert all(p.read_bytes() != b"from an earlier run" for p in files), fig.stem
    assert all(not p.exists() or p.read_bytes() != b"from an earlier run" for p in stale)
    for path, text in user.items():
        assert path.read_text() == text, path
