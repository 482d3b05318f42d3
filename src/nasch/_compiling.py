"""One line when numba compiles, so that a first run does not sit in silence.

numba compiles a kernel on its first call with new argument types, unless its disk cache
holds it (then it loads in well under a second). The compilation of the simulation kernels
takes seconds to tens of seconds of CPU, once per installation and version. Inside
:func:`compile_notice`, numba's compile events (fired on a cache miss only, never for a
load) print one line when the first compilation starts and one when compiling has ended,
on the ``nasch.compile`` logger at level WARNING (so the lines reach stderr also when the
caller configured no logging).

Turn it off with the environment variable ``NASCH_COMPILE_NOTICE=0``, with
``logging.getLogger("nasch.compile").setLevel(logging.ERROR)``, or with ``--quiet`` on the
command line.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from numba.core import event

__all__ = ["NOTICE_ENV", "compile_notice"]

#: Set to ``0`` to silence the notice (the CLI's ``--quiet`` silences every notice).
NOTICE_ENV = "NASCH_COMPILE_NOTICE"

#: Compilations that follow each other within this many seconds are one (a kernel's callees
#: compile inside it, but separate kernels called one after the other are separate events).
GAP_SECONDS = 0.5

_log = logging.getLogger("nasch.compile")
# A block inside another one in the same thread (a warm-up of several groups, each a run
# with its own notice) stays silent: the outer block's lines cover it.
_inside = threading.local()


@contextmanager
def compile_notice(what: str, seconds: float) -> Iterator[None]:
    """Announce the compilation that happens inside the block: one line before, one after.

    Parameters
    ----------
    what : str
        What is compiled, e.g. ``"the simulation kernels"``.
    seconds : float
        The expected compile time, stated in the line (CPU seconds on a current machine).

    Notes
    -----
    The listener counts nested compilations (a kernel compiles the kernels it calls), and
    joins compilations less than :data:`GAP_SECONDS` apart, so that a burst of them is one
    pair of lines; the closing line comes when the burst is over (or at the end of the
    block). Compilation may happen in a worker thread of
    :func:`nasch.engine.driver.for_replicas`; the listener is shared by all threads.

    Yields
    ------
    None
        Control to the block, which runs with the listener installed (or silently, when
        the notice is off, the block is inside another one, or the logger drops warnings).
    """
    off = os.environ.get(NOTICE_ENV, "1").strip() == "0"
    if off or getattr(_inside, "active", False) or not _log.isEnabledFor(logging.WARNING):
        yield
        return
    listener = _Announcer(what, seconds)
    _inside.active = True
    try:
        with event.install_listener("numba:compile", listener):
            yield
    finally:
        _inside.active = False
        listener.close()


class _Announcer(event.Listener):
    """numba compile-event listener: a line at the first start, one when the burst ends."""

    def __init__(self, what: str, seconds: float) -> None:
        self._what = what
        self._seconds = seconds
        self._depth = 0
        self._start: float | None = None  # of the burst being reported
        self._end = 0.0
        self._timer: threading.Timer | None = None
        self._lock = threading.Lock()

    def on_start(self, event) -> None:
        with self._lock:
            if self._timer is not None:  # another compilation right after: the same burst
                self._timer.cancel()
                self._timer = None
            if self._start is None:
                self._start = time.perf_counter()
                _log.warning(
                    "compiling %s (first run only, about %.0f s)...", self._what, self._seconds
                )
            self._depth += 1

    def on_end(self, event) -> None:
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self._end = time.perf_counter()
                self._timer = threading.Timer(GAP_SECONDS, self._done)
                self._timer.daemon = True
                self._timer.start()

    def _done(self) -> None:
        with self._lock:
            if self._timer is None or self._start is None:
                return
            self._timer = None
            _log.warning("compiled in %.1f s", self._end - self._start)
            self._start = None

    def close(self) -> None:
        """Print the closing line now if it is still due (the block ended inside the gap)."""
        with self._lock:
            timer = self._timer
        if timer is not None:
            timer.cancel()
            self._done_now()

    def _done_now(self) -> None:
        with self._lock:
            if self._start is not None and self._depth == 0:
                _log.warning("compiled in %.1f s", self._end - self._start)
                self._start = None
            self._timer = None
