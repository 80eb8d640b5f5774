"""A dataset's manifest: its columns, what each means and its unit (``manifest.json``).

``manifest.csv`` has one row per member; its columns, in order:
- ``MANIFEST_COLUMNS``: the member, its file, its status, its fault label;
- the labels (``label_columns``): the member's case (with cases), every condition
  channel (by its name, ``speed_rpm``), then by dotted key each key of the cases and
  factors the condition does not carry, each key the spec's base
  sets (``mesh.stiffness_model``), the fixed keys of every fault kind the dataset may hold
  (where the fault sits and its shape: ``fault.crack_gear``, ``fault.crack_tooth``,
  ``fault.bearing_shaft``), and each seed key;
- ``TRAILING_COLUMNS``: the replicate, the durations, each channel group's rate and rows,
  the file's size and hash, the spec's hash, the version, a failure's message.

``manifest.json`` beside it gives each column's unit and description, in that order, and
the spec: a CSV has no place for units that its readers do not choke on. Pure Python:
the schema and the channel vocabulary, no model, no numba.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset_spec import DatasetSpec, package_version
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params, defaults
from gear_vib_node.contract.channels import CONDITION, CONDITION_KEYS
from gear_vib_node.model import faults

# column -> meaning; the manifest's first columns, before the labels
MANIFEST_COLUMNS: dict[str, str] = {
    "member": "the member's id (m00000 ...), its index in the spec's order",
    "file": "its file, relative to the dataset folder",
    "status": "done, or failed (see message)",
    "fault": f"the fault kinds present ({', '.join(k.name for k in faults.KINDS)}; "
             "joined by +), or healthy",
}

# the label column of a spec with cases (label_columns)
CASE_COLUMN = {"case": "the member's case, the spec's name for its set of parameters"}

TRAILING_COLUMNS: dict[str, str] = {
    "replicate": "the replicate's index",
    "seed": "the replicate's seed (set on every seed key)",
    "duration_s": "seconds of output recorded",
    "transient_s": "seconds simulated and discarded before",
    "samples": "model-rate samples written (the same as model_samples; its name before)",
    "model_rate_hz": "sample rate of the model's channels (t, the model's channels, the "
                     "tacho levels): output.sample_rate_hz",
    "model_samples": "rows of each model-rate channel the file keeps: duration_s x "
                     "model_rate_hz",
    "sensor_rate_hz": "sample rate of the sensor's channels (sensor_t and each "
                      "accelerometer's): model_rate_hz / sensor.decimation; empty without "
                      "sensors",
    "sensor_samples": "rows of each sensor channel the file keeps: duration_s x "
                      "sensor_rate_hz (0 without sensors)",
    "wall_s": "wall time of the member",
    "bytes": "size of the member's file",
    "sha256": "SHA-256 of the member's file: a rerun redoes a member whose file differs",
    "spec_hash": "hash of the spec (dataset.json)",
    "version": "gear_vib_node version",
    "message": "why a member failed (empty when done)",
}

# the units of the columns above ("": text)
COLUMN_UNITS: dict[str, str] = {
    "member": "", "file": "", "status": "", "fault": "", "case": "", "replicate": "1",
    "seed": "1",
    "duration_s": "s", "transient_s": "s", "samples": "1", "model_rate_hz": "Hz",
    "model_samples": "1", "sensor_rate_hz": "Hz", "sensor_samples": "1", "wall_s": "s",
    "bytes": "B", "sha256": "", "spec_hash": "", "version": "", "message": "",
}

# the base's scenario is a path of this machine, the same for every member; its text is
# in dataset.json and in every file
NOT_LABELS = ("scenario.file",)


def label_columns(spec: DatasetSpec) -> list[str]:
    """The manifest's label columns: ``case`` (with cases), the condition channels, then
    by dotted key each key of the cases and factors the condition does not carry, the
    base's keys (``base_keys``), the fault kinds' fixed keys (``fault_place_keys``) and
    the seed keys, each once."""
    carried = set(CONDITION_KEYS.values())
    out = [*(["case"] if spec.cases else []), *CONDITION_KEYS]
    seen = carried | set(spec.seed_keys)
    for key in (*varied_keys(spec), *base_keys(spec), *fault_place_keys(spec)):
        if key not in seen:
            out.append(key)
            seen.add(key)
    return [*out, *spec.seed_keys]


def varied_keys(spec: DatasetSpec) -> list[str]:
    """The keys the cases and factors set, in order, each once."""
    keys = [k for c in spec.cases for k in c.values] + [f.key for f in spec.factors]
    return list(dict.fromkeys(keys))


def base_keys(spec: DatasetSpec) -> list[str]:
    """The keys the spec's base sets, in the schema's order: those its ``parameters``
    name, and those its preset, files or scenario leave off their default."""
    base, default = spec.base_params(), Params(defaults())
    return [k for k in SCHEMA if k not in NOT_LABELS
            and (k in spec.parameters or base[k] != default[k])]


def fault_place_keys(spec: DatasetSpec) -> list[str]:
    """The fixed (not live) keys of every fault kind the dataset may hold: present in the
    base, or with a key among the factors or the scenario's steps. They say where the
    fault sits and its shape, which the condition channels do not carry."""
    from gear_vib_node.config.scenario import scenario_of

    base = spec.base_params()
    touched = set(varied_keys(spec))
    scenario = scenario_of(base)
    if scenario is not None:
        touched |= {k for a in scenario.actions for k in a.values}
    kinds = [k for k in faults.KINDS
             if k.present(base.values) or touched & {p.key for p in k.keys}]
    return [p.key for kind in kinds for p in kind.keys if not p.live]


def column_record(columns: Iterable[str]) -> dict[str, dict[str, str]]:
    """Each column -> its unit ("" for text, "1" for a number without one) and its
    description, from the fixed columns' tables, the condition vocabulary and the
    schema."""
    out = {}
    for name in columns:
        if name in COLUMN_UNITS:
            unit = COLUMN_UNITS[name]
            text = {**MANIFEST_COLUMNS, **CASE_COLUMN, **TRAILING_COLUMNS}[name]
        elif name in CONDITION:
            unit, text = CONDITION[name].unit, CONDITION[name].description
        else:
            p = SCHEMA[name]
            number = p.type in ("float", "int", "float_list")
            unit = ("1" if p.unit in ("", "-") else p.unit) if number else ""
            text = p.description
        out[name] = {"unit": unit, "description": text}
    return out


def write_manifest_record(path: Path, spec: DatasetSpec, columns: list[str]) -> None:
    """``manifest.json``: the columns of manifest.csv in its order, each with its unit and
    description, and the spec with its hash and the version (written whole, then moved
    into place)."""
    body: dict[str, Any] = {
        "about": "the columns of manifest.csv, in its order: unit ('' for text) and "
                 "description; then the spec that made the dataset",
        "columns": column_record(columns), "spec_hash": spec.digest,
        "version": package_version(), "members": spec.member_count, "spec": spec.raw}
    tmp = path.with_suffix(".json.part")
    tmp.write_text(json.dumps(body, indent=1, default=str) + "\n")
    tmp.replace(path)
