"""``reproduce``: the report's stages (:mod:`._stages`) composed, timed, and returned."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import __version__
from .._extras import require
from ..sweeps import open_client
from ._claims import Claim
from ._stages import (
    stage_claims,
    stage_figures,
    stage_misprints,
    stage_page,
    stage_plan,
    stage_sweeps,
    stage_tables,
)

__all__ = ["ReportResult", "reproduce"]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`reproduce` wrote."""

    index: Path
    claims: list[Claim]
    figures: dict[str, str]  # stem -> "ok" or "not available: reason"
    sweeps: list[dict[str, Any]]
    seconds: float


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
    worker_timeout: float | None = None,
) -> ReportResult:
    """Regenerate the paper's figures and claims and write ``out/index.html``.

    Parameters
    ----------
    out : path
        Report directory; created if needed, reused if it exists (nothing the user put in it
        is deleted; the report's own files are replaced atomically, and those of a figure or
        sweep table this run could not produce are removed). Finished sweep points are cached
        in ``out/cache`` so a second run recomputes nothing; a damaged cache file is moved
        aside and its point computed again.
    size : {"tiny", "quick", "full"}
        Monte Carlo effort (:data:`nasch.report.SIZES`).
    seed : int
        Base seed of every sweep.
    client, scheduler, workers, timeout, worker_timeout
        Where the sweeps run (:func:`nasch.sweeps.run_sweep`); an unreachable ``scheduler``
        raises :class:`~nasch.sweeps.SchedulerUnreachable` before anything is written, a
        scheduler lost during the sweeps (or no worker alive for ``worker_timeout`` seconds)
        :class:`~nasch.sweeps.ClusterLost`, with the finished points cached.

    Returns
    -------
    ReportResult
        The page's path, the claims, each figure's status, the sweep rows and the run time.

    Raises
    ------
    ParameterError
        If ``size`` is unknown or ``out`` is not a usable directory (before anything runs).
    SchedulerUnreachable
        If ``scheduler`` cannot be reached (before anything is written).
    ClusterLost
        If the scheduler is lost during the sweeps or no worker is alive for
        ``worker_timeout`` seconds (the finished points stay cached).
    """
    start = time.perf_counter()
    # The page's template engine is imported only at the end, after minutes of sweeps, and
    # tqdm (every sweep's bar, shown or not) at the first sweep that is not cached: a missing
    # one fails here instead.
    require("nasch.report.reproduce", "jinja2", "tqdm")
    plan = stage_plan(out, size=size, seed=seed)
    # The client is opened first: an unreachable scheduler fails before anything is written.
    with open_client(client, scheduler=scheduler, workers=workers, timeout=timeout,
                     worker_timeout=worker_timeout) as handle:  # fmt: skip
        plan.out.mkdir(parents=True, exist_ok=True)
        runs = stage_sweeps(plan, handle, progress=progress)
        executor = handle.description
    data, sweeps = stage_tables(plan, runs, progress=progress)
    figures = stage_figures(plan, data)
    claims = stage_claims(plan, data)
    misprints = stage_misprints(plan)
    seconds = time.perf_counter() - start
    index = stage_page(plan, version=__version__, executor=executor, seconds=seconds,
                       figures=figures, claims=claims, sweeps=sweeps,
                       misprints=misprints)  # fmt: skip
    status = {fig.stem: fig.status for fig in figures}
    return ReportResult(index=index, claims=claims, figures=status, sweeps=sweeps, seconds=seconds)
