"""``gear-vib bearings``: each body's ball bearing, its contact constant and its fault
frequencies (FTF, BPFO, BPFI, BSF) per shaft revolution and in Hz at the speed."""

from __future__ import annotations

import argparse
import json

from gear_vib_node.cli.options import add_param_options, resolve_params
from gear_vib_node.model.ball_supports import frequencies

LINES = ("ftf", "bpfo", "bpfi", "bsf")


def cmd_bearings(args: argparse.Namespace) -> int:
    """Print the bearings' fault frequencies (a table, or JSON)."""
    params = resolve_params(args)
    rows = frequencies(params)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        print(f"{r['body']}: {r['designation']}, {r['balls']} balls of {r['ball_mm']:g} mm "
              f"on a {r['pitch_mm']:g} mm pitch circle, {r['contact_deg']:g} deg; k_c "
              f"{r['contact_constant_n_per_m1_5']:.4g} N/m^1.5 ({r['source']})")
        print(f"  shaft {r['shaft_hz']:.4g} Hz; a ball defect strikes at 2 BSF")
        print(f"  {'':6s}{'per rev':>10s}{'Hz':>10s}")
        for k in LINES:
            print(f"  {k.upper():6s}{r['orders'][k]:10.4f}{r['hz'][k]:10.2f}")
    return 0


def build(sub) -> None:
    """Add the verb's parser."""
    par = sub.add_parser("bearings", help="each bearing's fault frequencies (FTF, BPFO, "
                                          "BPFI, BSF) per revolution and in Hz")
    par.add_argument("--json", action="store_true", help="print JSON")
    add_param_options(par)


VERBS = {"bearings": cmd_bearings}
