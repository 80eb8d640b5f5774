"""Labelled datasets: a spec, its members, one file per member and a manifest, on Dask.

A spec (YAML, docs/DATASETS.md) names a base (preset, parameter files, parameters,
scenario), cases, factors and replicates. Every combination of a case and the factors'
values, times every replicate, is a *member*: one simulation, written as one file (MCAP
or npz) with its ground truth inside (the condition topic or table, the resolved
parameters). A case is a named set of parameters (a class); a factor is a grid of values
or a random draw (uniform, log-uniform or choice, with a count and a seed: the draw comes
from a counter-based generator keyed by that seed and the factor, so the members are the
same on every machine). A replicate sets every seed key (the sensor noise, the random
load, the pitting layout) to its seed.

Files in the dataset folder ``DIR``:
- ``m00000.mcap`` (or ``.npz``), one per member;
- ``manifest.csv``: one row per member (columns: batch/manifest.py: ``MANIFEST_COLUMNS``,
  the labels: the case, the condition channels, the keys of the cases and factors, the
  base's keys, the faults' places and the seeds, then ``TRAILING_COLUMNS``), written as
  members finish and sorted by member at the end;
- ``manifest.json``: each column's unit and description, and the spec;
- ``dataset.json``: the spec as read, the contents of the files it names, its hash and
  the package version. A rerun with the same spec computes only what is missing (or
  failed); a changed spec is refused, so a folder never mixes specs.

Each member depends on the spec only: not on the number of workers, nor on the order
in which they run, nor on the other members.
"""

from __future__ import annotations

import csv
import hashlib
import json
import re
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset_spec import SEED_KEYS, DatasetSpec, package_version, spec_error
from gear_vib_node.batch.manifest import (
    MANIFEST_COLUMNS,
    TRAILING_COLUMNS,
    label_columns,
    write_manifest_record,
)
from gear_vib_node.config.params import Params
from gear_vib_node.contract.channels import CONDITION_KEYS
from gear_vib_node.errors import ParamError, UserError, shorten
from gear_vib_node.host.interrupt import StopRequest
from gear_vib_node.model import faults

__all__ = ["MANIFEST_COLUMNS", "TRAILING_COLUMNS", "DatasetFolder", "Member", "label_columns",
           "make_member", "members_of", "read_manifest", "run_dataset"]


# ---- members ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Member:
    """One simulation of the dataset: its id, file, parameters and labels."""

    index: int
    id: str
    file: str
    params_json: str
    replicate: int
    seed: int
    labels: dict = field(default_factory=dict)  # manifest label column -> value


def members_of(spec: DatasetSpec) -> list[Member]:
    """Every member, in the spec's order (the cases vary slowest, then the first factor;
    replicates fastest); each resolved and checked, so a bad combination is refused before
    any run."""
    import itertools

    base = spec.base_params()
    keys = [c for c in label_columns(spec) if c not in CONDITION_KEYS and c != "case"]
    width = max(5, len(str(spec.member_count - 1)))
    grids = [f.values for f in spec.factors]
    out = []
    checked: set[str] = set()
    combos = itertools.product(spec.cases or (None,), *grids, spec.seeds)
    for index, combo in enumerate(combos):
        case, *values, seed = combo
        overrides = dict(case.values) if case else {}
        overrides.update({f.key: v for f, v in zip(spec.factors, values, strict=True)})
        overrides.update({k: seed for k in spec.seed_keys})
        if spec.topics:
            overrides["record.topics"] = list(spec.topics)
        mid = f"m{index:0{width}d}"
        shown = ", ".join(([f"case {case.name}"] if case else []) + [
            f"{k}={v}" for k, v in zip((f.key for f in spec.factors), values, strict=True)])
        try:
            params = base.updated(overrides)
            _check_feasible_once(params, checked)
        except ParamError as exc:
            raise spec_error(f"member {mid} ({shown})", str(exc)) from exc
        if spec.channels:
            _check_channels(spec.channels, params, mid)
        labels = _labels(params, keys, case)
        out.append(Member(index, mid, f"{mid}.{spec.format}", params.to_json(),
                          index % len(spec.seeds), seed, labels))
    return out


def _check_feasible_once(params: Params, checked: set[str]) -> None:
    """What ``simulate`` refuses, refused here too (the supports' equilibrium, the fault
    kinds' limits, the modes), once per parameter set but for the seeds: replicates
    differ in draws, not in what can be simulated."""
    from gear_vib_node.model.feasibility import check

    key = json.dumps({k: v for k, v in params.values.items() if k not in SEED_KEYS},
                     sort_keys=True)
    if key not in checked:
        check(params)
        checked.add(key)


def _check_channels(channels: Sequence[str], params: Params, mid: str) -> None:
    allowed = npz_arrays(params)
    for c in channels:
        if c not in allowed:
            raise spec_error(f"channels ({mid})", f"{shorten(c)} is not an npz array; "
                              f"allowed {', '.join(allowed)}")


def _labels(params: Params, keys: Sequence[str], case: Any = None) -> dict[str, Any]:
    """The fault label, the member's case (with cases), the condition channels at the
    start, and the dotted ``keys``."""
    labels: dict[str, Any] = {"fault": fault_label(params)}
    if case is not None:
        labels["case"] = case.name
    labels.update({name: params[key] for name, key in CONDITION_KEYS.items()})
    labels.update({k: params[k] for k in keys})
    return labels


def fault_label(params: Params) -> str:
    """The fault kinds present, joined by ``+`` (``healthy`` when none)."""
    return faults.label(params)


# ---- one member (runs in a Dask worker) ------------------------------------------------
def make_member(params_json: str, duration_s: float, transient_s: float, start_ns: int,
                path: str, channels: Sequence[str]) -> dict[str, Any]:
    """Simulate one member into ``path``; returns its status, each channel group's rate
    (Hz) and rows, and its wall time (s).

    Pure but for the file it writes: the result depends on the arguments only. A failure
    the member itself causes (the solver, the disk) is a status, not an exception, so
    one member does not stop the dataset.
    """
    from gear_vib_node.config.runmeta import sensor_rate_hz
    from gear_vib_node.errors import RecorderError
    from gear_vib_node.numerics.dopri5 import SolverError
    from gear_vib_node.runtime.offline import run_offline
    from gear_vib_node.runtime.outlets import McapOutlet, NpzOutlet

    target = Path(path)
    remove_member_files(target)
    params = Params.from_json(params_json)
    outlet = (NpzOutlet(target, _npz_keep(channels)) if target.suffix == ".npz"
              else McapOutlet(target, params))
    t0 = time.perf_counter()
    sensor_rate = sensor_rate_hz(params)
    rates = {"model_rate_hz": float(params["output.sample_rate_hz"]),
             "sensor_rate_hz": "" if sensor_rate is None else sensor_rate}
    try:
        summary = run_offline(params, duration_s, [outlet], transient_s, None, start_ns)
    except (SolverError, RecorderError, UserError) as exc:
        remove_member_files(target)
        return {"status": "failed", "message": str(exc), "samples": 0, **rates,
                "model_samples": 0, "sensor_samples": 0,
                "wall_s": round(time.perf_counter() - t0, 3)}
    size, digest = file_digest(target)
    return {"status": "done", "message": "", "samples": summary.samples, **rates,
            "model_samples": summary.samples, "sensor_samples": outlet.sensor_rows,
            "wall_s": round(time.perf_counter() - t0, 3), "bytes": size, "sha256": digest}


def file_digest(path: Path) -> tuple[int, str]:
    """(size in bytes, SHA-256 hex) of a file."""
    with open(path, "rb") as fh:
        return path.stat().st_size, hashlib.file_digest(fh, "sha256").hexdigest()


def _intact(path: Path, row: Mapping[str, str]) -> bool:
    """Whether a done member's file is still the one its row describes (size first: a
    truncated file is found without reading it)."""
    if not path.is_file() or str(path.stat().st_size) != row.get("bytes"):
        return False
    return file_digest(path)[1] == row.get("sha256")


def _npz_keep(channels: Sequence[str]) -> list[str] | None:
    """The npz arrays of ``channels`` (named as in the npz: ``acc_y1``,
    ``sensor_pinion_bearing_y``), with their time columns; None (all) without."""
    if not channels:
        return None
    sensor_time = ["sensor_t"] if any(c.startswith("sensor_") for c in channels) else []
    return ["t", *sensor_time, *channels]


def npz_arrays(params: Params) -> list[str]:
    """The per-sample arrays an npz member can keep (``channels:``): the model's
    channels, the tacho levels and the sensors' columns."""
    from gear_vib_node.contract.channels import CHANNELS
    from gear_vib_node.measurement.chain import SensorChain
    from gear_vib_node.measurement.tacho import TACHO_CHANNELS

    chain = SensorChain.of(params)
    sensors = [f"sensor_{n}" for n in chain.names[1:]] if chain is not None else []
    return [*list(CHANNELS)[1:], *TACHO_CHANNELS, *sensors]


def remove_member_files(target: Path) -> None:
    """Remove a member's file and its split parts (``m00001_1.mcap``) and a ``.part``."""
    folder = target.parent
    if not folder.is_dir():
        return
    pattern = re.compile(rf"{re.escape(target.stem)}(_\d+)?{re.escape(target.suffix)}"
                         r"(\.part)?")
    for f in folder.iterdir():
        if pattern.fullmatch(f.name):
            f.unlink(missing_ok=True)


# ---- the folder ------------------------------------------------------------------------
class DatasetFolder:
    """The dataset folder: its spec record, manifest and member files."""

    def __init__(self, folder: Path, spec: DatasetSpec):
        self.folder = folder
        self.spec = spec
        self.manifest = folder / "manifest.csv"
        self.manifest_record = folder / "manifest.json"
        self.record = folder / "dataset.json"
        self.columns = [*MANIFEST_COLUMNS, *label_columns(spec), *TRAILING_COLUMNS]

    def open(self) -> set[str]:
        """Check the folder against the spec; return the ids of the members done.

        A new folder gets ``dataset.json`` first, and ``manifest.json`` (which the spec
        alone decides). A folder of another spec is refused with what differs; a folder
        that is not a dataset's, and not empty, is refused."""
        if self.folder.exists() and not self.folder.is_dir():
            raise UserError(f"--out {self.folder}: is a file; allowed a folder")
        if not self.record.exists():
            if self.folder.is_dir() and any(self.folder.iterdir()):
                raise UserError(f"--out {self.folder}: not empty and not a dataset folder "
                                "(no dataset.json); allowed a new or empty folder")
            self.folder.mkdir(parents=True, exist_ok=True)
            self._write_record()
            write_manifest_record(self.manifest_record, self.spec, self.columns)
            return set()
        self._check_record()
        if not self.manifest.exists():
            return set()
        rows = read_manifest(self.manifest)
        if rows and list(rows[0]) != self.columns:
            raise UserError(f"{self.manifest}: its columns are not this spec's; remove the "
                            "folder or choose another --out")
        return {r["member"] for r in rows
                if r["status"] == "done" and _intact(self.folder / r["file"], r)}

    def _write_record(self) -> None:
        body = {"spec_hash": self.spec.digest, "version": package_version(),
                "members": self.spec.member_count, "spec": self.spec.raw,
                "files": self.spec.files_text}
        self.record.write_text(json.dumps(body, indent=1, sort_keys=True, default=str)
                               + "\n")

    def _check_record(self) -> None:
        try:
            old = json.loads(self.record.read_text())
        except (OSError, ValueError) as exc:
            raise UserError(f"{self.record}: unreadable ({exc}); remove the folder or "
                            "choose another --out") from exc
        if old.get("spec_hash") == self.spec.digest:
            return
        diff = _differences({"spec": old.get("spec"), "files": old.get("files"),
                             "version": old.get("version")},
                            json.loads(json.dumps({"spec": self.spec.raw,
                                                   "files": self.spec.files_text,
                                                   "version": package_version()}, default=str)))
        what = "; ".join(diff[:4]) + (f"; and {len(diff) - 4} more" if len(diff) > 4 else "")
        raise UserError(f"--out {self.folder}: holds a dataset of another spec ({what}); a "
                        "rerun must use the same spec: choose another --out, or remove it")

    def append(self, member: Member, result: Mapping[str, Any]) -> None:
        """One finished member's row, flushed at once."""
        row = {"member": member.id, "file": member.file, **member.labels,
               "replicate": member.replicate, "seed": member.seed,
               "duration_s": self.spec.duration_s, "transient_s": self.spec.transient_s,
               "spec_hash": self.spec.digest, "version": package_version(), **result}
        new = not self.manifest.exists()
        with open(self.manifest, "a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=self.columns, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow({k: _cell(v) for k, v in row.items()})

    def finish(self) -> None:
        """One row per member (the newest when a member ran twice), sorted by member."""
        if not self.manifest.exists():
            return
        latest = {r["member"]: r for r in read_manifest(self.manifest)}
        tmp = self.manifest.with_suffix(".csv.part")
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=self.columns)
            w.writeheader()
            w.writerows(latest[k] for k in sorted(latest))
        tmp.replace(self.manifest)


def _cell(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    if isinstance(value, float):
        return repr(value)
    return value


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in sorted(old.keys() | new.keys(), key=str):
            out += _differences(old.get(k, "(absent)"), new.get(k, "(absent)"),
                                f"{prefix}{k}.")
        return out
    return [] if old == new else [f"{prefix.rstrip('.')}: {shorten(old, 30)} -> "
                                  f"{shorten(new, 30)}"]


def read_manifest(path: str | Path) -> list[dict[str, str]]:
    """The rows of a manifest CSV."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---- running ---------------------------------------------------------------------------
Progress = Callable[[int, int, float, int], None]  # (done, total, wall s, failed)


def run_dataset(spec: DatasetSpec, out: Path, workers: int | None = None,
                scheduler: str | None = None, progress: Progress | None = None,
                announce: Callable[[str], None] | None = None) -> tuple[int, int]:
    """Make every member not yet done in ``out``; returns (computed now, failed now).

    ``workers``/``scheduler`` as for cluster.run_unordered, but for the default (neither):
    this process, unless a local cluster of one worker per core ends the members sooner,
    its start-up included (workload.choose, on the members timed as the dry run times
    them). ``announce`` gets where they run, in words. With ``scheduler``, the workers
    write the member files into ``out`` themselves: it must be a path every worker sees (a
    shared file system).
    """
    from gear_vib_node.batch.cluster import default_workers, run_unordered
    from gear_vib_node.batch.workload import Work, choose, time_work

    members = members_of(spec)
    folder = DatasetFolder(out, spec)
    done = folder.open()
    if not folder.manifest_record.exists():  # a folder begun before manifest.json was
        write_manifest_record(folder.manifest_record, spec, folder.columns)
    todo = [m for m in members if m.id not in done]
    # timing one member costs a moment; with one member or one core nothing runs beside
    timed = workers is None and scheduler is None and len(todo) > 1 and default_workers() > 1
    work = (time_work(spec, [m.params_json for m in todo]) if timed
            else Work(len(todo), 0.0, 0.0, 0.0))
    workers, where, why = choose(work, workers, scheduler)
    if announce is not None:
        announce(f"{where} ({why})" if why else where)
    tasks = [(m.params_json, spec.duration_s, spec.transient_s, spec.start_ns,
              str((out / m.file).resolve()), spec.channels, m.index) for m in todo]
    t0 = time.monotonic()
    failed = done_now = 0
    by_index = {m.index: m for m in todo}
    results = run_unordered(_indexed_member, tasks, workers, scheduler)
    with StopRequest() as stop:
        try:
            for index, result in results:
                folder.append(by_index[index], result)
                done_now += 1
                failed += result["status"] != "done"
                if progress:
                    progress(done_now, len(todo), time.monotonic() - t0, failed)
                if stop.requested:
                    break
        finally:
            results.close()  # a cluster's workers stop with it
            folder.finish()
    if stop.requested:
        raise DatasetStopError(stop.requested, done_now, len(todo))
    return len(todo), failed


class DatasetStopError(Exception):
    """A signal stopped the run after ``done`` of ``todo`` members; the manifest lists
    them, and a rerun makes the rest."""

    def __init__(self, signal_name: str, done: int, todo: int):
        super().__init__(f"{signal_name}: stopped after {done} of {todo} members; the "
                         "manifest lists them, and a rerun with the same spec makes the rest")
        self.done, self.todo = done, todo


def _indexed_member(*args: Any) -> tuple[int, dict[str, Any]]:
    """``make_member`` with the member's index carried through (results come unordered)."""
    *member_args, index = args
    return index, make_member(*member_args)


def print_progress(done: int, total: int, wall: float, failed: int) -> None:
    """A progress line on stderr: members done, failures, estimated time left."""
    eta = wall / done * (total - done) if done else 0.0
    bad = f", {failed} failed" if failed else ""
    print(f"  {done}/{total} members{bad}, {wall:6.1f} s, eta {eta:6.1f} s", file=sys.stderr,
          flush=True)
