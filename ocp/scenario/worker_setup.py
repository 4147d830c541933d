"""Dask preload for the local cluster's worker processes: Ctrl-C is the
command's, not theirs.

A terminal's Ctrl-C reaches every process of the foreground group, the
workers too; each would die with a KeyboardInterrupt traceback of its own
while the ``ocp run`` process is stopping the sweep (cancelling the runs,
closing the cluster: :mod:`ocp.scenario.cluster`).  So a worker ignores
SIGINT, and the command ends it.  Its Dask logs are off too: once the
command has closed the scheduler, a heartbeat in flight would print a
traceback of its own.
"""
from __future__ import annotations

import logging
import signal
import threading


def dask_setup(worker) -> None:  # noqa: ARG001 (Dask's preload hook)
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
