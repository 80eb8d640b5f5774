"""Where a dataset's members run by default, and how long they take: their work, timed
on the members to do, against a local cluster's start-up.

The work is timed as the dry run times it (``time_work``): the first member's compiled
kernels loaded, its rate (simulated s per wall s), and a member's set-up (the equilibrium
and the tables) on the last one, so that the kernels, loaded once per process, are not
counted per member; every member is assumed to take as long. A local cluster adds its
start-up (cluster.CLUSTER_START_S) and shares the members out. Without ``--workers`` or
``--scheduler`` a dataset runs where that ends sooner (``choose``): a few short members
end in this process before a cluster has started (4 members of 0.4 s: 2.8-3.1 s from the
command line, against 9.7 to 13.2 s on a cluster of two workers).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

from gear_vib_node.batch.cluster import CLUSTER_START_S, cluster_pays, default_workers
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.config.params import Params


@dataclass(frozen=True)
class Work:
    """The members to do and what one takes: set-up and rate, timed (``time_work``)."""

    members: int
    simulated_s: float  # per member: transient and duration
    setup_s: float  # wall s of a member's set-up (equilibrium, tables), kernels loaded
    rate: float  # simulated s per wall s of one process

    @property
    def per_member_s(self) -> float:
        """Wall seconds of one member."""
        return self.setup_s + self.simulated_s / self.rate if self.rate else 0.0

    @property
    def total_s(self) -> float:
        """Wall seconds of every member, one after the other in one process."""
        return self.per_member_s * self.members

    def wall_s(self, workers: int, scheduler: str | None = None) -> float:
        """Wall seconds on ``workers`` (0: this process; a new local cluster adds its
        start-up, an existing scheduler none)."""
        if workers == 0 and scheduler is None:
            return self.total_s
        start = 0.0 if scheduler is not None else CLUSTER_START_S
        return start + self.per_member_s * math.ceil(self.members / max(workers, 1))


def time_work(spec: DatasetSpec, todo: Sequence[str], calibrate_s: float = 0.1) -> Work:
    """The work of the members ``todo`` (their resolved parameters, JSON): the first
    member run for ``calibrate_s`` simulated seconds (after a fifth of it, which loads the
    compiled kernels), then the last one's set-up alone, with the kernels in hand (the
    first one's, for a single member)."""
    from gear_vib_node.numerics.simulation import Simulation

    per = spec.transient_s + spec.duration_s
    if not todo:
        return Work(0, per, 0.0, 0.0)
    t0 = time.perf_counter()
    sim = Simulation(Params.from_json(todo[0]))
    sim.run_for(0.2 * calibrate_s)
    t1 = time.perf_counter()
    sim.run_for(calibrate_s)
    t2 = time.perf_counter()
    setup = t1 - t0
    if len(todo) > 1:
        Simulation(Params.from_json(todo[-1]))
        setup = time.perf_counter() - t2
    return Work(len(todo), per, setup, calibrate_s / max(t2 - t1, 1e-9))


def choose(work: Work, workers: int | None, scheduler: str | None
           ) -> tuple[int, str, str]:
    """(workers to run on, 0 for this process; where, in words; why, empty when it was
    asked for). ``workers`` or a ``scheduler`` given are kept; by default this process,
    unless a local cluster of one worker per core ends sooner, its start-up included
    (cluster.cluster_pays)."""
    if scheduler is not None:
        return default_workers() if workers is None else workers, f"on {scheduler}", ""
    if workers is not None:
        return workers, (f"on a local cluster of {workers} worker(s)" if workers
                         else "in this process"), ""
    n = default_workers()
    if work.members <= 1 or n <= 1:
        return 0, "in this process", (f"{'one member' if work.members <= 1 else 'one core'}"
                                      ": nothing would run beside it")
    work_text = f"about {work.total_s:.1f} s of members"
    start = f"its start-up, {CLUSTER_START_S:g} s, costs"
    if cluster_pays(work.total_s, work.members, n):
        return n, f"on a local cluster of {n} workers", (
            f"{work_text}: the cluster saves more than {start}")
    return 0, "in this process", (f"{work_text}: a local cluster would save less than "
                                  f"{start}; --workers N for one anyway")
