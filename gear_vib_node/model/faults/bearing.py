"""A localised defect in a ball bearing, on its outer race, its inner race or a ball
(docs/FAULTS.md, docs/BEARINGS.md); and the cages' slip. Needs the ``ball`` support
model: it acts on the bearing's balls, not on the teeth."""

from __future__ import annotations

import math

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import GEARS, BearingDefect, CageSlip
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.schema.param import Param

LOCATIONS = ("none", "outer", "inner", "ball")
CWRU_SIZES_MM = (0.178, 0.356, 0.533)  # 0.007, 0.014 and 0.021 in

DOC = """\
**Bearing defect** (the `ball` support model, docs/BEARINGS.md).
`fault.bearing_location` (outer, inner or ball) on the `fault.bearing_shaft`'s bearing puts
a localised defect of width `fault.bearing_defect_mm` along the rolling direction and depth
`fault.bearing_defect_depth_um` there (CWRU's seeded defects are 0.178, 0.356 and 0.533 mm
wide). The ball over it loses contact by the path of its centre over the defect's edges: it
pivots on the entry edge, sinks by r - sqrt(r^2 - e^2) at e past it, and climbs out over the
exit edge, never deeper than the chord allows, min(h, r - sqrt(r^2 - (w/2)^2)), r the
relative radius of ball and race in the rolling direction. Its impact on the exit edge
rings the housing. An outer-race defect sits at `fault.bearing_defect_angle_deg` from the
centre of the load zone; an inner-race defect starts there and turns with the shaft, through
the load zone once per revolution; a ball defect is on ball 0, at that spin angle from
facing the outer race, and strikes both races, carried round by the cage. The lines: BPFO;
BPFI with sidebands at +-1x; 2 BSF with sidebands at +-FTF. `fault.bearing_slip` (relative
standard deviation of the cage's speed, per shaft revolution, 0.01 by default) and
`fault.bearing_seed` make the cages slip, as real ones do: the lines' high harmonics smear,
and the envelope still shows them. Width, depth, angle and slip are live: a scenario grows a
defect as it grows a crack.
"""


class Bearing(FaultKind):
    """A localised defect in the pinion's or the gear's ball bearing."""

    name = "bearing"
    severity = ("fault.bearing_defect_mm",)
    tooth_fault = False
    doc = DOC
    keys = (
        Param("fault.bearing_location", "str", "none", "-",
              "Where the bearing defect is: none, outer race, inner race or ball "
              "(supports.bearing_model ball).", choices=LOCATIONS),
        Param("fault.bearing_shaft", "str", "pinion", "-",
              "Whose bearing has the defect.", choices=GEARS),
        Param("fault.bearing_defect_mm", "float", 0.0, "mm",
              "Bearing defect width along the rolling direction (CWRU: 0.178, 0.356, "
              "0.533); below the ball's diameter.", lo=0.0, hi=50.0, live=True),
        Param("fault.bearing_defect_depth_um", "float", 280.0, "um",
              "Bearing defect depth (CWRU's EDM pits: about 280 um); the ball sinks no "
              "deeper than the defect's chord allows.", lo=0.0, hi=10000.0, live=True),
        Param("fault.bearing_defect_angle_deg", "float", 0.0, "deg",
              "Outer race: the defect's angle from the load zone's centre; inner race: "
              "that angle at t = 0 (it turns with the shaft); ball: its spin angle from "
              "facing the outer race at t = 0.", lo=-360.0, hi=360.0, live=True),
        Param("fault.bearing_slip", "float", 0.01, "-",
              "Cage slip: relative standard deviation of each cage's speed, drawn per "
              "shaft revolution (counter-based, the same however a run is cut).",
              lo=0.0, hi=0.1, live=True),
        Param("fault.bearing_seed", "int", 0, "-", "Seed of the cages' slip.",
              lo=0, hi=2**31 - 1),
    )

    def present(self, params: Values) -> bool:
        return params["fault.bearing_location"] != "none" and params[
            "fault.bearing_defect_mm"] > 0.0

    def gears(self, params: Values) -> tuple[str, ...]:
        return (params["fault.bearing_shaft"],)

    def label(self, params: Values) -> str:
        return f"bearing_{params['fault.bearing_location']}"

    def describe(self, params: Values) -> str:
        where = {"outer": "outer-race", "inner": "inner-race", "ball": "ball"}
        return (f"{params['fault.bearing_defect_mm']:g} mm "
                f"{where[params['fault.bearing_location']]} defect in the "
                f"{params['fault.bearing_shaft']}'s bearing")

    def validate(self, params: Values) -> None:
        location = params["fault.bearing_location"]
        model = params["supports.bearing_model"]
        if location != "none" and model != "ball":
            raise ParamError(
                f"fault.bearing_location: {location} needs supports.bearing_model ball (a "
                "bearing defect acts on the balls, which the linear supports do not have); "
                f"supports.bearing_model is {model}")

    def bearing_defects(self, params: Values) -> list[BearingDefect]:
        if not self.present(params):
            return []
        return [BearingDefect(params["fault.bearing_shaft"], params["fault.bearing_location"],
                              params["fault.bearing_defect_mm"] * 1e-3,
                              params["fault.bearing_defect_depth_um"] * 1e-6,
                              math.radians(params["fault.bearing_defect_angle_deg"]))]

    def cage_slip(self, params: Values) -> CageSlip | None:
        return CageSlip(params["fault.bearing_slip"], params["fault.bearing_seed"])


KIND = Bearing()
