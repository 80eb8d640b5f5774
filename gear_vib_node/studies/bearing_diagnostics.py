"""``make bearing-diagnostics``: the bearing and shaft classes of docs/DIAGNOSTICS.md.

1. Makes the dataset of ``datasets/bearing_diagnostics.yaml`` on 2 workers (timed): a
   healthy gearbox, outer-race, inner-race and ball defects of the pinion's bearing at
   CWRU's three widths, an unbalanced pinion, a misaligned one, at three speeds and six seeds;
2. computes the indicators of the pinion bearing's accelerometer (``write_features``):
   the envelope lines of the pinion's bearing and the raw signal's statistics;
3. per speed, each indicator's mean and spread per class (over the seeds and the
   widths), each class's distance from the healthy class in pooled standard deviations,
   and Fisher's ratio over all classes;
4. a nearest-centroid classifier (batch/classifier.py) on those indicators, each taken
   against the healthy training members at the same speed, trained on seeds 0-2 and
   tested on seeds 3-5: one classifier per speed, and one for all speeds.

A member's class is its fault kind (the manifest's ``fault`` column: ``healthy``,
``bearing_outer``, ``bearing_inner``, ``bearing_ball``, ``unbalance``), so a class more is
a case more in the spec; CLASSES only orders them. Writes the figures and ``results.json``
into the output folder and the numbers into docs/DIAGNOSTICS.md between its markers.
Nothing is tuned to the test seeds: the features, their normalisation and the classifier
are fixed before it runs.
"""

from __future__ import annotations

import argparse
import json
import math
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
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.batch.features import read_features
from gear_vib_node.pages.markers import say, write_between
from gear_vib_node.plots.diagnostics import plot_confusion
from gear_vib_node.studies.figures import plot_separation
from gear_vib_node.studies.study_data import dataset_and_features

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "datasets" / "bearing_diagnostics.yaml"
TRAIN_SEEDS = (0, 1, 2)
TEST_SEEDS = (3, 4, 5)
HEALTHY = "healthy"
# the confusion matrices' order; a class the dataset has and this list has not (a new
# fault kind in the spec) comes after these, by name
CLASSES = (HEALTHY, "bearing_outer", "bearing_inner", "bearing_ball", "unbalance",
           "misalignment")
SIGNAL = "sensor_pinion_bearing_y"
ENVELOPE = ("spectral_kurtosis", "bpfo_1x_db", "bpfo_2x_db", "bpfo_3x_db", "bpfi_1x_db",
            "bpfi_2x_db", "bpfi_3x_db", "bpfi_lsb_db", "bpfi_usb_db", "bsf2_1x_db",
            "bsf2_2x_db", "bsf2_3x_db", "bsf2_lsb_db", "bsf2_usb_db")
# the raw signal's statistics and the shaft's 1x and 2x order levels in the synchronous
# average, for what is no impulse (an unbalance, a misalignment); positive, compared by
# the log of the ratio
TIME = ("rms", "kurtosis", "crest_factor", "order_1x", "order_2x")
FEATURES = ENVELOPE + TIME
PAGE = "bearing-diagnostics"  # the markers of the generated part (pages/markers.py)


def describe(rows: list[dict[str, str]], spec: DatasetSpec) -> dict[str, Any]:
    """The dataset's figures of this study: recorded time (s) and speeds (rpm)."""
    return {"recorded_s": len(rows) * spec.duration_s,
            "speeds_rpm": sorted({float(r["speed_rpm"]) for r in rows})}


def member_table(rows: list[dict[str, str]]) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """One row per member: FEATURES of SIGNAL; and each member's labels (class, case,
    speed, seed)."""
    mine = sorted((r for r in rows if r["signal"] == SIGNAL), key=lambda r: r["member"])
    if not mine:
        raise ValueError(f"no rows of {SIGNAL} in the features table")
    x = np.array([[float(r[f]) for f in FEATURES] for r in mine])
    labels = [{"member": r["member"], "class": r["fault"], "case": r["case"],
               "speed": float(r["speed_rpm"]), "seed": int(r["seed"])} for r in mine]
    return x, labels


def classes_of(labels: list[dict[str, Any]]) -> list[str]:
    """The classes present, in CLASSES' order, then any others by name."""
    found = {lab["class"] for lab in labels}
    return [c for c in CLASSES if c in found] + sorted(found - set(CLASSES))


def cohen_d(a: np.ndarray, b: np.ndarray) -> float:
    """(mean a - mean b) over the pooled standard deviation of a and b (each with n - 1);
    +-inf when both are constant and differ, 0 when they are equal."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    dof = a.size + b.size - 2
    var = ((a.size - 1) * a.var(ddof=1 if a.size > 1 else 0)
           + (b.size - 1) * b.var(ddof=1 if b.size > 1 else 0)) / max(dof, 1)
    diff = float(a.mean() - b.mean())
    if var > 0.0:
        return diff / math.sqrt(var)
    return 0.0 if diff == 0.0 else math.copysign(math.inf, diff)


def fisher_ratio(values: np.ndarray, groups: list) -> float:
    """Between-class over within-class scatter of one feature: sum_k n_k (m_k - m)^2 /
    sum_k sum_i (x_ki - m_k)^2 (inf when the classes are constant and differ)."""
    v = np.asarray(values, float)
    keys = np.array(groups)
    between = within = 0.0
    for g in dict.fromkeys(groups):
        x = v[keys == g]
        between += x.size * (x.mean() - v.mean()) ** 2
        within += float(((x - x.mean()) ** 2).sum())
    if within > 0.0:
        return float(between / within)
    return 0.0 if between == 0.0 else math.inf


def separation(x: np.ndarray, labels: list[dict[str, Any]]) -> dict[str, Any]:
    """Per speed and feature: each class's mean, spread (standard deviation) and members
    over the seeds and widths, its distance d from the healthy class (cohen_d), and the
    feature's Fisher ratio over every class. Every seed counts: this describes the data,
    the classifier is not fitted to it."""
    classes = classes_of(labels)
    out: dict[str, Any] = {}
    for speed in sorted({lab["speed"] for lab in labels}):
        rows = [i for i, lab in enumerate(labels) if lab["speed"] == speed]
        of = {c: [i for i in rows if labels[i]["class"] == c] for c in classes}
        per: dict[str, Any] = {}
        for k, name in enumerate(FEATURES):
            entry: dict[str, Any] = {"classes": {}}
            for c in classes:
                v = x[of[c], k]
                entry["classes"][c] = {
                    "mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                    "n": int(v.size),
                    "d": None if c == HEALTHY else cohen_d(v, x[of[HEALTHY], k])}
            entry["fisher"] = fisher_ratio(x[rows, k], [labels[i]["class"] for i in rows])
            per[name] = entry
        out[f"{speed:g}"] = per
    return out


def strongest(sep: dict[str, Any], features: tuple[str, ...] = ENVELOPE
              ) -> dict[str, dict[str, Any]]:
    """Per speed and class (not healthy): the feature of ``features`` farthest from the
    healthy class (largest |d|), and its d."""
    out: dict[str, dict[str, Any]] = {}
    for speed, per in sep.items():
        out[speed] = {}
        for c in per[features[0]]["classes"]:
            if c == HEALTHY:
                continue
            name = max(features, key=lambda f: abs(per[f]["classes"][c]["d"]))
            out[speed][c] = {"feature": name, "d": per[name]["classes"][c]["d"]}
    return out


def normalised(x: np.ndarray, labels: list[dict[str, Any]],
               train_seeds: tuple[int, ...] = TRAIN_SEEDS) -> np.ndarray:
    """Each feature against the healthy members of ``train_seeds`` at the same speed (a
    monitoring baseline per speed): the dB lines and the spectral kurtosis by their
    difference from the baseline's median, the raw statistics by the log of the ratio."""
    signed = np.array([f not in TIME for f in FEATURES])
    healthy = np.array([lab["class"] == HEALTHY and lab["seed"] in train_seeds
                        for lab in labels])
    return against_baseline(x, [lab["speed"] for lab in labels], healthy, signed)


def _scores(y: np.ndarray, pred: np.ndarray, classes: list[str]) -> dict[str, Any]:
    return {"accuracy": accuracy(y, pred), "test_rows": int(y.size),
            "confusion": confusion(y, pred, classes).tolist()}


def classify(x: np.ndarray, labels: list[dict[str, Any]]) -> dict[str, Any]:
    """Trained on TRAIN_SEEDS, tested on TEST_SEEDS: one classifier per speed (its
    confusion at each speed, and their sum over the speeds), and one for all speeds
    together (*pooled*); and the per-speed classifiers' accuracy on each case."""
    classes = classes_of(labels)
    y = np.array([lab["class"] for lab in labels], dtype=object)
    seed = np.array([lab["seed"] for lab in labels])
    speed = np.array([lab["speed"] for lab in labels])
    case = np.array([lab["case"] for lab in labels], dtype=object)
    train, test = np.isin(seed, TRAIN_SEEDS), np.isin(seed, TEST_SEEDS)
    z = normalised(x, labels)
    per = predict_held_out(z, y, list(speed), train, test)
    pooled = predict_held_out(z, y, [None] * y.size, train, test)
    yt, st, ct = y[test], speed[test], case[test]
    out: dict[str, Any] = {"classes": classes, "features": list(FEATURES),
                           "train_seeds": list(TRAIN_SEEDS), "test_seeds": list(TEST_SEEDS),
                           "per_speed": {}, "pooled": {}}
    for s in sorted(set(speed.tolist())):
        at = st == s
        out["per_speed"][f"{s:g}"] = _scores(yt[at], per[at], classes)
        out["pooled"][f"{s:g}"] = _scores(yt[at], pooled[at], classes)
    out["per_speed"]["all"] = _scores(yt, per, classes)
    out["pooled"]["all"] = _scores(yt, pooled, classes)
    out["per_case"] = {
        str(c): {f"{s:g}": accuracy(yt[(ct == c) & (st == s)], per[(ct == c) & (st == s)])
                 for s in sorted(set(speed.tolist()))}
        for c in dict.fromkeys(case.tolist())}
    return out


def _num(v: float | str) -> str:
    """A number for the page: three digits; an infinite one is text already (``_json``)."""
    if isinstance(v, str) or not math.isfinite(v):
        return str(v)
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"


def _confusion_table(c: dict[str, Any], classes: list[str]) -> list[str]:
    lines = ["| true \\ predicted | " + " | ".join(classes) + " |",
             "|---|" + "---|" * len(classes)]
    for label, row in zip(classes, c["confusion"], strict=True):
        lines.append(f"| {label} | " + " | ".join(str(v) for v in row) + " |")
    return lines


def table(results: dict[str, Any]) -> str:
    """The markdown of the bearing section's numbers."""
    ds, clf, sep = results["dataset"], results["classifier"], results["separation"]
    classes = clf["classes"]
    speeds = [s for s in clf["per_speed"] if s != "all"]
    n_seeds = len(ds["seeds"])
    lines = [
        "| dataset | |", "|---|---|",
        f"| members | {ds['members']} ({len(ds['cases'])} cases x {len(speeds)} speeds x "
        f"{n_seeds} seeds), {ds['failed']} failed |",
        f"| simulated | {ds['simulated_s']:g} s ({ds['recorded_s']:g} s recorded) |",
        f"| files | {ds['bytes'] / 1e6:.0f} MB of zstd MCAP (sensor and tacho pulses) |",
        f"| wall time, 2 workers | {ds['wall_s']:.0f} s (dataset), "
        f"{results['indicators_wall_s']:.0f} s (indicators) |",
        f"| {'analysis, the dataset reused' if results['reused'] else 'study, end to end'} "
        f"| {results['wall_s']:.0f} s |", ""]
    lines += ["Strongest envelope indicator of each class (largest |d|, d: the gap between "
              "the class's mean and the healthy class's, in pooled standard deviations; "
              f"all {n_seeds} seeds and, for a defect, its three widths):", "",
              "| class | " + " | ".join(f"{s} rpm" for s in speeds) + " |",
              "|---|" + "---|" * len(speeds)]
    best = results["strongest"]
    for c in classes[1:]:
        lines.append(f"| {c} | " + " | ".join(
            f"{best[s][c]['feature']} ({_num(best[s][c]['d'])})" for s in speeds) + " |")
    for s in speeds:
        lines += ["", f"At {s} rpm, each indicator's mean +- standard deviation per class, "
                  "d in brackets; Fisher's ratio over all classes:", "",
                  "| indicator | " + " | ".join(classes) + " | Fisher |",
                  "|---|" + "---|" * (len(classes) + 1)]
        for name, entry in sep[s].items():
            cells = []
            for c in classes:
                e = entry["classes"][c]
                d = "" if e["d"] is None else f" ({_num(e['d'])})"
                cells.append(f"{_num(e['mean'])} +- {_num(e['sd'])}{d}")
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {_num(entry['fisher'])} |")
    train, test = clf["train_seeds"], clf["test_seeds"]
    lines += ["", f"Nearest centroid on {len(clf['features'])} indicators, trained on seeds "
              f"{train[0]}-{train[-1]}, tested on seeds {test[0]}-{test[-1]}; *per speed*: "
              "one classifier per speed, *pooled*: one for all speeds:", "",
              "| speed | test rows | per speed | pooled |", "|---|---|---|---|"]
    for s in [*speeds, "all"]:
        a, b = clf["per_speed"][s], clf["pooled"][s]
        name = "all speeds" if s == "all" else f"{s} rpm"
        lines.append(f"| {name} | {a['test_rows']} | {100 * a['accuracy']:.1f} % | "
                     f"{100 * b['accuracy']:.1f} % |")
    for s in [*speeds, "all"]:
        name = "summed over the speeds" if s == "all" else f"at {s} rpm"
        lines += ["", f"Confusion matrix, one classifier per speed, {name} (rows: true "
                  f"class, columns: predicted; seeds {test[0]}-{test[-1]}):", ""]
        lines += _confusion_table(clf["per_speed"][s], classes)
    lines += ["", "Confusion matrix, one classifier for all speeds (pooled):", ""]
    lines += _confusion_table(clf["pooled"]["all"], classes)
    lines += ["", "Held-out accuracy of each case, per speed:", "",
              "| case | " + " | ".join(f"{s} rpm" for s in speeds) + " |",
              "|---|" + "---|" * len(speeds)]
    for case, acc in clf["per_case"].items():
        lines.append(f"| {case} | " + " | ".join(f"{100 * acc[s]:.0f} %" for s in speeds)
                     + " |")
    return "\n".join(lines)


def _json(obj: Any) -> Any:
    """``obj`` with every infinite float as the text "inf" or "-inf" (JSON has no
    infinity; a d of two constant classes that differ is one)."""
    if isinstance(obj, dict):
        return {k: _json(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.bearing_diagnostics",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="out/bearing_diagnostics", help="the dataset folder")
    ap.add_argument("--out", default="docs/figures/bearing_diagnostics",
                    help="figures and results.json")
    ap.add_argument("--doc", default="docs/DIAGNOSTICS.md", help="the page to fill")
    ap.add_argument("--reuse", action="store_true",
                    help="analyse the dataset already in --data (its timing from the "
                         "results.json there), instead of making it again")
    args = ap.parse_args(argv)
    start = time.monotonic()
    data, out = Path(args.data), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spec = DatasetSpec.read(SPEC)
    if sorted(spec.seeds) != sorted(TRAIN_SEEDS + TEST_SEEDS):
        raise SystemExit(f"{SPEC}: seeds {list(spec.seeds)}; the study trains on "
                         f"{list(TRAIN_SEEDS)} and tests on {list(TEST_SEEDS)}")
    results, features = dataset_and_features(spec, data, out, args.reuse,
                                             lambda rows: describe(rows, spec))
    x, labels = member_table(read_features(features))
    results["separation"] = separation(x, labels)
    results["strongest"] = strongest(results["separation"])
    results["classifier"] = clf = classify(x, labels)
    plot_separation(results["separation"], ENVELOPE + TIME, clf["classes"][1:],
                    out / "separation.png", "Distance from the healthy class, |d| (pooled "
                    "standard deviations), pinion bearing's accelerometer")
    matrices = [(f"{s}rpm", f"{s} rpm", clf["per_speed"][s]) for s in clf["per_speed"]
                if s != "all"]
    matrices += [("all", "one per speed, all speeds", clf["per_speed"]["all"]),
                 ("pooled", "one for all speeds", clf["pooled"]["all"])]
    for name, what, c in matrices:
        plot_confusion(np.array(c["confusion"]), clf["classes"], out / f"confusion_{name}.png",
                       f"Nearest centroid, {what}, seeds {TEST_SEEDS[0]}-{TEST_SEEDS[-1]} "
                       f"held out: {100 * c['accuracy']:.1f} %")
    results["wall_s"] = round(time.monotonic() - start, 1)
    results = _json(results)
    (out / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False))
    write_between(Path(args.doc), PAGE, table(results))
    say(f"wrote {out}/ and the tables of {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
