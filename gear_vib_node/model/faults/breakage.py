"""Tooth breakage: the tip of one tooth cut off, or the tooth gone (docs/FAULTS.md)."""

from __future__ import annotations

from collections.abc import Mapping

from gear_vib_node.model.damage import Flank, ToothChange, roll_at_radius
from gear_vib_node.model.faults.kind import FaultKind, Values, check_tooth, location_keys
from gear_vib_node.schema.param import Param

DOC = """\
**Tooth breakage**. `fault.tip_loss_mm` cuts the tip at that radial depth below the tip
circle: the tooth has no flank beyond the roll distance of the new tip, so its contact
ends early. `fault.missing_tooth` removes the tooth: its pair has no stiffness at all
(tested: the mesh stiffness is the healthy one less that pair's). With a contact ratio
below 2, the mesh is then carried by the pairs left, and a spur pair of contact ratio
below 2 loses contact for a moment (the unilateral contact handles it).
"""


class Breakage(FaultKind):
    """A tooth whose tip is lost, or that is missing: no flank beyond a roll distance."""

    name = "breakage"
    severity = ("fault.tip_loss_mm", "fault.missing_tooth")
    doc = DOC
    keys = (
        Param("fault.tip_loss_mm", "float", 0.0, "mm",
              "Tooth breakage: radial height lost at the tip; 0 = intact.", lo=0.0, hi=20.0,
              live=True),
        Param("fault.missing_tooth", "bool", False, "-",
              "Tooth breakage: the tooth is gone (no contact at all).", live=True),
        *location_keys("breakage", "breakage"),
    )

    def describe(self, params: Values) -> str:
        where = f"{params['fault.breakage_gear']} tooth {params['fault.breakage_tooth']}"
        if params["fault.missing_tooth"]:
            return f"missing {where}"
        return f"{params['fault.tip_loss_mm']:g} mm tip loss on {where}"

    def validate(self, params: Values) -> None:
        check_tooth(params, self.name)

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        if not self.present(params):
            return []
        g = params["fault.breakage_gear"]
        geo = flanks[g].geo
        missing = bool(params["fault.missing_tooth"])
        return [ToothChange(g, params["fault.breakage_tooth"],
                            "missing tooth" if missing else "tip loss",
                            tip_roll=roll_at_radius(geo, geo.ra - params["fault.tip_loss_mm"]
                                                    * 1e-3),
                            missing=missing)]


KIND = Breakage()
