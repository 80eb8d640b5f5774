"""A study's dataset and its indicators: the dataset made afresh on 2 workers (or the one
already there, reused), then ``gear-vib indicators`` over it. What the bearing
diagnostics and the probability-of-detection studies share."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset import print_progress, read_manifest, run_dataset
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.batch.features import write_features
from gear_vib_node.pages.markers import say


def make_dataset(spec: DatasetSpec, data: Path) -> tuple[dict[str, Any], list[dict[str, str]]]:
    """The dataset on 2 workers into ``data`` (made afresh: the model may have changed
    since): its wall time (s), members, size (bytes) and simulated time (s), and the
    manifest's rows (for the study's own figures of it)."""
    shutil.rmtree(data, ignore_errors=True)
    say(f"dataset: {spec.member_count} members on 2 workers into {data} ...")
    t0 = time.monotonic()
    _, failed = run_dataset(spec, data, workers=2, progress=print_progress)
    wall = round(time.monotonic() - t0, 1)
    rows = read_manifest(data / "manifest.csv")
    return {"members": len(rows), "failed": failed, "wall_s": wall,
            "bytes": sum((data / r["file"]).stat().st_size for r in rows
                         if r["status"] == "done"),
            "simulated_s": len(rows) * (spec.duration_s + spec.transient_s),
            "duration_s": spec.duration_s, "seeds": list(spec.seeds),
            "cases": [c.name for c in spec.cases]}, rows


def dataset_and_features(spec: DatasetSpec, data: Path, out: Path, reuse: bool,
                         describe) -> tuple[dict[str, Any], Path]:
    """(results so far, the features table): the dataset's figures under "dataset" (made,
    with ``describe(rows)``'s figures added, or with ``reuse`` read back from
    ``out``/results.json) and the indicators' wall time (s)."""
    if reuse:
        made = json.loads((out / "results.json").read_text())["dataset"]
    else:
        made, rows = make_dataset(spec, data)
        made.update(describe(rows))
    results: dict[str, Any] = {"dataset": made, "reused": reuse}
    say("indicators ...")
    t0 = time.monotonic()
    features = data / "features.csv"
    write_features(data, features, workers=2)
    results["indicators_wall_s"] = round(time.monotonic() - t0, 1)
    return results, features
