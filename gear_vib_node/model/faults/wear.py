"""Wear (Archard): a profile deviation on every tooth of one gear, zero at the pitch point
and growing with the sliding distance (docs/FAULTS.md)."""

from __future__ import annotations

from collections.abc import Mapping

from gear_vib_node.model.damage import GEARS, Flank, FlankDeviation, pitch_roll
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.schema.param import Param

DOC = """\
**Wear** (Archard). The depth worn off grows with the sliding distance, which is
proportional to the distance from the pitch point; so the worn profile deviation is zero
at the pitch point and largest, `fault.wear_depth_um`, at the end of the active profile
farther from it, linear in between, on every tooth of `fault.wear_gear`. It enters the
mesh as the same gap as a spall. For depths below the deflection, every point still
touches and the secant stiffness falls by the mean gap over the compression: linearly in
the depth (tested to 3 % over 0.05-0.2 um). Beyond the deflection the worn ends lose
contact, and the stiffness falls faster. Limits: one wear profile for all teeth, no wear
history (the profile does not evolve with the load spectrum); the teeth's thickness is
kept.
"""


def wear_reach(lo: float, hi: float, pitch: float) -> float:
    """The distance (m) from the pitch point to the farther end of the active profile."""
    return max(pitch - lo, hi - pitch)


class Wear(FaultKind):
    """Archard wear on every tooth of one gear: depth proportional to |rho - rho_pitch|,
    reaching ``fault.wear_depth_um`` at the end of the active profile farther from the
    pitch point, and going on at that slope beyond it (where the contact reaches when the
    centres move)."""

    name = "wear"
    severity = ("fault.wear_depth_um",)
    doc = DOC
    keys = (
        Param("fault.wear_depth_um", "float", 0.0, "um",
              "Wear (Archard): largest profile deviation, at the ends of the active profile, "
              "on every tooth of fault.wear_gear; zero at the pitch point; 0 = unworn.",
              lo=0.0, hi=200.0, live=True),
        Param("fault.wear_gear", "str", "pinion", "-", "Which gear is worn.", choices=GEARS),
    )

    def describe(self, params: Values) -> str:
        return f"{params['fault.wear_depth_um']:g} um wear on the {params['fault.wear_gear']}"

    def deviation(self, params: Values, flanks: Mapping[str, Flank]) -> FlankDeviation | None:
        if not self.present(params):
            return None
        g = params["fault.wear_gear"]
        f = flanks[g]
        pitch = pitch_roll(f.geo)
        return FlankDeviation(g, "wear", pitch, params["fault.wear_depth_um"] * 1e-6,
                              wear_reach(f.lo, f.hi, pitch))


KIND = Wear()
