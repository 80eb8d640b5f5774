"""Running independent tasks on Dask distributed: the sweep's points, a dataset's members.

A task is a call of a pure function: its result depends on its arguments only, never on
the worker that ran it or the order, so results do not depend on the number of workers.

A local cluster costs its start-up before the first result (``CLUSTER_START_S``): the
worker processes start, each imports the package and loads the compiled kernels that
this process has loaded already, and they stop at the end. Work smaller than that ends
sooner in this process (``cluster_pays``).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from gear_vib_node.errors import UserError, shorten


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
        cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = connect(Client, scheduler)
    try:
        futures = [client.submit(fn, *args, pure=False) for args in tasks]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# s: what a local cluster of one worker per core adds to a run, less the tasks' own work:
# its processes, each importing the package and loading the compiled kernels, and their
# stopping. bench/bench_cluster_start.py measures it, from a new process as the command
# line runs: a median of 6.4 s on the 2-core host (5.7 to 7.1 s over 7 rounds); 6 s taken
CLUSTER_START_S = 6.0


def default_workers() -> int:
    """The workers of a local cluster by default: one per core."""
    return os.cpu_count() or 1


def cluster_pays(work_s: float, tasks: int, workers: int,
                 start_s: float = CLUSTER_START_S) -> bool:
    """Whether ``tasks`` tasks that take ``work_s`` wall seconds in all, one after the
    other in this process, end sooner on a new local cluster of ``workers``: its start-up
    ``start_s`` (s) plus the largest share of the tasks (ceil(tasks / workers) of them)
    is less than ``work_s``. Never with one worker or one task: nothing runs beside."""
    if workers <= 1 or tasks <= 1:
        return False
    return start_s + work_s * math.ceil(tasks / workers) / tasks < work_s


SCHEDULER_URL = re.compile(r"^(tcp|tls)://[A-Za-z0-9.\-\[\]:]+:(\d{1,5})$")
CONNECT_TIMEOUT_S = 10


def check_scheduler(url: str) -> None:
    """A scheduler address: tcp://host:port (or tls://), the port in [1, 65535]."""
    m = SCHEDULER_URL.match(url)
    if not m or not 1 <= int(m.group(2)) <= 65535:
        raise UserError(f"--scheduler {shorten(url)}: not a scheduler address; allowed "
                        "tcp://host:port, e.g. tcp://127.0.0.1:8786")


def connect(client_type: Any, url: str) -> Any:
    """A client of the scheduler at ``url``, or a UserError when none answers there."""
    check_scheduler(url)
    try:
        return client_type(url, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError) as exc:
        raise UserError(f"--scheduler {url}: no scheduler answered within "
                        f"{CONNECT_TIMEOUT_S} s ({type(exc).__name__}); allowed the address "
                        "of a running dask scheduler") from exc


def reach_scheduler(url: str) -> None:
    """Connect to the scheduler at ``url`` and let go: a run checks it answers before it
    makes anything (a dataset folder, a results file)."""
    from dask.distributed import Client

    connect(Client, url).close()
