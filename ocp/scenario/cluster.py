"""The independent runs of a sweep on Dask distributed.

A local cluster by default (one single-threaded worker process per run, at
most one per CPU), or an existing scheduler by address.  Every check is
done before anything is submitted (:func:`~ocp.scenario.execute.run_scenario`),
each run writes its own record folder as it finishes (staged and renamed,
as a serial run does), and a run that is interrupted leaves only its
staging folder, so ``--resume`` does the rest.
"""
from __future__ import annotations

import logging
import os
from typing import Callable

from ..errors import OcpError

#: The workers' preload (Ctrl-C is the command's: ocp/scenario/worker_setup.py).
WORKER_SETUP = "ocp.scenario.worker_setup"


def _client(scheduler: str, workers: int | None, n_runs: int):
    # dask loads only when a sweep runs on it (start-up time of every other command)
    from dask.distributed import Client, LocalCluster  # start-up: only for sweeps on Dask
    if scheduler == "local":
        n = workers or max(1, min(n_runs, os.cpu_count() or 1))
        # One thread per worker: a conversion is single-threaded (BLAS pinned), so
        # processes, not threads, run runs side by side.
        # Dask's own logs off: a run's failure reaches the command through its
        # future (one line), and on Ctrl-C a worker whose scheduler has just
        # closed would otherwise print a heartbeat traceback.
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, preload=[WORKER_SETUP],
                               silence_logs=logging.CRITICAL)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout="10s"), None
    except (OSError, TimeoutError) as exc:
        raise OcpError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None


def dask_available() -> bool:
    try:
        import distributed  # noqa: F401  (start-up: only asked when a sweep runs)
    except ImportError:
        return False
    return True


def run_on_dask(fn: Callable, tasks: list[tuple], *, scheduler: str, workers: int | None,
                on_done: Callable) -> list:
    """``fn(*task)`` for every task on the cluster; ``on_done(result)`` as
    each finishes; the results in task order."""
    from dask.distributed import as_completed  # start-up: only for sweeps on Dask
    client, cluster = _client(scheduler, workers, len(tasks))
    try:
        futures = [client.submit(fn, *task, pure=False) for task in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(tasks)
        try:
            for future in as_completed(futures):
                result = future.result()
                results[index[future.key]] = result
                on_done(result)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
        return results
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
