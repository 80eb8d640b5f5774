"""``gear-vib export``: a dataset folder into one of the registry's formats.

Everything the user can get wrong is checked before a sample is read (the format and its
options, the output, the dataset's members, the holdout, the window against the first
member); the export is written into a hidden folder beside ``--out`` and renamed into
place when complete, so an error or an interrupt leaves nothing half-written. Every
export folder holds, beside the format's files, ``_manifest.csv`` (the dataset's
manifest rows of the members exported, with their ``split`` and the ``export_file``
holding them) and ``_export.json`` (``Plan.meta``: how it was made, the channels with
units and rates, the spec, the parameters). The leading underscore keeps Parquet readers
(pyarrow's dataset discovery) from taking them for data.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset_spec import package_version
from gear_vib_node.batch.export import get
from gear_vib_node.batch.export.kind import DTYPES, ExportFormat, Member, Plan, Settings
from gear_vib_node.batch.export.members import (
    Stream,
    default_channels,
    member_params,
    rate_of,
    recorded_streams,
    select,
)
from gear_vib_node.batch.export.source import (
    Source,
    column_kind,
    label_unit,
    open_source,
    typed,
)
from gear_vib_node.batch.export.splits import assign, counts, parse_holdout
from gear_vib_node.errors import UserError, shorten
from gear_vib_node.host.paths import check_output

MANIFEST = "_manifest.csv"
RECORD = "_export.json"


@dataclass(frozen=True)
class Summary:
    """What an export wrote: the folder, members per split, files of the format."""

    out: Path
    splits: dict[str, int]
    files: int


def export(dataset: str | Path, fmt: str, out: str | Path, settings: Settings,
           holdouts: Sequence[str] = (), val: float = 0.0, test: float | None = None,
           force: bool = False, skip_failed: bool = False) -> Summary:
    """Export the dataset folder ``dataset`` as ``fmt`` into the folder ``out``."""
    kind = get(fmt)
    kind.check_options(settings)
    _check_numbers(settings, val, test)
    target = _check_out(Path(out), Path(dataset), force)
    source = open_source(dataset, skip_failed)
    splits = assign(source, [parse_holdout(h, source) for h in holdouts], val, test)
    plan, first = _plan(kind, source, splits, settings)
    kind.check(plan, first)
    plan.meta.update(format=kind.name, dtype=kind.dtype(settings),
                     split_counts=counts(splits), holdout=list(holdouts), val=val,
                     test=test)
    if not holdouts and "test" not in splits.values():
        warnings.warn("one replicate seed: no test split (give --holdout KEY=V1,V2, or "
                      "more replicates)", stacklevel=2)
    work = target.parent / f".{target.name}.part-{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        cells = kind.write(plan, work)
        _write_manifest(work / MANIFEST, source, splits, cells)
        (work / RECORD).write_text(json.dumps(plan.meta, indent=1, default=str) + "\n")
        if target.exists():
            shutil.rmtree(target)
        work.rename(target)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return Summary(target, counts(splits), len({c["export_file"] for c in cells.values()}))


def _check_numbers(settings: Settings, val: float, test: float | None) -> None:
    """The options' ranges (the format's own checks come with its plan)."""
    if settings.dtype is not None and settings.dtype not in DTYPES:
        raise UserError(f"--dtype {shorten(settings.dtype)}: allowed {' or '.join(DTYPES)}")
    for flag, v in (("--window-s", settings.window_s), ("--hop-s", settings.hop_s)):
        if v is not None and not 0 < v <= 1e6:
            raise UserError(f"{flag}: {v:g} is out of range; allowed (0, 1e6] s")
    if settings.hop_s is not None and settings.window_s is None:
        raise UserError("--hop-s: needs --window-s (without it a row is a whole member)")
    if settings.rows_per_file is not None and settings.rows_per_file < 1:
        raise UserError(f"--rows-per-file: {settings.rows_per_file}; allowed 1 or more")
    if not 0 <= val < 1:
        raise UserError(f"--val: {val:g} is out of range; allowed [0, 1)")
    if test is not None and not 0 < test < 1:
        raise UserError(f"--test: {test:g} is out of range; allowed (0, 1)")


def _check_out(out: Path, dataset: Path, force: bool) -> Path:
    """``out`` as a new folder; an existing one only with ``force`` and only if it is an
    export (or empty): --force never removes a folder it did not make."""
    check_output(out, "--out", folder=True, inputs=[dataset])
    if dataset.resolve().is_relative_to(out.resolve()):
        raise UserError(f"--out {shorten(str(out))}: holds the dataset; allowed a folder "
                        "outside it")
    if out.exists():
        if not force:
            raise UserError(f"--out {shorten(str(out))}: exists; choose another name or "
                            "pass --force to replace it")
        if not (out / RECORD).is_file() and any(out.iterdir()):
            raise UserError(f"--out {shorten(str(out))}: exists and is not an export (no "
                            f"{RECORD}); --force replaces only an export's folder")
    return out


def _plan(kind: ExportFormat, source: Source, splits: dict[str, str], settings: Settings
          ) -> tuple[Plan, list[Stream]]:
    """The members with their labels and parameters; the channels from the first (and
    its streams of them)."""
    kinds = {c: column_kind([r[c] for r in source.rows]) for c in source.labels}
    columns = {c: typed([r[c] for r in source.rows], k) for c, k in kinds.items()}
    members = []
    for i, row in enumerate(source.rows):
        path = source.path_of(row)
        if not path.is_file():
            raise UserError(f"member {row['member']}: its file {path} is missing; rerun "
                            "gear-vib dataset to make it again")
        members.append(Member(row["member"], _index(row["member"], i), path,
                              splits[row["member"]], {c: columns[c][i] for c in kinds},
                              member_params(path)))
    first = recorded_streams(members[0].path, members[0].params)
    channels = (list(settings.channels) or kind.channels(list(first), members[0].id)
                or default_channels(list(first)))
    streams = select(first, channels, members[0].id)  # refuses a channel not there
    rates = {}
    for name in channels:
        found = {rate_of(name, m.params) for m in members}
        rates[name] = found.pop() if len(found) == 1 else None
    units = {name: first[name].unit for name in channels}
    label_units = {c: label_unit(c) for c in kinds}
    plan = Plan(source, members, channels, units, rates, kinds, label_units, settings)
    plan.meta = _meta(plan)
    return plan, streams


def _index(member: str, position: int) -> int:
    """A member's index in its dataset: the number of its id (m00012 -> 12)."""
    digits = member.lstrip("m")
    return int(digits) if digits.isdigit() else position


def _meta(plan: Plan) -> dict[str, Any]:
    """The self-description every format stores: channels, labels, the dataset's spec,
    the parameters all members share and the keys that vary (their per-member values
    are label columns where the manifest has them)."""
    params = [m.params for m in plan.members]
    common = {k: v for k, v in params[0].items() if all(p.get(k) == v for p in params)}
    varying = sorted({k for p in params for k in p} - set(common))
    s = plan.settings
    return {"producer": "gear_vib_node export", "version": package_version(),
            "dataset": str(plan.source.folder),
            "spec_hash": plan.source.record.get("spec_hash"), "spec": plan.source.spec,
            "channels": {n: {"unit": plan.units[n], "sample_rate_hz": plan.rates[n]}
                         for n in plan.channels},
            "labels": {c: {"unit": plan.label_units[c], "type": plan.label_kinds[c]}
                       for c in plan.label_kinds},
            "window_s": s.window_s, "hop_s": s.hop_s if s.hop_s is not None else s.window_s,
            "members": len(plan.members), "skipped": plan.source.skipped,
            "parameters": common, "varying_parameters": varying}


def _write_manifest(path: Path, source: Source, splits: dict[str, str],
                    cells: dict[str, dict[str, str]]) -> None:
    """The dataset's manifest rows of the exported members, with split and file."""
    extra = list(dict.fromkeys(k for c in cells.values() for k in c))
    columns = [*source.rows[0], "split", *extra]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for row in source.rows:
            w.writerow({**row, "split": splits[row["member"]], **cells[row["member"]]})
