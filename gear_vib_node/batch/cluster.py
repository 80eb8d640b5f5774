"""Running independent tasks on Dask distributed: the sweep's points, a dataset's members.

A task is a call of a pure function: its result depends on its arguments only, never on
the worker that ran it or the order, so results do not depend on the number of workers.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any


def run_unordered(fn: Callable[..., Any], tasks: Sequence[tuple], workers: int | None = None,
                  scheduler: str | None = None) -> Iterator[Any]:
    """``fn(*args)`` for every ``args`` in ``tasks``, yielded as they finish.

    ``workers=0`` (and no scheduler) runs them in this process, in order; otherwise on a
    LocalCluster of ``workers`` single-threaded processes (default: one per core) bound to
    127.0.0.1, or on the cluster at ``scheduler`` (tcp://host:8786). The cluster is closed
    when the iterator is exhausted or closed.
    """
    if workers == 0 and scheduler is None:
        for args in tasks:
            yield fn(*args)
        return
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None)
    client = Client(cluster if cluster is not None else scheduler)
    try:
        futures = [client.submit(fn, *args, pure=False) for args in tasks]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
