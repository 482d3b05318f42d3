"""Run a list of points serially or on Dask, with a cache, resume and a progress bar."""

from __future__ import annotations

import asyncio
import hashlib
import logging
import os
import re
import sys
import time
from collections.abc import Callable, Iterable
from contextlib import closing
from typing import Any

import pandas as pd

from .. import __version__
from .._limits import max_workers
from ..params import ParameterError, check_int
from ._cache import PointCache, stored_form
from ._curves import group_curves, theory_curve
from ._evaluate import evaluate_point
from ._points import Point, point_seed

__all__ = [
    "ClientHandle",
    "SchedulerUnreachable",
    "compute_point",
    "compute_task",
    "open_client",
    "run_sweep",
]

PointFunction = Callable[[Point, int], dict[str, Any]]


#: Seconds a scheduler without workers is given for its first worker to join (the default of
#: ``worker_timeout``): a worker started together with its scheduler joins within a second
#: or two, and a sweep on a scheduler that has none would wait forever.
WORKER_TIMEOUT = 10.0


class SchedulerUnreachable(ParameterError):
    """No Dask scheduler answered at the given address within the timeout, or it has no
    workers."""


class ClientHandle:
    """Where a sweep runs: ``"serial"``, a given ``distributed.Client``, a scheduler address,
    or (by default) a ``LocalCluster`` started on first use and closed by :meth:`close`.

    Connecting to an address happens in the constructor, so an unreachable scheduler, a
    server that does not answer as a Dask scheduler within ``timeout`` seconds and a scheduler
    without workers for ``worker_timeout`` seconds (default :data:`WORKER_TIMEOUT`) fail
    before anything is computed or written. Several sweeps can share one handle (one local
    cluster for a whole report); use it as a context manager.
    """

    def __init__(
        self,
        client: Any = None,
        *,
        scheduler: str | None = None,
        workers: int | None = None,
        timeout: float = 3.0,
        worker_timeout: float | None = None,
    ) -> None:
        self.serial = isinstance(client, str) and client == "serial"
        if isinstance(client, str) and not self.serial:
            raise ParameterError(
                f"client must be 'serial', a distributed.Client or None, got {client!r}"
            )
        # Stated limit: processes beyond a few per core only oversubscribe and cost memory.
        self.workers = (
            None if workers is None else check_int("workers", workers, low=1, high=max_workers())
        )
        self._client = None if self.serial else client
        self._cluster = None
        self._own = False
        self.description = "serial" if self.serial else f"dask client {_address(client)}"
        if scheduler is not None and client is None:
            wait = WORKER_TIMEOUT if worker_timeout is None else worker_timeout
            self._client = _connect(scheduler, timeout, wait)
            self._own = True
            self.description = f"dask scheduler {scheduler}"
        elif client is None:
            n = self.workers or os.cpu_count() or 1
            self.description = f"dask LocalCluster, {n} worker processes"

    def get(self):
        """The ``distributed.Client`` (``None`` when serial), starting the local cluster."""
        if self.serial:
            return None
        if self._client is None:
            from distributed import Client, LocalCluster

            self._cluster = LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: never collide with a running cluster
                silence_logs=logging.ERROR,
                # One process per core: numba's own thread pool would oversubscribe.
                env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
            )
            self._client = Client(self._cluster, set_as_default=False)
            self._own = True
        return self._client

    def close(self) -> None:
        if self._own and self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None
        self._own = False

    def __enter__(self) -> ClientHandle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _address(client: Any) -> str:
    try:
        return str(client.scheduler.address)
    except AttributeError:
        return ""


_ADDRESS = re.compile(r"^((tcp|tls|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[^:/\s]+):\d{1,5}$")


def _connect(address: str, timeout: float, worker_timeout: float = WORKER_TIMEOUT):
    from distributed import Client

    # A malformed address would make distributed fail slowly and noisily: reject it here.
    if not isinstance(address, str) or not _ADDRESS.match(address):
        raise ParameterError(f"scheduler must be an address tcp://HOST:PORT, got {address!r}")
    # distributed bounds the TCP connect by ``timeout`` but not the handshake that follows:
    # a server that accepts and says nothing would hang the Client forever. Ask first.
    _check_scheduler(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerUnreachable(
            f"scheduler {address!r} is not reachable within {timeout:g} s ({type(exc).__name__})"
        ) from None
    try:
        client.wait_for_workers(1, timeout=worker_timeout)
    except TimeoutError:
        client.close()
        raise SchedulerUnreachable(
            f"scheduler {address!r} has no workers: none joined within {worker_timeout:g} s "
            f"(start one with: dask worker {address})"
        ) from None
    return client


def _check_scheduler(address: str, timeout: float) -> None:
    """Raise :class:`SchedulerUnreachable` unless a Dask scheduler answers at ``address``
    (connect, handshake and one ``identity`` call) within ``timeout`` seconds."""
    from concurrent.futures import ThreadPoolExecutor

    # A thread of its own with its own event loop: the caller may be running one (Jupyter).
    with ThreadPoolExecutor(1, thread_name_prefix="nasch-scheduler-check") as pool:
        outcome = pool.submit(asyncio.run, _identity(address, timeout)).result()
    if isinstance(outcome, str):
        raise SchedulerUnreachable(f"scheduler {address!r} {outcome}")
    if not isinstance(outcome, dict) or outcome.get("type") != "Scheduler":
        what = outcome.get("type") if isinstance(outcome, dict) else None
        kind = f"a Dask {what}" if isinstance(what, str) else "some other server"
        raise SchedulerUnreachable(f"scheduler {address!r} is {kind}, not a Dask scheduler")


async def _identity(address: str, timeout: float) -> dict | str:
    """The server's ``identity`` reply, or why there is none (a phrase for the message).

    Two stages of ``timeout`` seconds each: a TCP connection (refusals retried, as
    distributed does, so a scheduler that is still starting is found), then the Dask
    handshake and the reply, so a silent server is told apart from an absent one.
    """
    from distributed.comm import connect
    from distributed.security import Security

    match = _ADDRESS.match(address)
    if match.group(2) != "ucx":  # every other scheme runs over TCP
        host, port = match.group(3).strip("[]"), int(address.rsplit(":", 1)[1])
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            try:
                _, writer = await asyncio.wait_for(
                    asyncio.open_connection(host, port), max(deadline - loop.time(), 0.01)
                )
                writer.close()
                break
            except OSError as exc:  # TimeoutError included
                if loop.time() >= deadline - 0.05:
                    return f"is not reachable within {timeout:g} s ({type(exc).__name__})"
                await asyncio.sleep(0.1)

    async def ask():
        comm = await connect(address, timeout=timeout, **Security().get_connection_args("client"))
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        return await asyncio.wait_for(ask(), timeout)
    except TimeoutError:
        return (
            f"accepts connections but did not answer as a Dask scheduler within {timeout:g} s "
            "(another server's port, e.g. the dashboard's?)"
        )
    except Exception as exc:
        # An HTTP server (the dashboard's port) answers bytes that decode as garbage: a frame
        # of exabytes (MemoryError), a closed stream or an unpickling error, none of them ours.
        return f"answered, but not as a Dask scheduler ({type(exc).__name__})"


def open_client(
    client: Any = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    timeout: float = 3.0,
    worker_timeout: float | None = None,
) -> ClientHandle:
    """A :class:`ClientHandle` for ``client`` / ``scheduler`` / ``workers`` (see there)."""
    if isinstance(client, ClientHandle):
        return client
    return ClientHandle(
        client, scheduler=scheduler, workers=workers, timeout=timeout,
        worker_timeout=worker_timeout,
    )  # fmt: skip


def compute_point(point: Point, func: PointFunction, base_seed: int) -> dict[str, Any]:
    """One row of a sweep table: the point, its seed, the version, the run time, the result."""
    seed = point_seed(point, base_seed)
    start = time.perf_counter()
    result = func(point, seed)
    seconds = time.perf_counter() - start
    meta = {"seed": seed, "base_seed": int(base_seed), "version": __version__, "key": point.key}
    return {**point.to_dict(), **meta, "seconds": seconds, **result}


def compute_task(points: tuple[Point, ...], func: PointFunction, base_seed: int) -> list[dict]:
    """The rows of one task of a sweep: one point, or the points of one theory curve.

    The points of a curve are computed inside :func:`~nasch.sweeps._curves.theory_curve`,
    so the default point function solves them in one warm-started call of the method; the
    curve's time is then shared equally among its rows' ``seconds``.
    """
    if len(points) == 1:
        return [compute_point(points[0], func, base_seed)]
    with theory_curve(points):
        rows = [compute_point(pt, func, base_seed) for pt in points]
    share = sum(row["seconds"] for row in rows) / len(rows)
    return [{**row, "seconds": share} for row in rows]


def run_sweep(
    points: Iterable[Point],
    *,
    func: PointFunction = evaluate_point,
    seed: int = 0,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    cache_dir: str | os.PathLike | None = None,
    progress: bool = True,
    retries: int = 2,
    timeout: float = 3.0,
    name: str = "sweep",
) -> pd.DataFrame:
    """Compute every point and return a tidy table, one row per distinct point.

    Parameters
    ----------
    points : iterable of Point
        Duplicates (same key) are computed once; rows keep the order of first appearance.
        The theory points of one curve (same method, ``vmax``, ``p`` and options) that are
        not cached run as one task, which the default ``func`` solves with warm starts
        along the densities; every other point is a task of its own.
    func : callable ``(point, seed) -> dict``
        The point function; must be importable by name on Dask workers. Default:
        :func:`evaluate_point` (simulation or theory by ``point.kind``).
    seed : int
        Base seed; each point's seed is :func:`point_seed` ``(point, seed)``, so the table is
        the same serially, on a local cluster and on a remote scheduler.
    client : None, ``"serial"``, ``distributed.Client`` or :class:`ClientHandle`
        ``None``: a ``LocalCluster`` with ``workers`` processes (default: all cores), started
        only if some point is not cached, and closed at the end.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running scheduler; unreachable or not answering as a Dask
        scheduler within ``timeout`` seconds, or without a worker for :data:`WORKER_TIMEOUT`
        seconds, raises :class:`SchedulerUnreachable` before anything is written.
    cache_dir : path, optional
        Finished points are stored there (one atomic file each) as they complete; points
        found there are not recomputed. The key includes the package version. Rows whose
        ``"error"`` entry is set (see :func:`safe_evaluate`) are returned but not stored.
        A damaged cache file (unreadable, not a row, or another point's) is moved aside
        with one warning line on stderr and its point computed again.
    progress : bool
        A tqdm bar on stderr with points done / total and the estimated time left.
    retries : int
        Extra attempts for a point whose function raised (Dask only). Points on a worker
        that died are rescheduled by Dask regardless.

    Returns
    -------
    pandas.DataFrame
        Columns: the point fields and options, ``seed``, ``base_seed``, ``version``, ``key``,
        ``seconds`` (compute time of the point; the points of one theory curve share their
        task's time equally), then the result columns. Sequence options (``observables``)
        are lists, computed or cached alike. ``df.attrs["sweep"]``
        holds ``name``, ``points``, ``cached``, ``computed``, ``seconds`` (wall) and
        ``executor``.
    """
    unique: dict[str, Point] = {}
    for pt in points:
        if not isinstance(pt, Point):
            raise ParameterError(f"points must be nasch.sweeps.Point, got {type(pt).__name__}")
        unique.setdefault(pt.key, pt)
    # The cache first: a cache_dir that cannot be one fails before a cluster is started.
    cache = PointCache(cache_dir, __version__) if cache_dir is not None else None
    handle = open_client(client, scheduler=scheduler, workers=workers, timeout=timeout)
    own_handle = handle is not client
    start = time.perf_counter()
    rows: dict[str, dict[str, Any]] = {}
    if cache is not None:
        for key, pt in unique.items():
            row = cache.load(pt, seed)
            if row is not None:
                rows[key] = row
    todo = [pt for key, pt in unique.items() if key not in rows]
    cached = len(rows)
    try:
        if todo:
            bar = _progress_bar(len(unique), cached, name, progress)
            # closing(): a failure here (e.g. a full disk) must still cancel the futures.
            try:
                with closing(_execute(handle, todo, func, seed, retries)) as results:
                    for pt, row in results:
                        # The row as the cache gives it back (a point's tuple options as
                        # lists), so a resumed table is identical to a fresh one.
                        row = stored_form(row)
                        # A row that reports a failure (key "error") is not cached: the
                        # next run tries that point again.
                        if cache is not None and row.get("error") is None:
                            cache.store(pt, seed, row)
                        rows[pt.key] = row
                        bar.update(1)
            finally:
                bar.close()
    finally:
        if own_handle:
            handle.close()
    table = pd.DataFrame([rows[key] for key in unique])
    table.attrs["sweep"] = {
        "name": name,
        "points": len(unique),
        "cached": cached,
        "computed": len(todo),
        "seconds": time.perf_counter() - start,
        "executor": handle.description if todo else "cache",
    }
    return table


def _progress_bar(total: int, initial: int, name: str, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(
        total=total, initial=initial, desc=name, unit="pt", disable=not enabled, file=sys.stderr
    )


def _execute(handle: ClientHandle, todo: list[Point], func: PointFunction, seed: int, retries: int):
    """Yield ``(point, row)`` as tasks finish, in completion order."""
    tasks = group_curves(todo)
    client = handle.get()
    if client is None:
        for task in tasks:
            yield from zip(task, _annotated(task, func, seed), strict=True)
        return
    from distributed import as_completed

    keys = [_task_key(task, seed) for task in tasks]
    # Client.map's own first argument is called ``func``: pass ours positionally.
    n = len(tasks)
    futures = client.map(
        compute_task, tasks, [func] * n, [seed] * n, key=keys, retries=retries, pure=False
    )
    by_key = dict(zip(keys, tasks, strict=True))
    try:
        for future in as_completed(futures, loop=client.loop):
            task = by_key[future.key]
            try:
                rows = future.result()
            except Exception as exc:
                exc.add_note(f"in sweep point {_describe(task)}")
                raise
            yield from zip(task, rows, strict=True)
    finally:
        # Ctrl-C or a failed point: stop the rest; what finished is already cached.
        client.cancel([f for f in futures if not f.done()])


def _task_key(task: tuple[Point, ...], seed: int) -> str:
    """A Dask key: the point's for one point, a hash of the points' keys for a curve."""
    if len(task) == 1:
        name = task[0].key
    else:
        name = hashlib.sha256(" ".join(pt.key for pt in task).encode()).hexdigest()[:16]
    kind = "point" if len(task) == 1 else "curve"
    return f"nasch-{kind}-{name}-{seed}-{__version__}"


def _describe(task: tuple[Point, ...]) -> str:
    """The point, or the curve's first point and its densities, for an error note."""
    if len(task) == 1:
        return str(task[0].to_dict())
    return f"{task[0].to_dict()} (curve of densities {[pt.density for pt in task]})"


def _annotated(task: tuple[Point, ...], func: PointFunction, seed: int) -> list[dict]:
    try:
        return compute_task(task, func, seed)
    except Exception as exc:
        exc.add_note(f"in sweep point {_describe(task)}")
        raise
