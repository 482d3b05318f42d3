"""Set-up of the worker processes of a sweep's LocalCluster: a Dask preload module.

Ctrl-C in a terminal interrupts every process of the foreground group, the cluster's worker
processes too: each would print a ``KeyboardInterrupt`` traceback. They leave the interrupt
to the sweep's process instead, which cancels their work and closes the cluster (stopping
them); a worker restarted by its nanny runs this again.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """Ignore ``SIGINT`` in this worker process (called by distributed at start-up).

    Parameters
    ----------
    worker : distributed.Worker
        The worker being set up (not used: the signal is the process's).
    """
    # A signal handler can only be set in the main thread (where the worker's loop runs).
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
