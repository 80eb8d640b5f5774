"""``make faults``: the figures and numbers of docs/FAULTS.md.

Runs, on the Table 2 pair with the potential-energy stiffness: the mesh stiffness of each
fault over a revolution (healthy beside faulty), the dynamics of a healthy and cracked
pinion at 1000 rpm (order spectrum, time-synchronous average and residual on the
pinion's angle), a severity trend of the crack (stiffness drop and sideband level against
depth), the run-out's modulation of the DTE, and a cracked gear tooth seen in the gear's
orders. Writes the figures and ``results.json`` into the output folder and the table of
numbers into docs/FAULTS.md between its markers.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from gear_vib_node.analysis.stiffness import stiffness_report
from gear_vib_node.config.params import Params
from gear_vib_node.dsp import indicators as ind
from gear_vib_node.model import faults
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.pages.markers import say, write_between
from gear_vib_node.plots.diagnostics import (
    plot_order_comparison,
    plot_revolution_comparison,
)
from gear_vib_node.plots.stiffness import plot_fault_stiffness_grid
from gear_vib_node.plots.style import operating_point
from gear_vib_node.studies.figures import plot_severity_trend

PE = {"mesh.stiffness_model": "potential_energy"}
Z1, Z2 = 23, 47
RPM = 1000.0
TRANSIENT_S = 0.3
CRACKS_MM = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)
REPORTED_MM = (0.5, 1.0, 1.5)  # the closing note's cracks
FAULTS = {  # a moderate case of each tooth fault, on pinion tooth 0
    "root crack 1.0 mm": {"fault.crack_depth_mm": 1.0},
    "spall 20 um x 1 mm x 30 %": {"fault.spall_depth_um": 20.0},
    "pitting 20 % of the flank": {"fault.pitting_area": 0.2},
    "tip loss 1.0 mm": {"fault.tip_loss_mm": 1.0},
    "missing tooth": {"fault.missing_tooth": True},
    "wear 1 um, every tooth": {"fault.wear_depth_um": 1.0},
}
PAGE = "fault-study"  # the markers of the generated part (pages/markers.py)
MODELS_PAGE = "fault-models"  # the markers of the kinds' sections (each kind's DOC)


def _steady(over: dict, revolutions: int, rpm: float = RPM, fs: float = 51200.0):
    """``revolutions`` pinion revolutions after the transient."""
    sim = Simulation(Params.resolve(overrides={**over, "operating.speed_rpm": rpm,
                                               "output.sample_rate_hz": fs}))
    sim.skip(TRANSIENT_S)
    return sim.run_for(revolutions * 60.0 / rpm)


def stiffness_of_faults(out: Path) -> dict[str, Any]:
    """Each fault's stiffness over a pinion revolution; one figure of them all."""
    reports, numbers = {}, {}
    for name, over in FAULTS.items():
        r = stiffness_report(Params.resolve(overrides={**PE, **over}), 100)
        reports[name] = r
        f = r.figures["fault"]
        numbers[name] = {"largest_drop_pct": 100 * f["largest_drop_share"],
                         "mean_drop_pct": 100 * f["mean_drop_share"],
                         "at_pinion_deg": f["pinion_angle_deg"], "secant": f["secant"]}
    plot_fault_stiffness_grid(reports, out / "stiffness_faults.png",
                                    operating_point(Params.resolve(overrides=PE)))
    return numbers


def crack_trend(out: Path) -> dict[str, Any]:
    """Stiffness drop, sideband level and the waveforms against crack depth."""
    rows, runs = [], {}
    for q in CRACKS_MM:
        over = {**PE, "fault.crack_depth_mm": q}
        drop = (stiffness_report(Params.resolve(overrides=over), 100).figures["fault"]
                ["largest_drop_share"] if q > 0 else 0.0)
        c = _steady(over, Z1)
        x, angle = c.channel("acc_y1"), c.channel("angle_pinion")
        orders, amp = ind.order_spectrum(x, angle)
        bands = ind.sidebands(orders, amp, Z1)
        rows.append({"crack_mm": q, "stiffness_drop_pct": 100 * drop,
                     "sideband_rms": ind.sideband_level(x, angle, Z1),
                     "sidebands": {str(k): v for k, v in sorted(bands.items())},
                     "mesh_amplitude": float(amp[int(round(Z1 / orders[1]))])})
        runs[q] = c
        say(f"  crack {q:g} mm: drop {100 * drop:.2f} %, sidebands "
             f"{rows[-1]['sideband_rms']:.3g} m/s^2")
    healthy, cracked = runs[0.0], runs[1.5]
    plot_order_comparison(
        {name: ind.order_spectrum(c.channel("acc_y1"), c.channel("angle_pinion"))
         for name, c in (("healthy", healthy), ("crack 1.5 mm", cracked))},
        Z1, out / "orders_healthy_cracked.png", "acc_y1 (m/s$^2$)")
    plot_revolution_comparison(
        {name: ind.synchronous_average(c.channel("acc_y1"), c.channel("angle_pinion"))
         for name, c in (("healthy", healthy), ("crack 1.5 mm", cracked))},
        Z1, out / "revolution_healthy_cracked.png", "acc_y1 (m/s$^2$)")
    plot_severity_trend(rows, out / "crack_trend.png")
    return {"rows": rows}


def runout(out: Path) -> dict[str, Any]:
    """The once-per-revolution amplitude of dte_loa at 100 rpm against the run-out."""
    rows = []
    for e in (5.0, 10.0, 20.0, 40.0):
        row = {"eccentricity_um": e}
        for kind in ("traditional", "present"):
            c = _steady({"model.kind": kind, "fault.pinion_eccentricity_um": e}, 3,
                        rpm=100.0, fs=12800.0)
            orders, amp = ind.order_spectrum(c.channel("dte_loa"), c.channel("angle_pinion"))
            row[f"{kind}_um"] = float(amp[int(round(1.0 / orders[1]))] * 1e6)
        rows.append(row)
    return {"rows": rows, "rpm": 100.0}


def gear_crack(out: Path) -> dict[str, Any]:
    """A 1.5 mm crack on gear tooth 0 over one hunting period, in both gears' orders."""
    res = {}
    for q in (0.0, 1.5):
        c = _steady({**PE, "fault.crack_gear": "gear", "fault.crack_depth_mm": q}, Z2)
        res[q] = {
            "gear_orders": ind.sideband_level(c.channel("acc_y1"), c.channel("angle_gear"), Z2),
            "pinion_orders": ind.sideband_level(c.channel("acc_y1"),
                                                c.channel("angle_pinion"), Z1)}
    return {"healthy": res[0.0], "cracked": res[1.5]}


def table(results: dict[str, Any]) -> str:
    """The markdown of FAULTS.md's numbers."""
    lines = ["| fault (pinion tooth 0) | largest stiffness drop | mean drop | where (pinion "
             "angle) |", "|---|---|---|---|"]
    for name, f in results["stiffness"].items():
        secant = " (secant)" if f["secant"] else ""
        lines.append(f"| {name} | {f['largest_drop_pct']:.2f} %{secant} | "
                     f"{f['mean_drop_pct']:.3f} % | {f['at_pinion_deg']:.1f} deg |")
    lines += ["", "| crack depth | largest stiffness drop | sideband RMS z1 +- 1..3, acc_y1 "
              "| over healthy |", "|---|---|---|---|"]
    rows = results["crack"]["rows"]
    base = rows[0]["sideband_rms"]
    for r in rows:
        lines.append(f"| {r['crack_mm']:g} mm | {r['stiffness_drop_pct']:.2f} % | "
                     f"{r['sideband_rms']:.4f} m/s^2 | {r['sideband_rms'] / base:.1f} x |")
    lines += ["", "| run-out e | dte_loa once per rev, traditional | present |",
              "|---|---|---|"]
    for r in results["runout"]["rows"]:
        lines.append(f"| {r['eccentricity_um']:g} um | {r['traditional_um']:.2f} um | "
                     f"{r['present_um']:.2f} um |")
    g = results["gear_crack"]
    lines += ["", "| crack 1.5 mm on gear tooth 0 | sidebands z2 +- 1..3 (gear orders) | "
              "z1 +- 1..3 (pinion orders) |", "|---|---|---|",
              f"| healthy | {g['healthy']['gear_orders']:.4f} m/s^2 | "
              f"{g['healthy']['pinion_orders']:.4f} m/s^2 |",
              f"| cracked | {g['cracked']['gear_orders']:.4f} m/s^2 | "
              f"{g['cracked']['pinion_orders']:.4f} m/s^2 |"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.faults",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/faults", help="figures and results.json")
    ap.add_argument("--doc", default="docs/FAULTS.md", help="the page whose table to fill")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {}
    for name, step in (("stiffness", stiffness_of_faults), ("crack", crack_trend),
                       ("runout", runout), ("gear_crack", gear_crack)):
        t0 = time.monotonic()
        say(f"{name} ...")
        results[name] = step(out)
        say(f"  {name}: {time.monotonic() - t0:.0f} s")
    (out / "results.json").write_text(json.dumps(results, indent=1))
    write_between(Path(args.doc), PAGE, table(results))
    write_between(Path(args.doc), MODELS_PAGE, faults.doc_sections().rstrip())
    say(f"wrote {out}/, the table and the fault models' sections of {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
