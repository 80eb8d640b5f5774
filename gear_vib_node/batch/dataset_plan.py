"""The dry run's plan: a dataset's members, the simulated time, the disk, and how long
it takes where it would run (batch/workload.py: the work timed on the members to do, a
local cluster's start-up included)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gear_vib_node.batch.cluster import CLUSTER_START_S
from gear_vib_node.batch.dataset import DatasetFolder, Member, _cell, members_of
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.batch.workload import Work, choose, time_work
from gear_vib_node.config.params import Params


@dataclass(frozen=True)
class Plan:
    """What a dataset takes: members, simulated seconds, bytes on disk, the work, where it
    runs and the wall seconds there (a new cluster's start-up included)."""

    members: list[Member]
    todo: int
    simulated_s: float
    disk_bytes: int
    work: Work
    workers: int  # 0: this process
    where: str
    why: str  # empty when --workers or --scheduler chose
    start_s: float  # of wall_s: a new local cluster's start-up (0 in this process)
    wall_s: float


def plan(spec: DatasetSpec, out: Path, workers: int | None = None,
         scheduler: str | None = None, calibrate_s: float = 0.1) -> Plan:
    """The members, the totals, the work (``time_work``) and where and how long it runs
    (``choose``; ``workers``/``scheduler`` as for dataset.run_dataset)."""
    from gear_vib_node.runtime.resources import estimate

    members = members_of(spec)
    done: set[str] = set()
    if (out / "dataset.json").exists():
        done = DatasetFolder(out, spec).open()
    todo = [m for m in members if m.id not in done]
    disk = sum(estimate(Params.from_json(m.params_json), spec.duration_s, spec.format,
                        spec.topics or None, spec.channels or None).file_bytes
               for m in todo)
    work = time_work(spec, [m.params_json for m in todo], calibrate_s)
    chosen, where, why = choose(work, workers, scheduler)
    start = CLUSTER_START_S if chosen and scheduler is None else 0.0
    return Plan(members, len(todo), work.simulated_s * len(todo), disk, work, chosen, where,
                why, start, work.wall_s(chosen, scheduler))


def describe_plan(spec: DatasetSpec, p: Plan, limit: int = 20) -> str:
    """The dry run's text: a table of members (the first ``limit``), then the totals."""
    from gear_vib_node.runtime.resources import _size

    keys = [f.key for f in spec.factors]
    case = f"{'case':16s} " if spec.cases else ""
    lines = [f"{'member':8s} {case}{'fault':10s} " + " ".join(f"{k:>24s}" for k in keys)
             + f" {'seed':>6s}"]
    for m in p.members[:limit]:
        params = Params.from_json(m.params_json)
        case = f"{m.labels['case']:16s} " if spec.cases else ""
        lines.append(f"{m.id:8s} {case}{m.labels['fault']:10s} "
                     + " ".join(f"{_cell(params[k])!s:>24s}" for k in keys)
                     + f" {m.seed:6d}")
    if len(p.members) > limit:
        lines.append(f"... and {len(p.members) - limit} more")
    lines.append(f"{len(p.members)} members ({p.todo} to do), {spec.format}; "
                 f"{spec.transient_s + spec.duration_s:g} s simulated each "
                 f"({spec.transient_s:g} s transient), {p.simulated_s:g} s in all")
    lines.append(f"disk: about {_size(p.disk_bytes)} (uncompressed payload; zstd MCAP is "
                 "smaller)")
    if p.todo:
        w = p.work
        took = f"{p.wall_s / 60:.1f} min" if p.wall_s >= 60 else f"{p.wall_s:.1f} s"
        start = f", {p.start_s:g} s of it the cluster's start-up" if p.start_s else ""
        lines.append(f"time: about {took} {p.where}{start}" + (f" ({p.why})" if p.why else ""))
        lines.append(f"      (calibrated on the members to do: {w.rate:.1f}x real time, "
                     f"{w.setup_s:.2f} s set-up per member)")
    return "\n".join(lines)
