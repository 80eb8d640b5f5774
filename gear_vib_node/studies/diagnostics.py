"""``make diagnostics``: the dataset, indicators, trends and classifier of
docs/DIAGNOSTICS.md.

1. Makes the dataset of ``datasets/diagnostics.yaml`` on 2 workers (timed), and again on
   1 worker into a scratch folder (timed, and its files compared with the first);
2. computes the condition indicators of every member on the pinion's revolutions, with
   the angle rebuilt from the keyphasor's pulses (``features.write_features``);
3. per sensor, speed and load: the mean and spread over the seeds of each indicator
   against crack depth, and which indicators rise monotonically;
4. a nearest-centroid classifier (classifier.py) trained on seeds 0-2 and tested on
   seeds 3-4: healthy against each crack depth, and all depths at once.

Writes the figures and ``results.json`` into the output folder and the numbers into
docs/DIAGNOSTICS.md between its markers. Nothing is tuned to the test seeds: the
features, their normalisation and the classifier are fixed before it runs.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.batch.classifier import (
    accuracy,
    against_baseline,
    confusion,
    predict_held_out,
)
from gear_vib_node.batch.dataset import read_manifest, run_dataset
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.batch.features import read_features, write_features
from gear_vib_node.pages.markers import say, write_between
from gear_vib_node.plots.diagnostics import plot_confusion
from gear_vib_node.studies.figures import plot_indicator_trends

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "datasets" / "diagnostics.yaml"
TRAIN_SEEDS = (0, 1, 2)
TEST_SEEDS = (3, 4)
# the TSA-based indicators and the raw statistics that do not scale with the amplitude
FEATURES = ("crest_factor", "kurtosis", "skewness", "fm0", "fm4", "m6a", "m8a", "na4",
            "energy_ratio", "sideband_energy_ratio")
SIGNED = ("skewness",)  # may be negative: compared by difference, not by ratio
PLOTTED = ("fm4", "m6a", "na4", "energy_ratio", "sideband_energy_ratio", "fm0")
PAGE = "diagnostics"  # the markers of the generated part (pages/markers.py)


def _progress(done: int, total: int, wall: float, failed: int) -> None:
    if done % 25 == 0 or done == total:
        say(f"  {done}/{total} members, {wall:.0f} s" + (f", {failed} failed" if failed
                                                            else ""))


def make_dataset(spec: DatasetSpec, data: Path, scratch: Path) -> dict[str, Any]:
    """The dataset on 2 workers into ``data`` and on 1 worker into ``scratch``: wall
    times, sizes, and whether the two sets of files hold the same samples."""
    from gear_vib_node.recording.reader import load

    out: dict[str, Any] = {}
    for workers, folder in ((2, data), (1, scratch)):
        shutil.rmtree(folder, ignore_errors=True)
        say(f"dataset on {workers} worker(s) into {folder} ...")
        t0 = time.monotonic()
        done, failed = run_dataset(spec, folder, workers=workers, progress=_progress)
        out[f"wall_s_{workers}_workers"] = round(time.monotonic() - t0, 1)
        out[f"failed_{workers}_workers"] = failed
    rows = read_manifest(data / "manifest.csv")
    same = True
    for r in rows:
        a = load(data / r["file"]).topics["/sensor"]
        b = load(scratch / r["file"]).topics["/sensor"]
        same &= all(np.array_equal(a[k], b[k]) for k in a)
    shutil.rmtree(scratch, ignore_errors=True)
    files = [data / r["file"] for r in rows]
    out.update({"members": len(rows), "bytes": sum(f.stat().st_size for f in files),
                "simulated_s": len(rows) * (spec.duration_s + spec.transient_s),
                "recorded_s": len(rows) * spec.duration_s,
                "identical_on_1_and_2_workers": bool(same)})
    return out


def _groups(rows: list[dict[str, str]]) -> tuple[list[float], list[tuple[float, float]],
                                                 list[str]]:
    depths = sorted({float(r["crack_depth_mm"]) for r in rows})
    points = sorted({(float(r["speed_rpm"]), float(r["pinion_torque"])) for r in rows})
    signals = sorted({r["signal"] for r in rows})
    return depths, points, signals


def trends(rows: list[dict[str, str]]) -> dict[str, Any]:
    """Per signal and operating point: each indicator's mean and spread over the seeds at
    each depth, and the indicators whose mean rises strictly with depth."""
    from gear_vib_node.dsp.indicators import INDICATORS

    depths, points, signals = _groups(rows)
    out: dict[str, Any] = {}
    for sig in signals:
        out[sig] = {}
        for speed, load in points:
            point = f"{speed:g} rpm, {load:g} N*m"
            tr: dict[str, Any] = {"depth_mm": depths}
            rising = []
            for name in INDICATORS:
                if name == "revolutions":
                    continue
                per = [[float(r[name]) for r in rows if r["signal"] == sig
                        and float(r["speed_rpm"]) == speed
                        and float(r["pinion_torque"]) == load
                        and float(r["crack_depth_mm"]) == d] for d in depths]
                means = [float(np.mean(v)) for v in per]
                tr[name] = (means, [float(np.std(v)) for v in per])
                if all(b > a for a, b in zip(means, means[1:], strict=False)):
                    rising.append(name)
            tr["rising"] = rising
            out[sig][point] = tr
    return out


def member_table(rows: list[dict[str, str]]) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """One row per member: FEATURES of every signal side by side; and each member's
    labels (depth, speed, load, seed)."""
    signals = sorted({r["signal"] for r in rows})
    by_member: dict[str, dict[str, dict[str, str]]] = {}
    for r in rows:
        by_member.setdefault(r["member"], {})[r["signal"]] = r
    x, labels = [], []
    for member in sorted(by_member):
        per = by_member[member]
        x.append([float(per[s][f]) for s in signals for f in FEATURES])
        first = per[signals[0]]
        labels.append({"member": member, "depth": float(first["crack_depth_mm"]),
                       "point": (float(first["speed_rpm"]), float(first["pinion_torque"])),
                       "seed": int(first["seed"])})
    return np.array(x), labels


def baseline_normalised(x: np.ndarray, labels: list[dict[str, Any]],
                        train_seeds: tuple[int, ...] = TRAIN_SEEDS) -> np.ndarray:
    """Each feature against the healthy members of ``train_seeds`` at the same speed and
    load (a monitoring baseline per operating point): the log of the ratio to their
    median, or for a signed feature the difference. Only training rows set the baseline."""
    signed = np.array([f in SIGNED for _ in range(x.shape[1] // len(FEATURES))
                       for f in FEATURES])
    healthy = np.array([lab["depth"] == 0.0 and lab["seed"] in train_seeds
                        for lab in labels])
    return against_baseline(x, [lab["point"] for lab in labels], healthy, signed)


def _predict(z: np.ndarray, depth: np.ndarray, points: list, train: np.ndarray,
             test: np.ndarray, per_point: bool) -> np.ndarray:
    """Nearest-centroid predictions of the ``test`` rows, fitted on the ``train`` rows:
    one classifier for every operating point together, or one per point."""
    return predict_held_out(z, depth, points if per_point else [None] * depth.size,
                            train, test)


def _scores(x: np.ndarray, labels: list[dict[str, Any]], rows: np.ndarray,
            per_point: bool) -> dict[str, Any]:
    """Held-out accuracy and confusion (train TRAIN_SEEDS, test TEST_SEEDS) of the
    ``rows`` chosen, and the leave-one-seed-out accuracy within the training seeds (each
    fold with its own baseline): what a choice between variants may look at."""
    depth = np.array([lab["depth"] for lab in labels])
    seed = np.array([lab["seed"] for lab in labels])
    points = [lab["point"] for lab in labels]
    train, test = np.isin(seed, TRAIN_SEEDS) & rows, np.isin(seed, TEST_SEEDS) & rows
    z = baseline_normalised(x, labels)
    pred = _predict(z, depth, points, train, test, per_point)
    classes = sorted(set(depth[rows].tolist()))
    folds = []
    for s in TRAIN_SEEDS:
        kept = tuple(t for t in TRAIN_SEEDS if t != s)
        zf = baseline_normalised(x, labels, kept)
        fit, held = np.isin(seed, kept) & rows, (seed == s) & rows
        folds.append(accuracy(depth[held], _predict(zf, depth, points, fit, held, per_point)))
    return {"accuracy": accuracy(depth[test], pred), "test_rows": int(test.sum()),
            "classes": classes, "confusion": confusion(depth[test], pred, classes).tolist(),
            "cv_accuracy": float(np.mean(folds))}


def classify(x: np.ndarray, labels: list[dict[str, Any]]) -> dict[str, Any]:
    """Both variants (pooled, per operating point): healthy against each depth, and
    every depth at once."""
    depth = np.array([lab["depth"] for lab in labels])
    out: dict[str, Any] = {}
    for name, per_point in (("pooled", False), ("per_point", True)):
        res: dict[str, Any] = {"binary": {}}
        for d in sorted(set(depth.tolist()) - {0.0}):
            res["binary"][f"{d:g}"] = _scores(x, labels, (depth == 0.0) | (depth == d),
                                              per_point)
        res["all"] = _scores(x, labels, np.ones(depth.size, bool), per_point)
        out[name] = res
    return out


def table(results: dict[str, Any]) -> str:
    """The markdown of DIAGNOSTICS.md's numbers."""
    ds = results["dataset"]
    same = "yes" if ds["identical_on_1_and_2_workers"] else "NO"
    lines = [
        "| dataset | |", "|---|---|",
        f"| members | {ds['members']} (5 depths x 3 speeds x 2 loads x 5 seeds) |",
        f"| simulated | {ds['simulated_s']:g} s ({ds['recorded_s']:g} s recorded) |",
        f"| files | {ds['bytes'] / 1e6:.0f} MB of zstd MCAP (sensor and tacho pulses) |",
        f"| wall time, 2 workers | {ds['wall_s_2_workers']:.0f} s |",
        f"| wall time, 1 worker | {ds['wall_s_1_workers']:.0f} s "
        f"({ds['wall_s_1_workers'] / ds['wall_s_2_workers']:.2f}x the 2 workers' time) |",
        f"| same samples on 1 and 2 workers | {same} |", ""]
    lines += ["Indicators whose mean over the 5 seeds rises strictly with crack depth (0 to "
              "2 mm):", "", "| sensor | speed, load | indicators rising monotonically |",
              "|---|---|---|"]
    for sig, points in results["trends"].items():
        for point, tr in points.items():
            lines.append(f"| {sig.removeprefix('sensor_')} | {point} | "
                         f"{', '.join(tr['rising']) or '**none**'} |")
    lines += ["", "Nearest centroid, trained on seeds 0-2, tested on seeds 3-4; *pooled*: one "
              "classifier for every speed and load, *per point*: one per speed and load. CV: "
              "leave-one-seed-out within seeds 0-2.", "",
              "| task | test rows | pooled | CV | per point | CV |", "|---|---|---|---|---|---|"]
    pooled, per = results["classifier"]["pooled"], results["classifier"]["per_point"]
    tasks = [(f"healthy vs {d} mm", pooled["binary"][d], per["binary"][d])
             for d in pooled["binary"]] + [("all 5 classes", pooled["all"], per["all"])]
    for task, a, b in tasks:
        lines.append(f"| {task} | {a['test_rows']} | {100 * a['accuracy']:.1f} % | "
                     f"{100 * a['cv_accuracy']:.1f} % | {100 * b['accuracy']:.1f} % | "
                     f"{100 * b['cv_accuracy']:.1f} % |")
    for name, res in (("pooled", pooled), ("per point", per)):
        c = res["all"]
        classes = [f"{d:g} mm" for d in c["classes"]]
        lines += ["", f"Confusion matrix of all 5 classes, {name} (rows: true depth, columns: "
                  "predicted; seeds 3-4):", "",
                  "| true \\ predicted | " + " | ".join(classes) + " |",
                  "|---|" + "---|" * len(classes)]
        for label, row in zip(classes, c["confusion"], strict=True):
            lines.append(f"| {label} | " + " | ".join(str(v) for v in row) + " |")
    lines += ["", "Smallest crack separated from healthy with at least 95 % accuracy on the "
              f"held-out seeds: pooled **{results['smallest_separated_mm']['pooled']}**, per "
              f"point **{results['smallest_separated_mm']['per_point']}**."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.diagnostics",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="out/diagnostics", help="the dataset folder")
    ap.add_argument("--out", default="docs/figures/diagnostics",
                    help="figures and results.json")
    ap.add_argument("--doc", default="docs/DIAGNOSTICS.md", help="the page to fill")
    ap.add_argument("--reuse", action="store_true",
                    help="analyse the dataset already in --data (its timings from the "
                         "results.json there), instead of making it again")
    args = ap.parse_args(argv)
    data, out = Path(args.data), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spec = DatasetSpec.read(SPEC)
    if args.reuse:
        made = json.loads((out / "results.json").read_text())["dataset"]
    else:
        made = make_dataset(spec, data, data.with_name(data.name + "_1w"))
    results: dict[str, Any] = {"dataset": made}
    say("indicators ...")
    features = data / "features.csv"
    write_features(data, features)
    rows = read_features(features)
    results["trends"] = trends(rows)
    x, labels = member_table(rows)
    results["classifier"] = classify(x, labels)
    results["smallest_separated_mm"] = {}
    for name, res in results["classifier"].items():
        passed = [d for d, b in res["binary"].items() if b["accuracy"] >= 0.95]
        results["smallest_separated_mm"][name] = (f"{min(passed, key=float)} mm" if passed
                                                  else "none")
    for sig, points in results["trends"].items():
        plot_indicator_trends(points, PLOTTED, out / f"trends_{sig}.png",
                                    f"Indicators of {sig} against pinion crack depth "
                                    "(mean and spread over 5 seeds)")
    for name, res in results["classifier"].items():
        c = res["all"]
        plot_confusion(np.array(c["confusion"]), [f"{d:g} mm" for d in c["classes"]],
                             out / f"confusion_{name}.png", f"Nearest centroid ({name}), "
                             f"seeds 3-4 held out: {100 * c['accuracy']:.1f} %")
    (out / "results.json").write_text(json.dumps(results, indent=1))
    write_between(Path(args.doc), PAGE, table(results))
    say(f"wrote {out}/ and the tables of {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
