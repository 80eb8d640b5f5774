"""The mesh stiffness of a parameter set over one mesh period (or one pinion revolution),
for ``gear-vib stiffness``: both models at nominal geometry, per tooth pair and in total.

Nominal geometry: the centres at their nominal distance, no vibration, the pinion's angle
the only variable. The contact-line model gives k_u times the contact-line length; the
potential-energy model the sum of its pairs (model/potential_energy.py). With a tooth
fault the curves span one revolution of the faulty gear (the gear's, if both carry one),
beside the same pair healthy; missing flank material makes the stiffness the secant one
at the nominal mesh force. Numerics only.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.model import faults
from gear_vib_node.model.geometry import geometry_of
from gear_vib_node.model.packing import iso_mean_stiffness, mean_mesh_stiffness, pack
from gear_vib_node.model.pair import pair_geometry
from gear_vib_node.model.pe_tables import NO_PAIR, has_flank_gaps, mesh_stiffness_curve
from gear_vib_node.model.slots import P, nominal_mesh_force
from gear_vib_node.model.stiffness import MAX_LINES, contact_lines
from gear_vib_node.model.tooth import hertz_stiffness


@dataclass
class StiffnessReport:
    """The curves (N/m) against the mesh phase (cycles from tooth 0's entry) and the
    figures of ``--json``."""

    model: str
    phase: np.ndarray
    contact_lines: np.ndarray
    potential_energy: np.ndarray
    pairs: np.ndarray  # potential-energy stiffness of each pair in contact (N/m)
    pinion_tooth: np.ndarray  # of the leading pair
    figures: dict = field(default_factory=dict)
    healthy: np.ndarray | None = None  # the same pair without its tooth faults (N/m)
    over: str = "pinion"  # whose revolution the curves span, with a fault
    entry: np.ndarray | None = None  # each pairs column's entry count (NO_PAIR: none)

    @property
    def total(self) -> np.ndarray:
        """The chosen model's curve."""
        return self.potential_energy if self.model == "potential_energy" else self.contact_lines


def contact_line_curve(params: Params, phase: np.ndarray) -> np.ndarray:
    """k_u times the contact-line length at nominal geometry (N/m) at each phase."""
    geo = geometry_of(params)
    p = pack(params.updated({"mesh.stiffness_model": "contact_lines"})).p
    scratch = [np.zeros(MAX_LINES) for _ in range(4)]
    out = np.empty(phase.size)
    for i, ph in enumerate(phase):
        _, ell = contact_lines(ph, geo.path_of_contact(), geo.width, p[P.PBT], p[P.INV_PBT],
                               p[P.TAN_BB], p[P.INV_TAN_BB], p[P.INV_COS_BB], *scratch)
        out[i] = p[P.KU] * ell
    return out


def stiffness_report(params: Params, points: int = 200, revolution: bool = False
                     ) -> StiffnessReport:
    """Both models over one mesh period (``points`` per period) or one pinion revolution;
    with a tooth fault, over one revolution of the faulty gear, beside the healthy pair."""
    pe_params = params.updated({"mesh.stiffness_model": "potential_energy"})
    gears = faults.faulty_gears(params)
    z1, z2 = params["gear.teeth_pinion"], params["gear.teeth_gear"]
    over = gears[-1] if gears else "pinion"
    cycles = (z2 if over == "gear" else z1) if gears or revolution else 1
    load = nominal_mesh_force(pack(pe_params).p)
    pe = mesh_stiffness_curve(pe_params, points, cycles, load)
    phase = pe["phase"]
    cl = contact_line_curve(_healthy(params), phase)
    model = params["mesh.stiffness_model"]
    report = StiffnessReport("contact_lines" if model == "mean" else model, phase, cl,
                             pe["total"], pe["pairs"], pe["pinion_tooth"], over=over,
                             entry=pe["entry"])
    report.figures = _figures(params, report)
    if gears:
        sound = mesh_stiffness_curve(_healthy(pe_params), points, cycles, load)
        report.healthy = sound["total"]
        report.figures["fault"] = _largest_drop(report, sound["pairs"], z1, z2, load)
        report.figures["fault"]["faults"] = faults.tooth_fault_names(params)
        report.figures["fault"].update(faults.tooth_fault_variants(params))
        report.figures["fault"]["secant"] = has_flank_gaps(pack(pe_params).mesh)
    return report


def _healthy(params: Params) -> Params:
    """The set with every tooth fault severity at zero."""
    return params.updated(faults.healthy_values())


def _largest_drop(r: StiffnessReport, sound_pairs: np.ndarray, z1: int, z2: int,
                  load: float) -> dict:
    """Where the fault lowers the stiffness most, and by how much."""
    drop = r.healthy - r.potential_energy
    i = int(np.argmax(drop))
    col = int(np.argmax(sound_pairs[i] - r.pairs[i]))
    n = int(r.entry[i, col])
    ph = float(r.phase[i])
    where = ({"pinion_tooth": n % z1, "gear_tooth": n % z2} if n != NO_PAIR else
             {"pinion_tooth": None, "gear_tooth": None})
    return {
        "revolution_of": r.over,
        "mesh_periods": int(round(r.phase[-1] + r.phase[1] - r.phase[0])),
        "nominal_mesh_force_n": load,
        "largest_drop": float(drop[i]),
        "largest_drop_share": float(drop[i] / r.healthy[i]),
        "phase_cycles": ph,
        "pinion_angle_deg": 360.0 * ph / z1,
        "gear_angle_deg": 360.0 * ph / z2,
        **where,
        "mean_drop_share": float(1.0 - r.potential_energy.mean() / r.healthy.mean()),
        "k_min_faulty": float(r.potential_energy.min()),
        "k_min_healthy": float(r.healthy.min()),
    }


def _figures(params: Params, r: StiffnessReport) -> dict:
    geo = geometry_of(params)
    pg = pair_geometry(params)
    one_period = r.phase < 1.0
    k = r.total[one_period]
    eps_a = geo.eps_alpha
    return {
        "model": r.model,
        "contact_ratio": eps_a,
        "overlap_ratio": geo.eps_beta,
        "total_contact_ratio": eps_a + geo.eps_beta,
        "k_min": float(k.min()),
        "k_max": float(k.max()),
        "k_mean": float(k.mean()),
        "k_hertz": hertz_stiffness(geo.width, pg.youngs, pg.poisson),
        "k_mean_iso6336": iso_mean_stiffness(params),
        "k_mean_model": mean_mesh_stiffness(params.updated({"mesh.stiffness_model":
                                                             r.model})),
        "pe_over_iso": float(np.mean(r.potential_energy[one_period]))
        / iso_mean_stiffness(params),
        "ripple": float((k.max() - k.min()) / k.mean()),
        "teeth_pinion": params["gear.teeth_pinion"],
        "teeth_gear": params["gear.teeth_gear"],
        "pairs_min": int(np.count_nonzero(r.pairs[one_period], axis=1).min()),
        "pairs_max": int(np.count_nonzero(r.pairs[one_period], axis=1).max()),
        "points_per_mesh_period": int(np.count_nonzero(one_period)),
        "unit": "N/m",
    }


def write_csv(r: StiffnessReport, path: Path, z1: int) -> Path:
    """phase, pinion angle, the chosen total, both models, each pair, leading tooth; with a
    fault, the healthy pair's potential-energy stiffness too."""
    path.parent.mkdir(parents=True, exist_ok=True)
    n_pairs = r.pairs.shape[1]
    healthy = ["k_potential_energy_healthy"] if r.healthy is not None else []
    header = (["phase_cycles", "angle_pinion_deg", "k_total", "k_contact_lines",
               "k_potential_energy"] + healthy + [f"k_pair_{j + 1}" for j in range(n_pairs)]
              + ["tooth_pinion"])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for i, ph in enumerate(r.phase):
            sound = [repr(float(r.healthy[i]))] if r.healthy is not None else []
            w.writerow([f"{ph:.6f}", f"{math.degrees(2 * math.pi * ph / z1):.6f}",
                        repr(float(r.total[i])), repr(float(r.contact_lines[i])),
                        repr(float(r.potential_energy[i])), *sound,
                        *(repr(float(x)) for x in r.pairs[i]), int(r.pinion_tooth[i])])
    return path
