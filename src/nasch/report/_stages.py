"""The report's named stages: plan → sweeps → tables → figures → claims → page.

Each stage is a function with explicit inputs and outputs, so a test can run one alone on
data of its own; :func:`nasch.report.reproduce` is their composition. Every file goes through
:func:`nasch._io.atomic_write`. The sweeps stage runs :func:`report_point`, the report's
point function, on every point.
"""

from __future__ import annotations

import os
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._io import FileError, atomic_write, check_output_dir
from .._warmup import kernels_for_point, warmup
from ..figures import save_figure
from ..sweeps import ClusterLost, run_sweep, safe_evaluate
from ._claims import Claim, evaluate_claims
from ._claims_p0 import p0_structures
from ._data import (
    ReportData,
    goe_table,
    p1_exhaustive,
    p1_series,
    spacetime_data,
    xi_theory,
)
from ._figures import FIGURES, FigureJob
from ._html import render_index
from ._misprints import Misprint, evaluate_misprints
from ._plan import check_size, describe, sweep_plan
from ._spec import Size, SweepSpec

__all__ = [
    "FigureOutcome",
    "Plan",
    "SweepRun",
    "report_point",
    "stage_claims",
    "stage_figures",
    "stage_misprints",
    "stage_page",
    "stage_plan",
    "stage_sweeps",
    "stage_tables",
]

#: Files of the report that are not figures or sweep tables (link text -> path).
FILES = {
    "claims table (CSV)": "claims.csv",
    "misprints of the paper (CSV)": "misprints.csv",
    "sweep run times (CSV)": "sweeps.csv",
}


@dataclass(frozen=True)
class Plan:
    """What a report computes and where it goes: directory, size, base seed, sweeps."""

    out: Path
    size: Size
    seed: int
    sweeps: list[SweepSpec]


@dataclass(frozen=True)
class SweepRun:
    """One sweep's outcome: its table, or why there is none."""

    spec: SweepSpec
    table: pd.DataFrame | None = None
    missing: str | None = None


@dataclass(frozen=True)
class FigureOutcome:
    """One figure of the page: its files when drawn, else why it is missing.

    ``files`` (png, svg, csv paths relative to the report) when drawn, else ``missing`` (the
    reason).
    """

    stem: str
    title: str
    caption: str
    files: dict[str, str] | None = None
    missing: str | None = None

    @property
    def status(self) -> str:
        """``"ok"`` or ``"not available: <reason>"``."""
        return "ok" if self.missing is None else f"not available: {self.missing}"


def _reason(exc: Exception) -> str:
    # A LookupError's message is the reason itself (e.g. "sweep x did not run").
    text = str(exc) if isinstance(exc, LookupError) else f"{type(exc).__name__}: {exc}"
    return text.strip("'")


def _csv(table: pd.DataFrame) -> str:
    return table.to_csv(index=False)


def _remove_stale(out: Path, paths: list[str]) -> None:
    """Delete the report's own files ``paths`` (relative to ``out``) that this run did not write.

    So the page never sits next to an earlier run's figure or table it calls unavailable.
    Only the names the report itself writes are given here: files the user put in the
    directory are never touched.
    """
    for path in paths:
        (out / path).unlink(missing_ok=True)


def stage_plan(out: str | Path, *, size: str | Size, seed: int) -> Plan:
    """Return the plan of a report at ``size`` with base ``seed``, written to ``out``.

    Parameters
    ----------
    out : path
        Report directory (not created here; checked: an empty path, a file or an unwritable
        place is a :class:`~nasch.params.ParameterError` before anything runs).
    size : str or Size
        ``"tiny"``, ``"quick"``, ``"full"`` or a :class:`Size`.
    seed : int
        Base seed of every sweep.

    Returns
    -------
    Plan
        The checked directory, the :class:`Size`, the seed and :func:`sweep_plan` of the size.

    Raises
    ------
    ParameterError
        If ``out`` is not a usable directory or ``size`` an unknown name.
    """
    spec_size = check_size(size)
    out = check_output_dir("out", os.fspath(out))
    return Plan(out=out, size=spec_size, seed=seed, sweeps=sweep_plan(spec_size))


#: The report's point function: the sweeps' own (every kind the report runs is a sweep kind,
#: the correlation-length groups and the deterministic limits included), a failure a row.
report_point = safe_evaluate


def _compile_first(plan: Plan) -> None:
    """Compile every kernel the report runs, once, before the first sweep's progress bar.

    The correlation-length points and the space-time diagrams run the ring's kernels.
    """
    names = {"simulate", "simulate-cells", "spacetime"}
    for spec in plan.sweeps:
        for pt in spec.points:
            names.update(kernels_for_point(pt.kind, pt.vmax, pt.p, dict(pt.options)))
    warmup(sorted(names), jobs=1)


def stage_sweeps(plan: Plan, client: Any, *, progress: bool = True) -> list[SweepRun]:
    """Run every sweep of ``plan`` on ``client``, cached in ``plan.out / "cache"``.

    Every kernel is compiled first, once.

    A sweep that fails as a whole becomes a :class:`SweepRun` with ``missing`` set; a point
    that fails is an error row of its table. A file that cannot be written or read (a full
    disk: :class:`~nasch._io.FileError`) stops the report instead: the sweep did not fail;
    so does a lost Dask scheduler or no worker alive (:class:`~nasch.sweeps.ClusterLost`,
    named with the sweep): every sweep after it would fail the same way.

    Parameters
    ----------
    plan : Plan
        The report's plan.
    client : object
        Where the sweeps run (an open client, :func:`nasch.sweeps.open_client`).
    progress : bool, default True
        Show a progress bar per sweep.

    Returns
    -------
    list of SweepRun
        One per sweep of the plan, in order.

    Raises
    ------
    FileError
        If a file cannot be written or read.
    ClusterLost
        If the scheduler is lost or no worker is alive.
    """
    _compile_first(plan)
    runs = []
    for spec in plan.sweeps:
        try:
            table = run_sweep(
                spec.points,
                func=report_point,
                seed=plan.seed,
                client=client,
                cache_dir=plan.out / "cache",
                progress=progress,
                name=spec.name,
            )
        except FileError:
            raise
        except ClusterLost as exc:
            raise ClusterLost(f"sweep {spec.name}: {exc}") from None
        except Exception as exc:
            runs.append(SweepRun(spec, missing=f"sweep {spec.name} failed: {_reason(exc)}"))
            continue
        runs.append(SweepRun(spec, table=table))
    return runs


def _failed(table: pd.DataFrame) -> int | str:
    """Return the number of error rows, with the first error when there are any."""
    failed = int(table["error"].notna().sum()) if "error" in table else 0
    if not failed:
        return 0
    first = table.loc[table["error"].notna(), ["kind", "density", "error"]].iloc[0]
    return f"{failed} (e.g. {first['kind']} c={first['density']:g}: {first['error'][:120]})"


def sweep_row(run: SweepRun, table_path: str | None) -> dict[str, Any]:
    """Return the row of ``sweeps.csv`` and of the page's sweep table for one sweep.

    Parameters
    ----------
    run : SweepRun
        The sweep's outcome.
    table_path : str or None
        Path of its table relative to the report, ``None`` when there is none.

    Returns
    -------
    dict
        ``name``, ``purpose``, ``parameters`` (:func:`describe`), ``points``; then
        ``missing`` for a sweep without a table, else the table's ``attrs["sweep"]``
        (run times, cache counts, executor), ``compute_seconds``, ``failed`` and ``table``.
    """
    spec = run.spec
    row: dict[str, Any] = {
        "name": spec.name,
        "purpose": spec.purpose,
        "parameters": describe(spec.points),
        "points": len(spec.points),
    }
    if run.table is None:
        return {**row, "missing": run.missing}
    row.update(run.table.attrs["sweep"])
    row["compute_seconds"] = float(run.table["seconds"].sum()) if len(run.table) else 0.0
    return {**row, "failed": _failed(run.table), "table": table_path}


def _extras(data: ReportData, progress: bool) -> None:
    """Compute the data that are not sweep rows; a failure is recorded in ``data.missing``."""
    jobs = {
        "spacetime": lambda: spacetime_data(data.size, data.seed),
        "p1_series": p1_series,
        "goe": goe_table,
        "p1_exhaustive": lambda: p1_exhaustive(data.size),
        "xi_theory": xi_theory,
        # The figure's curve: 120 values of p (the claim reads the 40 of ``xi_theory``).
        "xi_curve": lambda: xi_theory(np.geomspace(1e-4, 0.9, 120)),
        "p0_structures": lambda: p0_structures(data.size, data.seed),
    }
    for name, job in jobs.items():
        try:
            data.extras[name] = job()
        except Exception as exc:
            data.missing[name] = _reason(exc)
            if progress:
                print(f"nasch reproduce: {name} not available: {exc}", file=sys.stderr)


def stage_tables(
    plan: Plan, runs: list[SweepRun], *, progress: bool = True
) -> tuple[ReportData, list[dict[str, Any]]]:
    """Write ``tables/<sweep>.csv`` and ``sweeps.csv``; gather the data of figures and claims.

    A sweep without a table has its earlier table removed; the extra data (space-time
    diagrams, exhaustive rings, ...) are computed here, a failure recorded in ``missing``
    (and printed when ``progress``).

    Parameters
    ----------
    plan : Plan
        The report's plan.
    runs : list of SweepRun
        The outcomes of :func:`stage_sweeps`.
    progress : bool, default True
        Print the extra data that could not be computed to stderr.

    Returns
    -------
    data : ReportData
        The sweep tables (failed sweeps in ``missing``) and the extra data.
    sweeps : list of dict
        One row per sweep (:func:`sweep_row`), as written to ``sweeps.csv``.
    """
    data = ReportData(size=plan.size, seed=plan.seed)
    rows = []
    for run in runs:
        path = None
        if run.table is not None:
            data.tables[run.spec.name] = run.table
            data.curves[run.spec.name] = run.spec.curves
            path = f"tables/{run.spec.name}.csv"
            atomic_write(plan.out / path, _csv(run.table))
        else:
            data.missing[run.spec.name] = run.missing
            _remove_stale(plan.out, [f"tables/{run.spec.name}.csv"])
        rows.append(sweep_row(run, path))
    atomic_write(plan.out / "sweeps.csv", _csv(pd.DataFrame(rows)))
    _extras(data, progress)
    return data, rows


def draw_figure(job: FigureJob, data: ReportData, out: Path) -> FigureOutcome:
    """Draw one figure into ``out / "figures"`` (PNG, SVG and the CSV of its data).

    A figure that cannot be drawn leaves none of its files, not even an earlier run's. A
    file that cannot be written (a full disk) stops the report: the figure could be drawn.

    Parameters
    ----------
    job : FigureJob
        The figure.
    data : ReportData
        The report's data.
    out : Path
        Report directory.

    Returns
    -------
    FigureOutcome
        With ``files`` when drawn, else ``missing``; the caption carries the job's note.

    Raises
    ------
    FileError
        If a file cannot be written.
    """
    note = job.note(data)
    caption = f"{job.caption} [{note}]" if note else job.caption
    files = {k: f"figures/{job.stem}.{k}" for k in ("png", "svg", "csv")}
    try:
        fig, table = job.build(data)
        save_figure(fig, out / "figures" / job.stem)
        atomic_write(out / files["csv"], _csv(table))
    except FileError:
        raise
    except Exception as exc:
        _remove_stale(out, list(files.values()))
        return FigureOutcome(job.stem, job.title, caption, missing=_reason(exc))
    return FigureOutcome(job.stem, job.title, caption, files=files)


def stage_figures(plan: Plan, data: ReportData) -> list[FigureOutcome]:
    """Draw every figure of :data:`~nasch.report.FIGURES`; one that cannot be drawn says why.

    Parameters
    ----------
    plan : Plan
        The report's plan (its ``out``).
    data : ReportData
        The report's data.

    Returns
    -------
    list of FigureOutcome
        One per figure, in order (:func:`draw_figure`).
    """
    return [draw_figure(job, data, plan.out) for job in FIGURES]


def stage_claims(plan: Plan, data: ReportData) -> list[Claim]:
    """Evaluate every claim and write ``claims.csv``.

    Parameters
    ----------
    plan : Plan
        The report's plan (its ``out``).
    data : ReportData
        The report's data.

    Returns
    -------
    list of Claim
        The rows (:func:`~nasch.report.evaluate_claims`).
    """
    claims = evaluate_claims(data)
    atomic_write(plan.out / "claims.csv", _csv(pd.DataFrame([asdict(c) for c in claims])))
    return claims


def misprint_row(row: Misprint) -> dict[str, Any]:
    """Return the row of ``misprints.csv`` and of the page's misprint table.

    Parameters
    ----------
    row : Misprint
        The evaluated row.

    Returns
    -------
    dict
        Its fields and ``numbers`` (:attr:`Misprint.numbers`).
    """
    return {**asdict(row), "numbers": row.numbers}


def stage_misprints(plan: Plan) -> list[dict[str, Any]]:
    """Evaluate the printed and corrected formulas (:mod:`._misprints`), write ``misprints.csv``.

    Needs no sweep data.

    Parameters
    ----------
    plan : Plan
        The report's plan (its ``out``).

    Returns
    -------
    list of dict
        The rows (:func:`misprint_row`), as written.
    """
    rows = [misprint_row(m) for m in evaluate_misprints()]
    atomic_write(plan.out / "misprints.csv", _csv(pd.DataFrame(rows)))
    return rows


def stage_page(
    plan: Plan,
    *,
    version: str,
    executor: str,
    seconds: float,
    figures: list[FigureOutcome],
    claims: list[Claim],
    sweeps: list[dict[str, Any]],
    misprints: list[dict[str, Any]] | None = None,
) -> Path:
    """Write ``index.html`` and return its path.

    Parameters
    ----------
    plan : Plan
        The report's plan (its ``out``, size and seed).
    version, executor, seconds, figures, claims, sweeps
        As for :func:`~nasch.report._html.render_index`.
    misprints : list of dict, optional
        The rows of :func:`stage_misprints` (the section is left out when ``None``).

    Returns
    -------
    Path
        The page's path.
    """
    html = render_index(version=version, size=plan.size.to_dict(), seed=plan.seed,
                        executor=executor, seconds=seconds, figures=figures, claims=claims,
                        sweeps=sweeps, files=FILES, misprints=misprints)  # fmt: skip
    return atomic_write(plan.out / "index.html", html)
