"""Run a list of points serially or on Dask, with a cache, resume and a progress bar."""

from __future__ import annotations

import asyncio
import hashlib
import logging
import math
import os
import re
import socket
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import closing, contextmanager
from typing import Any

import pandas as pd

from .. import __version__
from .._extras import needs_extra
from .._limits import max_workers
from ..params import ParameterError, check_int
from ._cache import PointCache, stored_form
from ._curves import group_curves, theory_curve
from ._evaluate import evaluate_point
from ._kinds import P1_EXHAUSTIVE_KIND, XI_KIND
from ._points import Point, point_seed

__all__ = [
    "ClientHandle",
    "ClusterLost",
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

#: Seconds without a live worker, during a sweep on Dask, before a one-line notice. The
#: sweep goes on waiting (a worker may be restarted) unless ``worker_timeout`` is given.
NO_WORKER_NOTICE = 30.0

#: How often a sweep on Dask asks the scheduler for its workers, in seconds.
_CHECK_S = 1.0

#: How long the loop over finished points sleeps when none is ready, in seconds.
_POLL_S = 0.05

# The notices of a sweep (no worker alive); the CLI prints them, one line each.
_log = logging.getLogger("nasch.sweeps")


class SchedulerUnreachable(ParameterError):
    """No Dask scheduler answered at the given address within the timeout, or it has no workers."""


class ClusterLost(RuntimeError):
    """A sweep on Dask stopped before its end.

    The connection to the scheduler was lost, or no worker was alive for ``worker_timeout``
    seconds. The message says how many points were finished and whether they are cached
    (``nasch``: one line, exit code 1).
    """


class _Fault(Exception):
    """Why :func:`_execute` stopped (a phrase); :func:`run_sweep` adds what was kept."""


class ClientHandle:
    """Where a sweep runs: serially, on a given Dask client, a scheduler or a local cluster.

    That is ``"serial"``, a given ``distributed.Client``, a scheduler address, or (by
    default) a ``LocalCluster`` started on first use and closed by :meth:`close`.

    Connecting to an address happens in the constructor, so an unreachable scheduler, a
    server that does not answer as a Dask scheduler within ``timeout`` seconds and a scheduler
    without workers for ``worker_timeout`` seconds (default :data:`WORKER_TIMEOUT`) fail
    before anything is computed or written. ``worker_timeout`` is also how long a sweep on
    this handle waits when no worker is alive any more (default: no limit, with a notice
    after :data:`NO_WORKER_NOTICE` seconds; see :func:`run_sweep`). Several sweeps can share
    one handle (one local cluster for a whole report); use it as a context manager.

    Parameters
    ----------
    client : None, ``"serial"`` or ``distributed.Client``
        ``None``: a scheduler at ``scheduler`` if given, else a ``LocalCluster`` started by
        :meth:`get`. ``"serial"``: every point in this process. A client is used as given
        and not closed by :meth:`close` (``scheduler`` is then not used).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running scheduler (:func:`check_scheduler_address`),
        connected to here; the handle closes the connection.
    workers : int, optional
        Processes of the local cluster, in 1..:data:`~nasch._limits.WORKERS_PER_CORE`
        times the cores (more only oversubscribe and cost memory); default: one per core.
    timeout : float
        Seconds to connect to ``scheduler``, for each question asked of it later, and
        (doubled, at least 2 s) to close the client.
    worker_timeout : float, optional
        Seconds > 0 (:func:`check_worker_timeout`), as above.

    Raises
    ------
    ParameterError
        ``client`` is another string, ``workers`` is not an integer in range, or
        ``worker_timeout`` or ``scheduler`` is malformed.
    SchedulerUnreachable
        No Dask scheduler answers at ``scheduler`` within ``timeout`` seconds, or no worker
        of it joined within ``worker_timeout`` seconds.
    nasch._extras.MissingExtraError
        ``scheduler`` is given and distributed is not installed.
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
        self.worker_timeout = check_worker_timeout(worker_timeout)
        self.timeout = timeout
        self._client = None if self.serial else client
        self._cluster = None
        self._own = False
        self.description = "serial" if self.serial else f"dask client {_address(client)}"
        if scheduler is not None and client is None:
            wait = WORKER_TIMEOUT if worker_timeout is None else self.worker_timeout
            self._client = _connect(scheduler, timeout, wait)
            self._own = True
            self.description = f"dask scheduler {scheduler}"
        elif client is None:
            n = self.workers or os.cpu_count() or 1
            self.description = f"dask LocalCluster, {n} worker processes"

    def get(self):
        """Return the ``distributed.Client`` (``None`` when serial), starting the local cluster.

        The local cluster, started on the first call when there is no client yet, has
        ``workers`` single-threaded processes whose numba and OpenMP use one thread each.

        Returns
        -------
        distributed.Client or None
            The given client, the scheduler's, or the local cluster's; ``None`` when serial.

        Raises
        ------
        nasch._extras.MissingExtraError
            A local cluster is needed and distributed is not installed.
        """
        if self.serial:
            return None
        if self._client is None:
            # distributed is optional (the `all` extra) and only a sweep on Dask needs it.
            with needs_extra("nasch.sweeps on Dask"):
                from distributed import Client, LocalCluster

            self._cluster = LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: never collide with a running cluster
                silence_logs=logging.ERROR,
                # One process per core: numba's own thread pool would oversubscribe.
                env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
                # The worker processes leave Ctrl-C to this one (nasch.sweeps._worker).
                preload=["nasch.sweeps._worker"],
            )
            self._client = Client(self._cluster, set_as_default=False)
            self._own = True
        return self._client

    def close(self) -> None:
        """Close the client and the local cluster that this handle started, quietly.

        A given client is not closed. Quietly: what distributed logs while closing (a
        reconnection to a lost scheduler given up, workers stopped mid-task) is no news after
        the sweep's own line.
        """
        with _quiet_distributed():
            if self._own and self._client is not None:
                self._client.close(timeout=max(self.timeout, 1.0) * 2)
            if self._cluster is not None:
                self._cluster.close()
        self._client = self._cluster = None
        self._own = False

    def __enter__(self) -> ClientHandle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence distributed's loggers within the block, then set them back as they were."""
    names = ["distributed"]
    names += [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


def _address(client: Any) -> str:
    try:
        return str(client.scheduler.address)
    except AttributeError:
        return ""


def check_worker_timeout(value: object) -> float | None:
    """Check a ``worker_timeout``: ``None`` (the defaults: see :class:`ClientHandle`) or seconds.

    Parameters
    ----------
    value : object
        The timeout as given.

    Returns
    -------
    float or None
        ``None``, or the number of seconds > 0 as a float.

    Raises
    ------
    ParameterError
        ``value`` is not ``None`` and not a finite number of seconds > 0 (a bool is none).
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ParameterError(f"worker_timeout must be seconds > 0 (or None), got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"worker_timeout must be finite (None: no limit), got {value!r}")
    return float(value)


_ADDRESS = re.compile(r"^((tcp|tls|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[^:/\s]+):(\d{1,5})$")


def check_scheduler_address(name: str, address: object) -> str:
    """Return ``address`` if it is ``tcp://HOST:PORT`` with PORT in 1..65535.

    The scheme may also be another of distributed's (``tls``, ``ucx``, ``ws``, ``wss``) or
    left out; an IPv6 HOST is written in brackets.

    Parameters
    ----------
    name : str
        What the address is, for the message (``"scheduler"``).
    address : object
        The address as given.

    Returns
    -------
    str
        ``address``, unchanged.

    Raises
    ------
    ParameterError
        ``address`` is not such an address; the message names ``name``.
    """
    # A malformed address would make distributed fail slowly and noisily (a port above
    # 65535: an OverflowError deep in asyncio): reject it here.
    match = _ADDRESS.match(address) if isinstance(address, str) else None
    if match is None or not 1 <= int(match.group(4)) <= 65535:
        raise ParameterError(
            f"{name} must be an address tcp://HOST:PORT with PORT in 1..65535, got {address!r}"
        )
    return address


def _connect(address: str, timeout: float, worker_timeout: float = WORKER_TIMEOUT):
    check_scheduler_address("scheduler", address)
    # Optional (the `all` extra): only a sweep on Dask needs it.
    with needs_extra("nasch.sweeps on Dask"):
        from distributed import Client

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
    """Raise :class:`SchedulerUnreachable` unless a Dask scheduler answers at ``address``.

    It must answer (a TCP connection, then the ``identity`` call of distributed's ``rpc``)
    within ``timeout`` seconds each.
    """
    # A thread of its own with its own event loop: the caller may be running one (Jupyter).
    with ThreadPoolExecutor(1, thread_name_prefix="nasch-scheduler-check") as pool:
        outcome = pool.submit(_identity, address, timeout).result()
    if isinstance(outcome, str):
        raise SchedulerUnreachable(f"scheduler {address!r} {outcome}")
    if not isinstance(outcome, dict) or outcome.get("type") != "Scheduler":
        what = outcome.get("type") if isinstance(outcome, dict) else None
        kind = f"a Dask {what}" if isinstance(what, str) else "some other server"
        raise SchedulerUnreachable(f"scheduler {address!r} is {kind}, not a Dask scheduler")


def _identity(address: str, timeout: float) -> dict | str:
    """Return the server's ``identity`` reply, or why there is none (a phrase for the message).

    Two stages of ``timeout`` seconds each: a plain TCP connection (refusals retried, as
    distributed does, so a scheduler that is still starting is found), then distributed's
    handshake and the reply, so a silent server is told apart from an absent one.
    """
    match = _ADDRESS.match(address)
    if match.group(2) != "ucx":  # every other scheme runs over TCP
        host, port = match.group(3).strip("[]"), int(match.group(4))
        deadline = time.monotonic() + timeout
        while True:
            try:
                left = max(deadline - time.monotonic(), 0.01)
                socket.create_connection((host, port), timeout=left).close()
                break
            except OSError as exc:  # TimeoutError included
                if time.monotonic() >= deadline - 0.05:
                    return f"is not reachable within {timeout:g} s ({type(exc).__name__})"
                time.sleep(0.1)
    return asyncio.run(_ask_identity(address, timeout))


async def _ask_identity(address: str, timeout: float) -> dict | str:
    # Optional (the `all` extra); _connect has checked that it is installed.
    from distributed import Security, rpc

    async def ask():
        args = Security().get_connection_args("client")
        async with rpc(address, timeout=timeout, connection_args=args) as server:
            return await server.identity()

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
    """Return a :class:`ClientHandle` for ``client`` / ``scheduler`` / ``workers`` (see there).

    Parameters
    ----------
    client : None, ``"serial"``, ``distributed.Client`` or ClientHandle
        A handle is returned as it is (the other arguments are then not used); anything
        else is the ``client`` of a new :class:`ClientHandle`.
    scheduler, workers, timeout, worker_timeout
        As for :class:`ClientHandle`.

    Returns
    -------
    ClientHandle
        ``client`` itself, or a new handle (which the caller closes).

    Raises
    ------
    ParameterError
        As for :class:`ClientHandle`: a malformed argument.
    SchedulerUnreachable
        As for :class:`ClientHandle`: no scheduler, or no worker, answers at ``scheduler``.
    """
    if isinstance(client, ClientHandle):
        return client
    return ClientHandle(
        client, scheduler=scheduler, workers=workers, timeout=timeout,
        worker_timeout=worker_timeout,
    )  # fmt: skip


def compute_point(point: Point, func: PointFunction, base_seed: int) -> dict[str, Any]:
    """Compute one point and return its row of a sweep table.

    The row holds the point, its seed, the version, the run time and the result.

    Parameters
    ----------
    point : Point
        The point.
    func : callable ``(point, seed) -> dict``
        The point function (:func:`run_sweep`).
    base_seed : int
        The sweep's base seed; the point's own is :func:`point_seed` ``(point, base_seed)``.

    Returns
    -------
    dict
        The point's fields and options (:meth:`Point.to_dict`), ``seed``, ``base_seed``,
        ``version``, ``key``, ``seconds`` (the run time of ``func``), then the entries of
        ``func``'s result.

    Raises
    ------
    ParameterError
        ``base_seed`` is not a non-negative integer.
    Exception
        Whatever ``func`` raises, unchanged.
    """
    seed = point_seed(point, base_seed)
    start = time.perf_counter()
    result = func(point, seed)
    seconds = time.perf_counter() - start
    meta = {"seed": seed, "base_seed": int(base_seed), "version": __version__, "key": point.key}
    return {**point.to_dict(), **meta, "seconds": seconds, **result}


def compute_task(points: tuple[Point, ...], func: PointFunction, base_seed: int) -> list[dict]:
    """Compute the rows of one task of a sweep: one point, or the points of one theory curve.

    The points of a curve are computed inside :func:`~nasch.sweeps._curves.theory_curve`,
    so the default point function solves them in one warm-started call of the method; the
    curve's time is then shared equally among its rows' ``seconds``.

    Parameters
    ----------
    points : tuple of Point
        One task (:func:`~nasch.sweeps._curves.group_curves`).
    func : callable ``(point, seed) -> dict``
        The point function.
    base_seed : int
        The sweep's base seed.

    Returns
    -------
    list of dict
        The rows of :func:`compute_point`, in the order of ``points``.

    Raises
    ------
    ParameterError
        ``base_seed`` is not a non-negative integer.
    Exception
        Whatever ``func`` raises, unchanged.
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
    worker_timeout: float | None = None,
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
        ``tcp://HOST:PORT`` of a running scheduler (PORT in 1..65535, else a
        :class:`ParameterError`); unreachable or not answering as a Dask scheduler within
        ``timeout`` seconds, or without a worker for ``worker_timeout`` seconds (default
        :data:`WORKER_TIMEOUT`), raises :class:`SchedulerUnreachable` before anything is
        written. A scheduler lost during the sweep raises :class:`ClusterLost` at once.
    workers : int, optional
        Processes of the local cluster (default: all cores), as for :class:`ClientHandle`.
    cache_dir : path, optional
        Finished points are stored there (one atomic file each) as they complete; points
        found there are not recomputed. The key includes the package version. Rows whose
        ``"error"`` entry is set (see :func:`safe_evaluate`) are returned but not stored.
        A damaged cache file (unreadable, not a row, or another point's) is moved aside
        with one warning line on stderr and its point computed again. Temporary files of
        a killed run are removed (:meth:`PointCache.remove_stale`).
    progress : bool
        A tqdm bar on stderr with points done / total and the estimated time left.
    retries : int
        Extra attempts for a point whose function raised (Dask only). Points on a worker
        that died are rescheduled by Dask regardless.
    timeout : float
        Seconds to connect to ``scheduler`` (and for each question asked of it later).
    worker_timeout : float, optional
        On Dask, seconds without any live worker after which the sweep gives up with
        :class:`ClusterLost` (the finished points stay cached); also the wait for a first
        worker of ``scheduler``. Default: the handle's when ``client`` is a
        :class:`ClientHandle`, else no limit during the sweep, with one notice (logger
        ``nasch.sweeps``) after :data:`NO_WORKER_NOTICE` seconds, and
        :data:`WORKER_TIMEOUT` for a first worker.
    name : str
        The sweep's name: the progress bar's label and ``df.attrs["sweep"]["name"]``.

    Returns
    -------
    pandas.DataFrame
        Columns: the point fields and options, ``seed``, ``base_seed``, ``version``, ``key``,
        ``seconds`` (compute time of the point; the points of one theory curve share their
        task's time equally), then the result columns. Sequence options (``observables``)
        are lists, computed or cached alike. ``df.attrs["sweep"]``
        holds ``name``, ``points``, ``cached``, ``computed``, ``seconds`` (wall) and
        ``executor``.

    Raises
    ------
    ParameterError
        A point that is not a :class:`Point`, a ``cache_dir`` that cannot be one, or
        another malformed argument (``client``, ``scheduler``, ``workers``,
        ``worker_timeout``, ``seed``).
    SchedulerUnreachable
        ``scheduler`` does not answer as a Dask scheduler, or has no worker, in time.
    ClusterLost
        The sweep on Dask stopped before its end (see :class:`ClusterLost`).
    nasch._extras.MissingExtraError
        The progress bar's tqdm, or distributed for a sweep on Dask, is not installed.
    nasch._io.ReadError
        A cache file's path cannot be followed (a symlink loop, :meth:`PointCache.load`).
    nasch._io.WriteError
        A finished point cannot be stored in ``cache_dir`` (a full disk, say); the other
        points are cancelled, and those stored before stay cached.
    Exception
        Whatever the point function raised for a point (on Dask, after ``retries``), with
        a note naming the point (or the curve); the other points are cancelled, and those
        finished are cached.
    """
    unique: dict[str, Point] = {}
    for pt in points:
        if not isinstance(pt, Point):
            raise ParameterError(f"points must be nasch.sweeps.Point, got {type(pt).__name__}")
        unique.setdefault(pt.key, pt)
    # The cache first: a cache_dir that cannot be one fails before a cluster is started.
    cache = PointCache(cache_dir, __version__) if cache_dir is not None else None
    worker_timeout = check_worker_timeout(worker_timeout)
    handle = open_client(client, scheduler=scheduler, workers=workers, timeout=timeout,
                         worker_timeout=worker_timeout)  # fmt: skip
    own_handle = handle is not client
    if worker_timeout is None:
        worker_timeout = handle.worker_timeout
    start = time.perf_counter()
    rows: dict[str, dict[str, Any]] = {}
    if cache is not None:
        cache.remove_stale()  # the temporary files of a run that was killed outright
        for key, pt in unique.items():
            row = cache.load(pt, seed)
            if row is not None:
                rows[key] = row
    todo = [pt for key, pt in unique.items() if key not in rows]
    cached = kept = len(rows)
    try:
        if todo:
            _compile_first(todo)
            bar = _progress_bar(len(unique), cached, name, progress)
            # closing(): a failure here (e.g. a full disk) must still cancel the futures.
            try:
                results = _execute(handle, todo, func, seed, retries, worker_timeout)
                with closing(results):
                    for pt, row in results:
                        # The row as the cache gives it back (a point's tuple options as
                        # lists), so a resumed table is identical to a fresh one.
                        row = stored_form(row)
                        # A row that reports a failure (key "error") is not cached: the
                        # next run tries that point again.
                        if cache is not None and row.get("error") is None:
                            cache.store(pt, seed, row)
                            kept += 1
                        rows[pt.key] = row
                        bar.update(1)
            except _Fault as fault:
                done = f"after {len(rows)} of {len(unique)} points"
                what = _kept(len(rows), kept if cache is not None else None)
                raise ClusterLost(f"{fault} {done}; {what}") from None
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


def _kept(done: int, kept: int | None) -> str:
    """Say what of ``done`` finished points a run again would not compute.

    Those are the ``kept`` ones; ``kept`` is ``None`` without a cache.
    """
    if kept is None:
        return "they are not kept (no cache_dir)"
    if done == 0:
        return "none was finished: run the same command again"
    if kept == done:
        which = "it is" if done == 1 else f"the {done} are"
    else:
        which = f"{kept} of them are (failed points are not)"
    return f"{which} cached: run the same command again to resume"


def _compile_first(todo: list[Point]) -> None:
    """Compile the kernels that the points run, here and before the progress bar starts.

    Otherwise the first points would carry the compilation (tens of seconds on a cold
    cache, in every worker at once), and the bar's rate and time left with them. Workers
    then load the kernels from numba's disk cache. The kernels are those of the point kinds
    of the default point function (:func:`nasch._warmup.kernels_for_point`); other kinds
    compile where they run.
    """
    # Here, not at the top: nasch._warmup loads numba, and neither `import nasch.sweeps`
    # nor a sweep whose points are all cached needs it.
    from .._warmup import kernels_for_point, warmup

    names = set()
    for pt in todo:
        kind, options = pt.kind, dict(pt.options)
        if kind == XI_KIND:  # groups of simulations that measure the correlation
            kind, options = "simulate", {**options, "observables": ("flow", "correlation")}
        if kind == P1_EXHAUSTIVE_KIND:  # space-time diagrams of every start
            names.add("spacetime")
            continue
        names.update(kernels_for_point(kind, pt.vmax, pt.p, options))
    if names:
        warmup(sorted(names), jobs=1)


def _progress_bar(total: int, initial: int, name: str, enabled: bool):
    # Optional (the `all` extra), imported even when disabled: the bar's calls are the same
    # either way.
    with needs_extra("nasch.sweeps.run_sweep"):
        from tqdm.auto import tqdm

    return tqdm(
        total=total, initial=initial, desc=name, unit="pt", disable=not enabled, file=sys.stderr
    )


def _execute(
    handle: ClientHandle,
    todo: list[Point],
    func: PointFunction,
    seed: int,
    retries: int,
    worker_timeout: float | None = None,
):
    """Yield ``(point, row)`` as tasks finish, in completion order.

    On Dask, a lost scheduler or ``worker_timeout`` seconds without a live worker raise
    :class:`_Fault` (see :class:`_Watch`).
    """
    tasks = group_curves(todo)
    client = handle.get()
    if client is None:
        for task in tasks:
            yield from zip(task, _annotated(task, func, seed), strict=True)
        return
    # Optional (the `all` extra); handle.get() has checked that it is installed.
    from distributed import as_completed

    keys = [_task_key(task, seed) for task in tasks]
    # Client.map's own first argument is called ``func``: pass ours positionally.
    n = len(tasks)
    futures = client.map(
        compute_task, tasks, [func] * n, [seed] * n, key=keys, retries=retries, pure=False
    )
    by_key = dict(zip(keys, tasks, strict=True))
    watch = _Watch(client, worker_timeout, handle.timeout)
    try:
        finished = as_completed(futures, loop=client.loop)
        while not finished.is_empty():
            # Not a blocking iteration: with no worker left nothing would ever finish, and
            # the sweep would wait without a word.
            batch = finished.next_batch(block=False)
            if not batch:
                watch.check()
                time.sleep(_POLL_S)
                continue
            for future in batch:
                task = by_key[future.key]
                if future.cancelled():
                    raise _Fault(watch.cancelled())
                try:
                    rows = _gather(future, watch)
                except Exception as exc:
                    exc.add_note(f"in sweep point {_describe(task)}")
                    raise
                yield from zip(task, rows, strict=True)
            watch.alive()  # a worker just finished a task
    finally:
        # Ctrl-C or a failed point: stop the rest; what finished is already cached. Not
        # with the scheduler gone: the call would wait for it.
        if client.status == "running":
            client.cancel([f for f in futures if not f.done()])


def _gather(future: Any, watch: _Watch) -> Any:
    """Return the result of a finished ``future``, watching the cluster while it is fetched.

    A finished task's result lives on the worker that computed it: if that worker is lost
    before the result is fetched, the scheduler computes the task again, and a plain
    ``result()`` would wait for a worker without end. So it waits :data:`_CHECK_S` seconds at
    a time and asks :class:`_Watch` in between (which gives up after ``worker_timeout``).
    """
    while True:
        if future.status == "error":  # the point's own exception: raised, never waited for
            return future.result()
        try:
            return future.result(timeout=_CHECK_S)
        except TimeoutError:
            watch.check()
        except OSError:
            # The connection closed while the result was fetched (distributed's
            # CommClosedError, tornado's StreamClosedError): the scheduler went, although
            # the client may not say so yet. A point's own OSError leaves the future "error".
            if future.status == "error":
                raise
            raise _Fault(f"lost the Dask scheduler {watch.address}") from None


class _Watch:
    """Whether the scheduler is still there and has a worker.

    Asked every :data:`_CHECK_S` seconds while a sweep waits: a notice after
    :data:`NO_WORKER_NOTICE` seconds without a live worker, :class:`_Fault` after
    ``worker_timeout`` seconds or with the scheduler gone.
    """

    def __init__(self, client: Any, worker_timeout: float | None, timeout: float) -> None:
        self.client = client
        self.address = _address(client)
        self.worker_timeout = worker_timeout
        # Each question is bounded: a scheduler that hangs must not hang the sweep's loop.
        self.timeout = max(timeout, _CHECK_S)
        self.next_check = time.monotonic()
        self.alive()

    def alive(self) -> None:
        self.alive_at = time.monotonic()
        self.noticed = False

    def lost(self) -> bool:
        # "connecting" while distributed tries to reconnect, then "closed".
        return self.client.status != "running"

    def cancelled(self) -> str:
        """Say why a future was cancelled that this sweep did not cancel."""
        if self.lost():
            return f"lost the Dask scheduler {self.address}"
        return f"a point was cancelled on the Dask scheduler {self.address} (by another client?)"

    def check(self) -> None:
        if time.monotonic() < self.next_check:
            return
        if self.lost():
            raise _Fault(f"lost the Dask scheduler {self.address}")
        try:
            workers = len(self.client.nthreads(callback_timeout=self.timeout))
        except Exception:  # no answer in time, or the connection went while asking
            if self.lost():
                raise _Fault(f"lost the Dask scheduler {self.address}") from None
            workers = 0  # none known to be alive
        now = time.monotonic()
        self.next_check = now + _CHECK_S
        if workers:
            self.alive()
            return
        idle = now - self.alive_at
        if self.worker_timeout is not None and idle >= self.worker_timeout:
            raise _Fault(
                f"no Dask worker alive at {self.address} for {self.worker_timeout:g} s "
                "(the worker timeout): gave up"
            )
        if not self.noticed and idle >= NO_WORKER_NOTICE:
            self.noticed = True
            if self.worker_timeout is None:
                then = "--worker-timeout S (worker_timeout in Python) gives up after S s"
            else:
                then = f"giving up after {self.worker_timeout:g} s"
            _log.warning(
                "no Dask worker alive at %s for %g s; waiting (%s)",
                self.address,
                NO_WORKER_NOTICE,
                then,
            )


def _task_key(task: tuple[Point, ...], seed: int) -> str:
    """Return a Dask key: the point's for one point, a hash of the points' keys for a curve."""
    if len(task) == 1:
        name = task[0].key
    else:
        name = hashlib.sha256(" ".join(pt.key for pt in task).encode()).hexdigest()[:16]
    kind = "point" if len(task) == 1 else "curve"
    return f"nasch-{kind}-{name}-{seed}-{__version__}"


def _describe(task: tuple[Point, ...]) -> str:
    """Describe the point, or the curve's first point and its densities, for an error note."""
    if len(task) == 1:
        return str(task[0].to_dict())
    return f"{task[0].to_dict()} (curve of densities {[pt.density for pt in task]})"


def _annotated(task: tuple[Point, ...], func: PointFunction, seed: int) -> list[dict]:
    try:
        return compute_task(task, func, seed)
    except Exception as exc:
        exc.add_note(f"in sweep point {_describe(task)}")
        raise
