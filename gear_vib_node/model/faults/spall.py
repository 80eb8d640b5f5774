"""Spall: a rectangular patch of missing material on the flank of one tooth
(docs/FAULTS.md)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gear_vib_node.model.damage import Flank, ToothChange
from gear_vib_node.model.faults.kind import FaultKind, Values, check_tooth, location_keys
from gear_vib_node.schema.param import Param

DOC = """\
**Spall** (a rectangular patch). A range of the active profile (centred at
`fault.spall_position`, 0 the start of active contact at the root, 1 the tip;
`fault.spall_length_mm` long in roll distance), a share `fault.spall_width` of the face
width centred on the face, `fault.spall_depth_um` deep. The patch is a profile deviation:
where the missing depth e is below the compression delta of the mesh, that part of the
flank carries the load with delta - e; where it is deeper, it loses contact. So the mesh
force is k delta - sum k_u e over the points in contact, and the stiffness the tooth pair
offers depends on the load: the mesh stiffness channel and `gear-vib stiffness` report
the secant stiffness, force over compression (at the nominal mesh force in
`gear-vib stiffness`, T2 / (r_b2 cos beta)). The load shares of the friction model follow
the same secant stiffness. A spall deeper than a few deflections (here about 3 um at
50 N*m) has lost contact, and deeper ones change nothing more (tested). Limits: the
patch's edges are sharp (no edge relief, no contact-pressure peak at the rim), the
missing material changes no bending compliance, and the spall does not grow.
"""


def patch(roll: np.ndarray, slices: int, lo: float, hi: float, w_lo: float, w_hi: float,
          width: float, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """(cover, depth) of a rectangular patch rolls [lo, hi] x face [w_lo, w_hi] (m)."""
    edges = np.linspace(0.0, width, slices + 1)
    share = np.clip((np.minimum(edges[1:], w_hi) - np.maximum(edges[:-1], w_lo))
                    / (width / slices), 0.0, 1.0)
    inside = (roll >= lo) & (roll <= hi)
    cover = share[:, None] * inside[None, :]
    return cover, np.where(cover > 0, depth, 0.0)


class Spall(FaultKind):
    """A spall on one tooth: missing material over a patch of its flank."""

    name = "spall"
    severity = ("fault.spall_depth_um",)
    doc = DOC
    keys = (
        Param("fault.spall_depth_um", "float", 0.0, "um",
              "Spall: depth of the missing material; 0 = no spall.", lo=0.0, hi=500.0,
              live=True),
        Param("fault.spall_length_mm", "float", 1.0, "mm",
              "Spall: length along the profile (roll distance).", lo=0.0, hi=50.0,
              lo_open=True, live=True),
        Param("fault.spall_width", "float", 0.3, "-",
              "Spall: share of the face width, centred on the face.", lo=0.0, hi=1.0,
              lo_open=True, live=True),
        Param("fault.spall_position", "float", 0.5, "-",
              "Spall: centre along the active profile, 0 = its start (root side), 1 = tip.",
              lo=0.0, hi=1.0),
        *location_keys("spall", "spall"),
    )

    def describe(self, params: Values) -> str:
        return (f"{params['fault.spall_depth_um']:g} um spall on "
                f"{params['fault.spall_gear']} tooth {params['fault.spall_tooth']}")

    def validate(self, params: Values) -> None:
        check_tooth(params, self.name)

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        if not self.present(params):
            return []
        g = params["fault.spall_gear"]
        f = flanks[g]
        centre = f.lo + params["fault.spall_position"] * (f.hi - f.lo)
        half = 0.5 * params["fault.spall_length_mm"] * 1e-3
        half_w = 0.5 * params["fault.spall_width"] * f.width
        gap = patch(f.roll, f.slices, centre - half, centre + half, 0.5 * f.width - half_w,
                    0.5 * f.width + half_w, f.width, params["fault.spall_depth_um"] * 1e-6)
        return [ToothChange(g, params["fault.spall_tooth"], "spall", gap=gap)]


KIND = Spall()
