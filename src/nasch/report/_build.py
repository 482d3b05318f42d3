"""``reproduce``: run the report's sweeps, draw the figures, evaluate the claims, write HTML."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from ..figures import save_figure
from ..sweeps import atomic_write, open_client, run_sweep
from ._claims import Claim, evaluate_claims
from ._data import (
    ReportData,
    goe_table,
    p1_exhaustive,
    p1_series,
    report_point,
    spacetime_data,
    xi_theory,
)
from ._figures import FIGURES
from ._html import render_index
from ._plan import check_size, describe, sweep_plan

__all__ = ["ReportResult", "reproduce"]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`reproduce` wrote."""

    index: Path
    claims: list[Claim]
    figures: dict[str, str]  # stem -> "ok" or "not available: reason"
    sweeps: list[dict[str, Any]]
    seconds: float


def _extras(data: ReportData, progress: bool) -> None:
    jobs = {
        "spacetime": lambda: spacetime_data(data.size, data.seed),
        "p1_series": p1_series,
        "goe": goe_table,
        "p1_exhaustive": lambda: p1_exhaustive(data.size),
        "xi_theory": xi_theory,
    }
    for name, job in jobs.items():
        try:
            data.extras[name] = job()
        except Exception as exc:
            data.missing[name] = f"{type(exc).__name__}: {exc}"
            if progress:
                print(f"nasch reproduce: {name} not available: {exc}", file=sys.stderr)


def _csv_text(table: pd.DataFrame) -> str:
    return table.to_csv(index=False)


def reproduce(
    out: str | os.PathLike,
    *,
    size: str = "quick",
    seed: int = 0,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    timeout: float = 3.0,
) -> ReportResult:
    """Regenerate the paper's figures and claims and write ``out/index.html``.

    Parameters
    ----------
    out : path
        Report directory; created if needed, reused if it exists (nothing in it is deleted,
        the report's own files are replaced atomically). Finished sweep points are cached in
        ``out/cache`` so a second run recomputes nothing.
    size : {"tiny", "quick", "full"}
        Monte Carlo effort (:data:`nasch.report.SIZES`).
    seed : int
        Base seed of every sweep.
    client, scheduler, workers, timeout
        Where the sweeps run (:func:`nasch.sweeps.run_sweep`); an unreachable ``scheduler``
        raises :class:`~nasch.sweeps.SchedulerUnreachable` before anything is written.

    Returns
    -------
    ReportResult
    """
    start = time.perf_counter()
    spec_size = check_size(size)
    out = Path(out)
    plan = sweep_plan(spec_size)
    with open_client(client, scheduler=scheduler, workers=workers, timeout=timeout) as handle:
        out.mkdir(parents=True, exist_ok=True)
        data = ReportData(size=spec_size, seed=seed)
        sweeps = []
        for spec in plan:
            info: dict[str, Any] = {
                "name": spec.name,
                "purpose": spec.purpose,
                "parameters": describe(spec.points),
                "points": len(spec.points),
            }
            try:
                table = run_sweep(
                    spec.points,
                    func=report_point,
                    seed=seed,
                    client=handle,
                    cache_dir=out / "cache",
                    progress=progress,
                    name=spec.name,
                )
            except Exception as exc:
                data.missing[spec.name] = f"sweep {spec.name} failed: {type(exc).__name__}: {exc}"
                info["missing"] = data.missing[spec.name]
                sweeps.append(info)
                continue
            data.tables[spec.name] = table
            info.update(table.attrs["sweep"])
            info["compute_seconds"] = float(table["seconds"].sum()) if len(table) else 0.0
            failed = table["error"].notna().sum() if "error" in table else 0
            info["failed"] = int(failed)
            if failed:
                first = table.loc[table["error"].notna(), ["kind", "density", "error"]].iloc[0]
                info["failed"] = (
                    f"{failed} (e.g. {first['kind']} c={first['density']:g}: "
                    f"{first['error'][:120]})"
                )
            rel = f"tables/{spec.name}.csv"
            atomic_write(out / rel, _csv_text(table))
            info["table"] = rel
            sweeps.append(info)
        executor = handle.description
    _extras(data, progress)
    figures, status = [], {}
    for job in FIGURES:
        entry: dict[str, Any] = {"stem": job.stem, "title": job.title, "caption": job.caption}
        note = job.note(data)
        if note:
            entry["caption"] += f" [{note}]"
        try:
            fig, csv = job.build(data)
            save_figure(fig, out / "figures" / job.stem)
            atomic_write(out / "figures" / f"{job.stem}.csv", _csv_text(csv))
            entry["files"] = {k: f"figures/{job.stem}.{k}" for k in ("png", "svg", "csv")}
            status[job.stem] = "ok"
        except Exception as exc:
            reason = str(exc) if isinstance(exc, LookupError) else f"{type(exc).__name__}: {exc}"
            entry["missing"] = reason.strip("'")
            status[job.stem] = f"not available: {entry['missing']}"
        figures.append(entry)
    claims = evaluate_claims(data)
    atomic_write(out / "claims.csv", _csv_text(pd.DataFrame([asdict(c) for c in claims])))
    atomic_write(out / "sweeps.csv", _csv_text(pd.DataFrame(sweeps)))
    seconds = time.perf_counter() - start
    html = render_index(
        version=__version__, size=spec_size.to_dict(), seed=seed, executor=executor,
        seconds=seconds, figures=figures, claims=claims, sweeps=sweeps,
        files={"claims table (CSV)": "claims.csv", "sweep run times (CSV)": "sweeps.csv"},
    )  # fmt: skip
    index = atomic_write(out / "index.html", html)
    return ReportResult(index=index, claims=claims, figures=status, sweeps=sweeps, seconds=seconds)
