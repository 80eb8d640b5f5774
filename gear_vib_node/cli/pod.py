"""``gear-vib pod FEATURES.csv --size KEY --indicators a,b``: probability of detection
(MIL-HDBK-1823A hit/miss) of each indicator of a features table, the one
``gear-vib indicators DATASET --out FEATURES.csv`` writes (batch/pod_table.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gear_vib_node.errors import UserError
from gear_vib_node.host.paths import IMAGE_SUFFIXES, check_output


def _names(text: str | None) -> list[str]:
    return [n.strip() for n in (text or "").split(",") if n.strip()]


def cmd_pod(args: argparse.Namespace) -> int:
    """Print each indicator's threshold, hits and a50, a90, a90/95 per group; write the
    JSON table and the figure if asked."""
    from gear_vib_node.batch.features import read_features
    from gear_vib_node.batch.pod_table import compact, pod_of, select_signal, table_lines

    src = Path(args.features)
    if not src.is_file():
        raise UserError(f"{src}: no such features table; allowed a CSV of gear-vib "
                        "indicators")
    if not 0.0 < args.false_alarm < 0.5:
        raise UserError(f"--false-alarm {args.false_alarm}: allowed a rate in (0, 0.5)")
    out = check_output(args.out, "--out", suffixes=(".json",), inputs=[src]) if args.out \
        else None
    plot = check_output(args.plot, "--plot", suffixes=IMAGE_SUFFIXES, inputs=[src]) \
        if args.plot else None
    try:
        rows = read_features(src)
    except (UnicodeDecodeError, OSError) as exc:
        raise UserError(f"{src}: not readable as a CSV ({exc})") from exc
    rows = select_signal(rows, args.signal)
    result = pod_of(rows, args.size, _names(args.indicators), args.by,
                    _names(args.baseline), args.false_alarm)
    unit = args.unit or ("mm" if args.size.endswith("_mm") else "")
    print(f"POD of {len(rows)} rows ({result['healthy_rows']} healthy), threshold at "
          f"{100 * args.false_alarm:g} % false alarms"
          + (f", baseline per {', '.join(result['baseline'])}" if result["baseline"] else ""))
    print("\n".join(table_lines(result, unit)))
    if out:
        out.write_text(json.dumps(compact(result), indent=1))
        print(f"wrote {out}", file=sys.stderr)
    if plot:
        from gear_vib_node.plots.pod import plot_pod

        label = f"{args.size} ({unit})" if unit else args.size
        print(f"wrote {plot_pod(result, plot, label)}", file=sys.stderr)
    return 0


def build(sub) -> None:
    """Add the verb's parser."""
    p = sub.add_parser("pod", help="probability of detection (MIL-HDBK-1823A hit/miss): "
                       "a50, a90 and a90/95 of each indicator of a features table")
    p.add_argument("features", help="a features CSV of gear-vib indicators (healthy rows: "
                   "size 0)")
    p.add_argument("--size", required=True, metavar="KEY",
                   help="the column of the flaw's size (0 = healthy), e.g. a fault's depth "
                        "in mm (docs/DIAGNOSTICS.md)")
    p.add_argument("--indicators", required=True, metavar="A,B",
                   help="indicator columns, comma-separated, e.g. fm4,na4")
    p.add_argument("--by", metavar="KEY", help="one curve per value of this column (e.g. a "
                   "fault's model); the healthy rows are shared by every group")
    p.add_argument("--baseline", metavar="A,B", help="columns whose healthy rows set a "
                   "baseline of their own (e.g. speed_rpm,pinion_torque): each value over "
                   "its group's healthy median, the threshold then pooled")
    p.add_argument("--signal", metavar="NAME", help="the signal's rows (needed when the "
                   "table has several)")
    p.add_argument("--false-alarm", type=float, default=0.05, metavar="P",
                   help="false-alarm rate on the healthy rows that sets each threshold "
                        "(default 0.05: their 95th percentile)")
    p.add_argument("--unit", help="the size's unit in the table (default mm for a key "
                   "ending in _mm)")
    p.add_argument("--out", metavar="table.json", help="write the table as JSON")
    p.add_argument("--plot", metavar="pod.png", help="draw the POD curves")


VERBS = {"pod": cmd_pod}
