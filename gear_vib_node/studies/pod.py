"""``make pod``: the probability of detection of a root crack, per indicator and crack
model, in docs/DIAGNOSTICS.md (MIL-HDBK-1823A hit/miss analysis).

1. Makes the dataset of ``datasets/pod.yaml`` on 2 workers (timed): healthy pinions and
   a root crack at six depths (0.25-3 mm) for each of the three crack models, at two
   speeds, two loads and 12 seeds, through the noisy sensor chain;
2. computes the indicators of the pinion bearing's accelerometer on the pinion's
   revolutions, the angle from the keyphasor (``features.write_features``);
3. per indicator (FM4, NA4, the TSA residual's kurtosis, SER): each value over the
   median of the healthy members at its speed and load (a monitoring baseline per
   operating point), the threshold at the 95th percentile of all 48 healthy members so
   taken (5 % false alarms), a hit a cracked member above it; per crack model, the
   logistic fit of hit/miss against ln depth with a50, a90 and a90/95
   (batch/pod_table.py, analysis/pod.py): what ``gear-vib pod`` prints for COMMAND.

Writes the figure and ``results.json`` into the output folder and the table into
docs/DIAGNOSTICS.md between its markers. Nothing is tuned to the result: the indicators,
the baseline, the false-alarm rate and the depths are fixed before it runs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.batch.features import read_features
from gear_vib_node.batch.pod_table import (
    compact,
    hit_counts,
    pod_of,
    select_signal,
    table_lines,
)
from gear_vib_node.pages.markers import say, write_between
from gear_vib_node.studies.study_data import dataset_and_features

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "datasets" / "pod.yaml"
SIGNAL = "sensor_pinion_bearing_y"
SIZE = "crack_depth_mm"
BY = "fault.crack_model"
BASELINE = ("speed_rpm", "pinion_torque")
INDICATORS = ("fm4", "na4", "residual_kurtosis", "sideband_energy_ratio")
FALSE_ALARM = 0.05
PAGE = "pod"  # the markers of the generated part (pages/markers.py)
COMMAND = (f"gear-vib pod out/pod/features.csv --size {SIZE} --indicators "
           f"{','.join(INDICATORS)} --by {BY} --baseline {','.join(BASELINE)} "
           "--plot pod.png --out pod.json")


def describe(rows: list[dict[str, str]]) -> dict[str, Any]:
    """The dataset's figures of this study: its operating points (rpm, N*m)."""
    return {"points": sorted({(float(r["speed_rpm"]), float(r["pinion_torque"]))
                              for r in rows})}


def table(results: dict[str, Any]) -> str:
    """The markdown of the POD section's numbers."""
    ds, pod = results["dataset"], results["pod"]
    points = ", ".join(f"{s:g} rpm {t:g} N*m" for s, t in ds["points"])
    cracked = [c.rsplit("_", 1) for c in ds["cases"] if c != "healthy"]  # model_depth
    depths = sorted({float(d) for _, d in cracked})
    models = list(dict.fromkeys(m for m, _ in cracked))
    lines = [
        "| dataset | |", "|---|---|",
        f"| members | {ds['members']} ({len(ds['cases'])} cases: healthy and "
        f"{len(models)} models x {len(depths)} depths; x {len(ds['points'])} operating points x "
        f"{len(ds['seeds'])} seeds), {ds['failed']} failed |",
        f"| depths | {', '.join(f'{d:g}' for d in depths)} mm |",
        f"| operating points | {points} |",
        f"| simulated | {ds['simulated_s']:g} s, {ds['bytes'] / 1e6:.0f} MB of zstd MCAP |",
        f"| wall time, 2 workers | {ds['wall_s']:.0f} s (dataset), "
        f"{results['indicators_wall_s']:.0f} s (indicators), "
        f"{results['wall_s']:.0f} s "
        f"{'of analysis, the dataset reused' if results['reused'] else 'in all'} |", "",
        f"Made by `{COMMAND}` (the study calls the same code). Threshold: the 95th "
        f"percentile of the {pod['healthy_rows']} healthy members, each over the median "
        "of the healthy members at its speed and load; depths in mm:", ""]
    lines += table_lines(pod, "mm")
    lines += ["", "Fit per indicator and model: b0, b1 of POD = 1 / (1 + exp(-(b0 + b1 ln "
              "a))) with a in mm, and their standard errors (Fisher information):", "",
              "| indicator | model | b0 +- se | b1 +- se | status |", "|---|---|---|---|---|"]
    for name, e in pod["indicators"].items():
        for g, s in e["groups"].items():
            if "b0" in s:
                lines.append(f"| {name} | {g} | {s['b0']:.2f} +- {s['se_b0']:.2f} | "
                             f"{s['b1']:.2f} +- {s['se_b1']:.2f} | {s['status']} |")
            else:
                lines.append(f"| {name} | {g} | - | - | {s['message']} |")
    for what, title in (("model", f"per crack model, over the {len(ds['points'])} "
                                  "operating points"),
                        ("point", "per operating point (speed rpm / load N*m), the "
                                  f"{len(models)} models together")):
        lines += ["", f"Hits at each depth, {title} (hits / cracked members):", ""]
        lines += _counts_lines(results["hits"][what], what)
    return "\n".join(lines)


def _counts_lines(counts: dict[str, Any], what: str) -> list[str]:
    """A markdown table of ``hit_counts``: a row per indicator and key, a column per
    depth."""
    first = next(iter(counts.values()))
    depths = list(next(iter(first.values())))
    lines = [f"| indicator | {what} | " + " | ".join(f"{d} mm" for d in depths) + " |",
             "|---|---|" + "---|" * len(depths)]
    for name, per in counts.items():
        for key, at in per.items():
            lines.append(f"| {name} | {key} | " + " | ".join(f"{h}/{n}" for h, n in
                                                           at.values()) + " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.pod",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="out/pod", help="the dataset folder")
    ap.add_argument("--out", default="docs/figures/pod", help="figures and results.json")
    ap.add_argument("--doc", default="docs/DIAGNOSTICS.md", help="the page to fill")
    ap.add_argument("--spec", default=str(SPEC), help="the dataset spec (default "
                    "datasets/pod.yaml; another one for a trial)")
    ap.add_argument("--reuse", action="store_true",
                    help="analyse the dataset already in --data (its timing from the "
                         "results.json there), instead of making it again")
    args = ap.parse_args(argv)
    start = time.monotonic()
    data, out = Path(args.data), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spec = DatasetSpec.read(args.spec)
    results, features = dataset_and_features(spec, data, out, args.reuse, describe)
    results["command"] = COMMAND
    rows = select_signal(read_features(features), SIGNAL)
    pod = pod_of(rows, SIZE, INDICATORS, BY, BASELINE, FALSE_ALARM)
    from gear_vib_node.plots.pod import plot_pod

    plot_pod(pod, out / "pod.png", "crack depth (mm)", title="Probability of detection "
             "of a root crack, pinion bearing's accelerometer, 5 % false alarms (dashed: "
             "95 % lower bound)")
    results["pod"] = compact(pod)
    points = [f"{float(r['speed_rpm']):g}/{float(r['pinion_torque']):g}" for r in rows]
    results["hits"] = {"model": hit_counts(pod, pod["labels"]), "point": hit_counts(pod, points)}
    results["wall_s"] = round(time.monotonic() - start, 1)
    (out / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False))
    write_between(Path(args.doc), PAGE, table(results))
    say(f"wrote {out}/ and the table of {args.doc} in {results['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
