"""Unbalance: a mass off each gear's axis, a force that turns with the gear
(docs/FAULTS.md). Not a tooth's damage: it pushes the body's centre, with every stiffness
model, at once per revolution of its shaft."""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import GEARS, RotatingForce
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.model.slots import P, nominal_mesh_force
from gear_vib_node.schema.param import Param

GRAMS_MM = 1e-6  # kg m per g mm

DOC = """\
**Unbalance**. `fault.pinion_unbalance_g_mm` and `fault.gear_unbalance_g_mm` put a mass
off each gear's axis: the unbalance U = m_u r_u, in g mm, at
`fault.pinion_unbalance_phase_deg` (`fault.gear_unbalance_phase_deg`) from the gear's tooth
0, turning with the gear (the gear clockwise). It pushes the gear's centre with the
rotating force U w^2 along that direction and, while the speed changes, U alpha across it;
w and alpha are the gear's angular speed and acceleration (the gear's own, vibration
included). It acts on the body, not on the teeth, with every stiffness model: the bearing
forces and the housing's accelerations gain a line at once per revolution of that shaft
(1x), and the mesh sidebands the shaft's speed carries. ISO 21940-11 writes a rotor's
permissible residual unbalance through its balance grade G (mm/s): U = 1000 G m / w
(g mm, m the rotor's mass in kg, w in rad/s at the service speed), so G 6.3 on the Table 2
pinion (0.78 kg) at 1000 rpm allows 47 g mm and G 40 allows 298 g mm. A force above the
nominal mesh force and the body's weight together would pull the teeth apart every
revolution, and is refused with the unbalance that gives it at the speed.
"""


def _keys(gear: str) -> tuple[Param, Param]:
    name = gear.capitalize()
    return (Param(f"fault.{gear}_unbalance_g_mm", "float", 0.0, "g*mm",
                  f"{name} unbalance U = m r: a mass off its axis, a force U w^2 turning "
                  "with it (ISO 21940-11: U = 1000 G m / w for balance grade G in mm/s). "
                  "Below what pulls the teeth apart (a clear refusal names the limit).",
                  lo=0.0, hi=1e6, live=True),
            Param(f"fault.{gear}_unbalance_phase_deg", "float", 0.0, "deg",
                  f"{name} unbalance: angle of the mass from the {gear}'s tooth 0.",
                  lo=-360.0, hi=360.0))


class Unbalance(FaultKind):
    """A mass off the pinion's axis, the gear's, or both."""

    name = "unbalance"
    severity = ("fault.pinion_unbalance_g_mm", "fault.gear_unbalance_g_mm")
    tooth_fault = False
    doc = DOC
    keys = (*_keys("pinion"), *_keys("gear"))

    def gears(self, params: Values) -> tuple[str, ...]:
        return tuple(g for g in GEARS if params[f"fault.{g}_unbalance_g_mm"])

    def describe(self, params: Values) -> str:
        return (f"{params['fault.pinion_unbalance_g_mm']:g} g mm pinion and "
                f"{params['fault.gear_unbalance_g_mm']:g} g mm gear unbalance")

    def rotating_forces(self, params: Values) -> list[RotatingForce]:
        return [RotatingForce(g, params[f"fault.{g}_unbalance_g_mm"] * GRAMS_MM,
                              math.radians(params[f"fault.{g}_unbalance_phase_deg"]))
                for g in GEARS]

    def check_feasible(self, params: Values, p: np.ndarray) -> None:
        """Refuse a force, at the nominal speed, above the nominal mesh force and the
        body's weight together: the teeth would part every revolution."""
        w1 = p[P.OMEGA1]
        for gear, w, mass in (("pinion", w1, p[P.M1]), ("gear", w1 * p[P.RATIO], p[P.M2])):
            key = f"fault.{gear}_unbalance_g_mm"
            u = params[key] * GRAMS_MM
            if u == 0.0:
                continue
            limit = nominal_mesh_force(p) + mass * p[P.G]
            if u * w * w > limit:
                allowed = limit / (w * w) / GRAMS_MM
                raise ParamError(
                    f"{key}: {params[key]:g} g*mm pulls with {u * w * w:.4g} N at "
                    f"{params['operating.speed_rpm']:g} rpm, more than the mesh force and the "
                    f"{gear}'s weight hold ({limit:.4g} N); allowed below {allowed:.4g} g*mm "
                    "at this speed")


KIND = Unbalance()
