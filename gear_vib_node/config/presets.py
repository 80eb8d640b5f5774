"""Named parameter presets, with every value the paper leaves out derived and explained.

``mo2025_table2`` (the default) is the pair of the paper's Table 2. The schema defaults are
that pair, so the preset is empty; what the paper does not state is chosen here:

- operating.pinion_torque = 50 N*m: not stated; it parts the centres by about 0.2 mm on
  the flexible shafts (tests/test_model.py checks it), and it gives a mesh force of
  ~1.8 kN, a moderate load for a 2.5 mm module, 30 mm wide pair.
- supports: Table 2's "radial bearing stiffness 5e8" and "radial axis (shaft) stiffness
  6.17e6" are read as bearing and shaft in series in x and y (6.09e6 N/m), and the bearing
  value alone axially.
- friction.viscosity_cp = 10 cP: not stated. An ISO VG 68 gear oil at about 90 degC has
  ~10 mm^2/s and 0.85 g/cm^3, i.e. ~8.5 cP; 10 cP keeps mu near 0.05-0.08 at 1000 rpm.
- surface.fractal_*: the paper fixes gamma = 1.5 and D = 1.1 only. N_s = 2, n_l = 0,
  n_h = 6 give 2..23 waves per mesh cycle; at 1000 rpm the top wave is 8.8 kHz, under a
  third of the 51.2 kHz output rate, so the output resolves the excitation it carries.
- mesh.damping_ratio 0.025 and supports.damping_ratio 0.05 are Table 2's xi_m and xi_s
  (the text once says xi_s = 0.025; the table's 0.05 is used).

``feng_table1`` is Feng's test rig (the paper's Table 1, Ref. [41]). The table lists
geometry but no masses, inertias or stiffnesses, and two of its rows lost digits:
- "Center distance 12.01" is 119.8 mm: (86.60 + 153.00)/2 from its reference diameters,
  which also confirm m_n = 2.5 mm, beta = 30 deg.
- Masses and inertias: steel disks (7850 kg/m^3) of the face width, outer radius the
  pitch radius, bore the table's shaft inner radius (25 / 30 mm).
- Shaft stiffness: a hollow steel shaft (E = 206 GPa), simply supported over the table's
  160 mm, loaded at mid-span, k = 48 E I / l^3, outer radius taken as the shaft inner radius
  plus 5 mm (the "average radius 50" row is unreadable as a radius: it would make the
  support stiffer than the bearing, which contradicts the rig's purpose).
- "Gear damping coefficient 5 x 10^6" is unreadable as a ratio; xi_m = 0.025 as Table 2.
- Torque: 100 N*m, inside the range of the paper's Fig. 5.
"""

from __future__ import annotations

import math
from typing import Any

STEEL_DENSITY = 7850.0  # kg/m^3
STEEL_E = 206e9  # Pa


def _disk_mass_inertia(r_out_m: float, r_in_m: float, width_m: float) -> tuple[float, float]:
    """Mass (kg) and polar inertia (kg*mm^2) of a steel annulus."""
    m = STEEL_DENSITY * math.pi * (r_out_m**2 - r_in_m**2) * width_m
    j = 0.5 * m * (r_out_m**2 + r_in_m**2)
    return m, j * 1e6


def _hollow_shaft_stiffness(r_out_m: float, r_in_m: float, span_m: float) -> float:
    """Mid-span lateral stiffness (N/m) of a simply supported hollow steel shaft."""
    second_moment = math.pi / 4.0 * (r_out_m**4 - r_in_m**4)
    return 48.0 * STEEL_E * second_moment / span_m**3


def _feng_table1() -> dict[str, Any]:
    mn, beta, width = 2.5e-3, math.radians(30.0), 20e-3
    r1 = mn * 30 / (2 * math.cos(beta))
    r2 = mn * 53 / (2 * math.cos(beta))
    m1, j1 = _disk_mass_inertia(r1, 25e-3, width)
    m2, j2 = _disk_mass_inertia(r2, 30e-3, width)
    k_shaft = _hollow_shaft_stiffness(30e-3, 25e-3, 0.160)
    return {
        "gear.teeth_pinion": 30,
        "gear.teeth_gear": 53,
        "gear.helix_angle_deg": 30.0,
        "gear.pressure_angle_deg": 20.0,
        "gear.face_width_mm": 20.0,
        "gear.module_mm": 2.5,
        "mass.pinion_kg": m1,
        "mass.gear_kg": m2,
        "mass.pinion_inertia_kgmm2": j1,
        "mass.gear_inertia_kgmm2": j2,
        "supports.shaft_stiffness_xy": k_shaft,
        "operating.pinion_torque": 100.0,
    }


PRESETS: dict[str, dict[str, Any]] = {
    "mo2025_table2": {},
    "feng_table1": _feng_table1(),
}
DEFAULT_PRESET = "mo2025_table2"


def preset_values(name: str | None) -> dict[str, Any]:
    """The overrides a preset applies on top of the schema defaults."""
    from gear_vib_node.errors import ParamError

    name = name or DEFAULT_PRESET
    if name not in PRESETS:
        raise ParamError(f"preset {name!r} is unknown; allowed: {', '.join(sorted(PRESETS))}")
    return dict(PRESETS[name])
