"""Root crack: a straight crack from the root on the loaded side, which thins the
sections of one tooth (Tian 2004; Chen & Shao 2011; docs/FAULTS.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import Flank, ToothChange, slice_centres
from gear_vib_node.model.faults.kind import FaultKind, Values, check_tooth, location_keys
from gear_vib_node.model.tooth import ToothGeometry
from gear_vib_node.schema.param import Param

CRACK_MIN_HALF = 0.05  # a crack leaves at least this share of each section's half thickness
CRACK_START_TANGENT = math.radians(30.0)  # ISO 6336-3's critical section: 30 deg tangent

DOC = """\
**Root crack** (Tian 2004; Chen & Shao 2011). A straight crack starts on the loaded
side at the root's critical section (the fillet point whose tangent makes 30 deg with
the centreline, ISO 6336-3) and runs into the tooth at `fault.crack_angle_deg` to the
centreline, `fault.crack_depth_mm` long (measured along the crack). Across the face it
reaches `fault.crack_extent` of the width from the face end w = 0, its depth falling
parabolically, q(w) = q0 sqrt(1 - w / (e L)). The sections between the crack's root and
its tip keep only the material between the crack and the far flank, so their effective
half thickness is (h + h') / 2, h' the distance from the centreline to the crack; this
lowers the area and second moment in the bending, shear and axial energies of that
tooth's slices, while Hertz and the fillet foundation stay as they are. Above the crack
tip we depart from Chen & Shao: their limit line runs straight from the tip to the
tooth's top corner, a chord that cuts the convex involute even for a vanishing crack (a
1 um crack would lower the mesh stiffness by 0.8 %, about what a 0.8 mm one does).
Here the part the crack shadows falls linearly from the tip to nothing at the tip
circle, so the drop is continuous at zero depth (a 1 um crack: 7e-6). Limits: the crack
is straight and does not open or close with the load (a "breathing" crack would stiffen
under compression); the foundation term does not see it; a crack that reaches the
centreline is fine, one that crosses the tooth is refused.

In this model the crack's angle matters as much as its length for a given length: what
lowers the sections is how far the crack reaches across the tooth, q sin(nu). Over their
ranges, the depth dominates: 0 to 2 mm at 45 deg changes the largest stiffness drop by
2.7 points, the angle over its whole range, 35 to 85 deg at 1 mm, by 2.0 points; the
tooth-crossing limit lets the depth go to 5.5 mm (8.7 %).
"""


def crack_start(geo: ToothGeometry) -> tuple[float, float]:
    """(h, y) of the crack's root: the point of the fillet where its tangent makes 30 deg
    with the centreline, the critical section of the root stress (ISO 6336-3)."""
    radius, theta = geo.fillet()
    h, y = radius * np.sin(theta), radius * np.cos(theta)
    slope = np.arctan2(np.abs(np.gradient(h)), np.abs(np.gradient(y)))  # from the centreline
    i = int(np.argmin(np.abs(slope - CRACK_START_TANGENT)))
    return float(h[i]), float(y[i])


def crack_thinning(geo: ToothGeometry, depth: float, angle: float, extent: float,
                   width: float, slices: int) -> np.ndarray:
    """Half thickness removed (m) from the tooth's profile points, per slice.

    The crack runs straight from its root (``crack_start``) into the tooth at ``angle`` to
    the centreline, ``q`` long in a slice (q falls across the face, see the module). A
    section between the crack's root and its tip keeps the material from the far flank to
    the crack, h' = h_s - (y - y_s) tan(nu) from the centreline on the cracked side. Above
    the tip, what the crack shadows falls linearly to nothing at the tip circle: Chen &
    Shao's (2011) limit line, but drawn against the profile rather than as a chord to the
    tooth's top corner, which would cut the convex involute even for a vanishing crack
    (a 1 um crack would then lower the mesh stiffness by 0.8 %). The effective half
    thickness is (h + h') / 2.
    """
    y, h = geo.profile
    h_s, y_s = crack_start(geo)
    y_top = y[-1]
    w = slice_centres(width, slices)
    reach = extent * width
    out = np.zeros((slices, y.size))
    t_nu = math.tan(angle)
    for s in range(slices):
        q = depth * math.sqrt(max(0.0, 1.0 - w[s] / reach)) if w[s] < reach else 0.0
        if q <= 0.0:
            continue
        y_tip = y_s + q * math.cos(angle)
        h_tip = h_s - q * math.sin(angle)
        if y_tip >= y_top or h_tip <= -(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h)):
            raise ParamError(
                f"fault.crack_depth_mm: {depth * 1e3:g} mm crosses the tooth at "
                f"fault.crack_angle_deg {math.degrees(angle):g}; allowed: a crack that "
                f"ends inside it (at most about {max_crack(geo, angle) * 1e3:.2f} mm here)")
        cut_at_tip = float(np.interp(y_tip, y, h)) - h_tip
        h_limit = np.where(y <= y_tip, h_s - (y - y_s) * t_nu,
                           h - cut_at_tip * (y_top - y) / (y_top - y_tip))
        h_prime = np.where(y >= y_s, np.minimum(h, h_limit), h)
        out[s] = 0.5 * (h - h_prime)
    return out


def max_crack(geo: ToothGeometry, angle: float) -> float:
    """The deepest crack (m) at ``angle`` that ends inside the tooth."""
    y, h = geo.profile
    h_s, y_s = crack_start(geo)
    for q in np.linspace(0.0, 4 * geo.m, 4001)[1:]:
        y_tip = y_s + q * math.cos(angle)
        h_tip = h_s - q * math.sin(angle)
        if y_tip >= y[-1] or h_tip <= -(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h)):
            return float(q - 4 * geo.m / 4000)
    return 4 * geo.m


class Crack(FaultKind):
    """A root crack on one tooth: it thins the tooth's sections."""

    name = "crack"
    severity = ("fault.crack_depth_mm",)
    doc = DOC
    keys = (
        Param("fault.crack_depth_mm", "float", 0.0, "mm",
              "Root crack: depth q along the crack at its deepest (the face end w = 0); 0 = "
              "no crack. It must end inside the tooth: a deeper one is refused with the "
              "largest depth for the geometry and angle (5.5 mm on the Table 2 pinion at "
              "45 deg).", lo=0.0, hi=20.0, live=True),
        Param("fault.crack_angle_deg", "float", 45.0, "deg",
              "Root crack: angle nu between the crack and the tooth's centreline; it starts "
              "at the fillet's 30 deg tangent point, so it must run steeper into the tooth.",
              lo=35.0, hi=85.0),
        Param("fault.crack_extent", "float", 1.0, "-",
              "Root crack: share of the face width it reaches from w = 0; its depth falls "
              "parabolically to zero there.", lo=0.0, hi=1.0, lo_open=True),
        *location_keys("crack", "crack"),
    )

    def describe(self, params: Values) -> str:
        return (f"{params['fault.crack_depth_mm']:g} mm crack on "
                f"{params['fault.crack_gear']} tooth {params['fault.crack_tooth']}")

    def validate(self, params: Values) -> None:
        check_tooth(params, self.name)

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        if not self.present(params):
            return []
        g = params["fault.crack_gear"]
        f = flanks[g]
        thinning = crack_thinning(f.geo, params["fault.crack_depth_mm"] * 1e-3,
                                  math.radians(params["fault.crack_angle_deg"]),
                                  params["fault.crack_extent"], f.width, f.slices)
        return [ToothChange(g, params["fault.crack_tooth"], "crack", thinning=thinning)]


KIND = Crack()
