"""``make crack-models``: the root crack's three models side by side (docs/FAULTS.md).

On the Table 2 teeth as a spur pair (helix 0, bores 20 and 40 mm, the crack at 45 deg on
pinion tooth 0), for each model (``fault.crack_model``) and depth profile
(``fault.crack_profile``): the drop of the cracked window's minimum mesh stiffness
against depth, 0.25 to 3 mm, from ``gear-vib stiffness``'s report; and a figure of the
sections each model counts for a 1.5 mm crack. The same drops once more on a rigid base
(``mesh.fillet_foundation`` false: no fillet-foundation compliance), the setting of Tian
2004 and Wu, Zuo & Parey 2008. Writes the figures and ``crack_models.json`` into the
output folder and the two tables into docs/FAULTS.md between their markers.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from gear_vib_node.analysis.stiffness import stiffness_report
from gear_vib_node.config.params import Params
from gear_vib_node.model.faults.crack import CRACK_MODELS, CRACK_PROFILES, SECTIONS
from gear_vib_node.model.pair import pair_geometry
from gear_vib_node.pages.markers import say, write_between
from gear_vib_node.plots.tooth_sections import plot_model_curves, plot_tooth_sections

SPUR = {"mesh.stiffness_model": "potential_energy", "gear.helix_angle_deg": 0.0,
        "gear.pinion_bore_mm": 20.0, "gear.gear_bore_mm": 40.0}
DEPTHS_MM = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0)
SECTION_MM = 1.5
PAGE = "crack-models"  # the markers of the generated table (pages/markers.py)
RIGID_PAGE = "crack-models-rigid"  # ... and of the rigid base's
LABELS = {"fillet": "fillet (the default)", "tian": "Tian 2004",
          "chen_shao": "Chen & Shao 2011"}


def min_stiffness_drop(over: dict) -> float:
    """The drop (%) of the cracked window's minimum mesh stiffness against the healthy
    pair's, over one revolution of the cracked gear."""
    f = stiffness_report(Params.resolve(overrides={**SPUR, **over})).figures["fault"]
    return 100.0 * (1.0 - f["k_min_faulty"] / f["k_min_healthy"])


def drops(foundation: bool = True) -> dict[str, list[float]]:
    """Per "model, profile": the drop (%) at each of DEPTHS_MM, with or without the
    fillet foundation (``mesh.fillet_foundation``)."""
    out = {}
    for model in CRACK_MODELS:
        for profile in CRACK_PROFILES:
            say(f"crack models: {model}, {profile}" + ("" if foundation else ", rigid base"))
            out[f"{model}, {profile}"] = [
                min_stiffness_drop({"fault.crack_depth_mm": q, "fault.crack_model": model,
                                    "fault.crack_profile": profile,
                                    "mesh.fillet_foundation": foundation})
                for q in DEPTHS_MM]
    return out


def table(found: dict[str, list[float]]) -> str:
    """The markdown table of the drops."""
    names = list(found)
    head = "| depth (mm) | " + " | ".join(names) + " |"
    rule = "|---" * (len(names) + 1) + "|"
    rows = [f"| {q:g} | " + " | ".join(f"{found[n][i]:.2f}" for n in names) + " |"
            for i, q in enumerate(DEPTHS_MM)]
    return "\n".join([head, rule, *rows])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("docs/figures/faults"))
    ap.add_argument("--doc", type=Path, default=None, help="write the table into this page")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    geo = pair_geometry(Params.resolve(overrides=SPUR)).pinion
    y, h = geo.profile
    kept = {LABELS[m]: SECTIONS[m](geo, SECTION_MM * 1e-3, math.radians(45.0))
            for m in CRACK_MODELS}
    plot_tooth_sections(y, h, kept, f"A {SECTION_MM:g} mm root crack at 45 deg: the "
                        "sections each model counts (loaded flank on the right)",
                        args.out / "crack_sections.png")
    found = drops()
    curves = {f"{LABELS[m]}, {pr}": (found[f"{m}, {pr}"], i, "-" if pr == "uniform" else "--")
              for i, m in enumerate(CRACK_MODELS) for pr in CRACK_PROFILES}
    plot_model_curves(DEPTHS_MM, curves, (
        "crack depth q (mm, along the crack)", "drop of the minimum mesh stiffness (%)",
        "Root crack at 45 deg, Table 2 teeth as a spur pair (bores 20/40 mm)"),
        args.out / "crack_models.png")
    rigid = drops(foundation=False)
    (args.out / "crack_models.json").write_text(json.dumps(
        {"depths_mm": DEPTHS_MM, "min_stiffness_drop_percent": found,
         "rigid_base_min_stiffness_drop_percent": rigid}, indent=1))
    if args.doc:
        write_between(args.doc, PAGE, table(found))
        write_between(args.doc, RIGID_PAGE, table(rigid))
    say(f"crack models: {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
