"""The dataset folder an export reads: its record (dataset.json), its manifest's rows of
the members that are done, and their labels typed.

The manifest is read through ``batch.dataset.read_manifest`` and only by column name, so
columns added to it later are carried along, not refused: every column but the
bookkeeping ones (``BOOKKEEPING``) is a label of the export. Rows whose status is neither
done nor failed (a units row, say) are not members and are passed over.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset import read_manifest
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.contract.channels import CONDITION, CONDITION_KEYS
from gear_vib_node.errors import UserError, shorten

# manifest columns that say how a member was made, not what it is: never labels
BOOKKEEPING = ("file", "status", "samples", "wall_s", "bytes", "sha256", "spec_hash",
               "version", "message")
FIXED_UNITS = {"replicate": "1", "seed": "1", "duration_s": "s", "transient_s": "s"}


@dataclass
class Source:
    """A dataset folder, read: ``record`` (dataset.json), ``rows`` (the manifest's rows of
    the members exported, in member order), ``labels`` (the label columns, in the
    manifest's order) and ``skipped`` (members not exported: failed or never made)."""

    folder: Path
    record: dict[str, Any]
    rows: list[dict[str, str]]
    labels: list[str]
    skipped: list[str] = field(default_factory=list)

    @property
    def spec(self) -> dict[str, Any]:
        """The spec as read by gear-vib dataset."""
        return self.record.get("spec") or {}

    def path_of(self, row: dict[str, str]) -> Path:
        """The member file of a manifest row."""
        return self.folder / row["file"]

    def factors(self) -> dict[str, str]:
        """Each factor's manifest column -> its parameter key: a key the condition
        carries is named as its condition channel (``speed_rpm``), any other by itself."""
        carried = {key: name for name, key in CONDITION_KEYS.items()}
        return {carried.get(k, k): k for k in (self.spec.get("factors") or {})}


def open_source(folder: str | Path, skip_failed: bool = False) -> Source:
    """Read a dataset folder; a member failed or never made is refused with one line,
    or, with ``skip_failed``, left out with a warning."""
    folder = Path(folder)
    record_path, manifest = folder / "dataset.json", folder / "manifest.csv"
    if not folder.is_dir():
        raise UserError(f"{shorten(str(folder))}: no such folder; allowed a dataset folder "
                        "of gear-vib dataset")
    if not record_path.is_file() or not manifest.is_file():
        missing = "dataset.json" if not record_path.is_file() else "manifest.csv"
        raise UserError(f"{folder}: has no {missing}; allowed a dataset folder of gear-vib "
                        "dataset")
    try:
        record = json.loads(record_path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{record_path}: unreadable ({exc})") from exc
    rows = [r for r in read_manifest(manifest) if r.get("status") in ("done", "failed")]
    if not rows or "member" not in rows[0] or "file" not in rows[0]:
        raise UserError(f"{manifest}: lists no member; allowed the manifest of gear-vib "
                        "dataset")
    done = sorted((r for r in rows if r["status"] == "done"), key=lambda r: r["member"])
    skipped = _not_done(rows, int(record.get("members") or len(rows)))
    if skipped and not skip_failed:
        raise UserError(f"{folder}: {len(skipped)} of {len(rows) + _never(rows, record)} "
                        f"members are not done ({_listed(skipped)}); rerun gear-vib dataset "
                        "to make them, or pass --skip-failed to export the others")
    if skipped:
        warnings.warn(f"{folder}: leaving out {len(skipped)} members not done "
                      f"({_listed(skipped)})", stacklevel=2)
    if not done:
        raise UserError(f"{folder}: no member is done; nothing to export")
    labels = [c for c in done[0] if c != "member" and c not in BOOKKEEPING]
    return Source(folder, record, done, labels, skipped)


def _never(rows: list[dict[str, str]], record: dict[str, Any]) -> int:
    """How many of the spec's members have no row (never made: an interrupted run)."""
    return max(0, int(record.get("members") or len(rows)) - len(rows))


def _not_done(rows: list[dict[str, str]], members: int) -> list[str]:
    """The ids of failed members, then a count of those that have no row."""
    failed = [r["member"] for r in rows if r["status"] != "done"]
    never = members - len(rows)
    return failed + ([f"{never} without a row"] if never > 0 else [])


def _listed(ids: list[str], limit: int = 5) -> str:
    """The first ``limit`` ids, and how many more."""
    return ", ".join(ids[:limit]) + (f" and {len(ids) - limit} more" if len(ids) > limit
                                     else "")


# ---- typed labels ----------------------------------------------------------------------
def column_kind(values: list[str]) -> str:
    """The narrowest type every text of a column parses as: bool, int, float, else str
    (so ``800.0`` is a float, ``False`` a bool and ``healthy`` a string)."""
    if values and all(v in ("True", "False") for v in values):
        return "bool"
    for kind, parse in (("int", int), ("float", float)):
        try:
            for v in values:
                parse(v)
        except ValueError:
            continue
        return kind
    return "str"


def typed(values: list[str], kind: str) -> list[Any]:
    """The texts of a column as values of ``kind`` (see column_kind)."""
    if kind == "bool":
        return [v == "True" for v in values]
    return [{"int": int, "float": float}.get(kind, str)(v) for v in values]


def label_unit(column: str) -> str | None:
    """The unit of a label column: a condition channel's, a parameter key's (``-`` is
    1), the replicate's; None for a text label (``fault``) or a column not known here."""
    if column in CONDITION:
        return CONDITION[column].unit
    if column in SCHEMA:
        unit = SCHEMA[column].unit
        return "1" if unit in ("-", "") else unit
    return FIXED_UNITS.get(column)


def same_value(text: str, wanted: str) -> bool:
    """Whether a manifest cell is the value a user typed: numbers by value (``800`` is
    ``800.0``, and 800.0000000000001 too), anything else by text (bools in any case)."""
    try:
        return math.isclose(float(text), float(wanted), rel_tol=1e-9, abs_tol=0.0)
    except ValueError:
        return text.lower() == wanted.lower()
