"""Root crack: a straight crack from the root on the loaded side, which thins the
sections of one tooth (Tian 2004; Chen & Shao 2011; docs/FAULTS.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model import libm
from gear_vib_node.model.damage import Flank, ToothChange, slice_centres
from gear_vib_node.model.faults.kind import FaultKind, Values, check_tooth, location_keys
from gear_vib_node.model.tooth import ToothGeometry
from gear_vib_node.schema.param import Param

CRACK_MIN_HALF = 0.05  # a crack leaves at least this share of each section's half thickness
CRACK_START_TANGENT = math.radians(30.0)  # ISO 6336-3's critical section: 30 deg tangent

DOC = """\
**Root crack**. A straight crack on the loaded side of one tooth, `fault.crack_depth_mm`
(q, measured along the crack) long at `fault.crack_angle_deg` (nu) to the centreline. Across
the face it reaches `fault.crack_extent` (e) of the width from the face end w = 0, its depth
q(w) = q0 sqrt(1 - w / (e L)) (`fault.crack_profile: parabolic`) or q0 throughout
(`uniform`, as Tian assumes). Each section keeps the material from the far flank (-h) to
h' on the loaded side: its area and second moment per unit width are those of the
thickness h + h', A = h + h' and I = (h + h')^3 / 12, in the bending, shear and axial
energies of that tooth's slices; the moment arm stays about the centreline, and Hertz and
the fillet foundation stay as they are. `fault.crack_model` says where the crack starts
and what h' is above it:

- `fillet` (the default). The crack starts at the root's critical section, the fillet
  point whose tangent makes 30 deg with the centreline (ISO 6336-3), (h_s, y_s). Between
  its root and its tip, h' is the crack itself, h_s - (y - y_s) tan(nu); above the tip the
  part the crack shadows falls linearly to nothing at the tip circle, so the drop is
  continuous at zero depth (a 1 um crack: 7e-6).
- `tian` (Tian 2004; Wu, Zuo & Parey 2008). The crack starts on the loaded flank where
  Tian's beam begins: at the base circle (his tooth is the involute above it), or at the
  root circle where that lies higher, (h_0, y_0). Its tip is h_q = h_0 - q sin(nu) from the
  centreline. Every section above y_0 wider than h_q keeps h_q on the loaded side,
  h' = min(h, h_q), below the tip as above it: the horizontal limit line. Tian's first
  case, a tip on the loaded side of the centreline (h_q >= 0); a deeper crack is refused.
- `chen_shao` (Chen & Shao 2011). The crack starts where Tian's does. Between its root
  and tip h' is the crack itself, h_0 - (y - y_0) tan(nu); above the tip it is the limit
  line straight from the tip to the tooth's tip corner (h_top, y_top). The line bounds
  the region Tian's line shadows, h' = max(h'_Tian, min(h, line)), so the tooth always
  loses less than in Tian's. Here we depart from a literal reading: while the crack's tip
  is wider from the centreline than the tooth's tip (h_q > h_top), the chord to the
  corner would cut the convex involute where Tian's line removes nothing, even for a
  vanishing crack (0.21 % of the minimum stiffness at 1 um on the spur analog below).

Limits: the crack is straight and does not open or close with the load (a "breathing"
crack would stiffen under compression); the foundation term does not see it; in `fillet`
a crack that reaches past the centreline is fine, one that crosses the tooth is refused.

In the `fillet` model the crack's angle matters as much as its length for a given length:
what lowers the sections is how far the crack reaches across the tooth, q sin(nu). Over
their ranges, the depth dominates: 0 to 2 mm at 45 deg changes the largest stiffness drop
by 2.7 points, the angle over its whole range, 35 to 85 deg at 1 mm, by 2.0 points; the
tooth-crossing limit lets the depth go to 5.5 mm (8.7 %). The models are compared under
"Crack models compared" below.
"""


def crack_start(geo: ToothGeometry) -> tuple[float, float]:
    """(h, y) of the crack's root: the point of the fillet where its tangent makes 30 deg
    with the centreline, the critical section of the root stress (ISO 6336-3)."""
    radius, theta = geo.fillet()
    h, y = radius * libm.sin(theta), radius * libm.cos(theta)
    slope = libm.arctan2(np.abs(np.gradient(h)), np.abs(np.gradient(y)))  # from the centreline
    i = int(np.argmin(np.abs(slope - CRACK_START_TANGENT)))
    return float(h[i]), float(y[i])


CRACK_MODELS = ("fillet", "tian", "chen_shao")
CRACK_PROFILES = ("parabolic", "uniform")


def depth_across(depth: float, extent: float, width: float, slices: int,
                 profile: str) -> np.ndarray:
    """The crack's depth q (m) in each face slice: ``depth`` at the face end w = 0, over
    ``extent`` of the width, falling as sqrt(1 - w / (e L)) (parabolic) or held (uniform)."""
    w = slice_centres(width, slices)
    reach = extent * width
    inside = w < reach
    if profile == "uniform":
        return np.where(inside, depth, 0.0)
    return np.where(inside, depth * np.sqrt(np.clip(1.0 - w / reach, 0.0, None)), 0.0)


def crack_thinning(geo: ToothGeometry, depth: float, angle: float, extent: float,
                   width: float, slices: int, model: str = "fillet",
                   profile: str = "parabolic") -> np.ndarray:
    """Half thickness removed (m) from the tooth's profile points, per slice: the crack of
    depth q (``depth_across``) at ``angle`` to the centreline, its sections by ``model``
    (``SECTIONS``: h', the distance from the centreline to what the crack leaves on the
    loaded side). The effective section spans the far flank to h': its half thickness is
    (h + h') / 2, the moment arm stays about the centreline."""
    y, h = geo.profile
    section = SECTIONS[model]
    if depth > 0.0:
        section(geo, depth, angle)  # the crack at its deepest ends inside the tooth
    out = np.zeros((slices, y.size))
    for s, q in enumerate(depth_across(depth, extent, width, slices, profile)):
        if q > 0.0:
            out[s] = 0.5 * (h - section(geo, float(q), angle))
    return out


def _refuse(geo: ToothGeometry, q: float, angle: float, model: str) -> None:
    raise ParamError(
        f"fault.crack_depth_mm: {q * 1e3:g} mm crosses the tooth at fault.crack_angle_deg "
        f"{math.degrees(angle):g} (fault.crack_model {model}); allowed: a crack that ends "
        f"inside it (at most about {max_crack(geo, angle, model) * 1e3:.2f} mm here)")


def _fillet_section(geo: ToothGeometry, q: float, angle: float) -> np.ndarray:
    """h' of the ``fillet`` model: the crack from the fillet's 30 deg tangent point
    (``crack_start``); between its root and tip the crack itself, above the tip the part
    it shadows falling linearly to nothing at the tip circle."""
    y, h = geo.profile
    h_s, y_s = crack_start(geo)
    y_top = y[-1]
    y_tip, h_tip = y_s + q * math.cos(angle), h_s - q * math.sin(angle)
    if y_tip >= y_top or h_tip <= -(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h)):
        _refuse(geo, q, angle, "fillet")
    cut_at_tip = float(np.interp(y_tip, y, h)) - h_tip
    h_limit = np.where(y <= y_tip, h_s - (y - y_s) * math.tan(angle),
                       h - cut_at_tip * (y_top - y) / (y_top - y_tip))
    return np.where(y >= y_s, np.minimum(h, h_limit), h)


def beam_root(geo: ToothGeometry) -> tuple[float, float]:
    """(h, y) of the crack's root in Tian's and Chen & Shao's models: the loaded flank
    where their tooth's beam begins, at the base circle (Tian's beam is the involute from
    it), or at the root circle where that lies higher."""
    y, h = geo.profile
    radius = libm.hypot(y, h)
    r0 = max(geo.rb, geo.rf)
    y0 = float(np.interp(r0, radius, y)) if radius[0] < r0 else float(y[0])
    return float(np.interp(y0, y, h)), y0


def _tip_of(geo: ToothGeometry, q: float, angle: float, model: str) -> tuple[float, float]:
    """(h_q, y_q) of a crack from the beam's root, refused unless its tip stays on the
    loaded side of the centreline (h_q >= 0) inside the tooth: Tian's first case."""
    h0, y0 = beam_root(geo)
    h_q, y_q = h0 - q * math.sin(angle), y0 + q * math.cos(angle)
    if h_q < 0.0 or y_q >= geo.profile[0][-1]:
        _refuse(geo, q, angle, model)
    return h_q, y_q


def _tian_section(geo: ToothGeometry, q: float, angle: float) -> np.ndarray:
    """h' of Tian's model (Tian 2004; Wu, Zuo & Parey 2008): the crack from the beam's
    root; every section wider than the tip's distance h_q from the centreline keeps h_q on
    the loaded side, below the tip as above it (the horizontal limit line)."""
    y, h = geo.profile
    h_q, _ = _tip_of(geo, q, angle, "tian")
    return np.where(y >= beam_root(geo)[1], np.minimum(h, h_q), h)


def _chen_shao_section(geo: ToothGeometry, q: float, angle: float) -> np.ndarray:
    """h' of Chen & Shao's model (2011): the crack itself from the beam's root to its tip,
    then the limit line straight from the tip to the tooth's tip corner on the loaded
    flank (y_top, h_top), within what Tian's line shadows: it only ever gives back
    material (a crack shallower than the tip's half thickness would have its chord cut
    the convex involute where Tian's line removes nothing)."""
    y, h = geo.profile
    h0, y0 = beam_root(geo)
    h_q, y_q = _tip_of(geo, q, angle, "chen_shao")
    y_top, h_top = y[-1], h[-1]
    line = np.where(y <= y_q, h0 - (y - y0) * math.tan(angle),
                    h_q + (h_top - h_q) * (y - y_q) / (y_top - y_q))
    tian = _tian_section(geo, q, angle)
    return np.where(y >= y0, np.maximum(tian, np.minimum(h, line)), h)


SECTIONS = {"fillet": _fillet_section, "tian": _tian_section,
            "chen_shao": _chen_shao_section}


def max_crack(geo: ToothGeometry, angle: float, model: str = "fillet") -> float:
    """The deepest crack (m) at ``angle`` that ends inside the tooth, in ``model``."""
    y, h = geo.profile
    if model == "fillet":
        h_s, y_s = crack_start(geo)
    else:
        h_s, y_s = beam_root(geo)
    for q in np.linspace(0.0, 4 * geo.m, 4001)[1:]:
        y_tip = y_s + q * math.cos(angle)
        h_tip = h_s - q * math.sin(angle)
        floor = (-(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h))
                 if model == "fillet" else 0.0)
        if y_tip >= y[-1] or h_tip <= floor:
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
              "Root crack: share of the face width it reaches from w = 0 (its depth across "
              "it: fault.crack_profile).", lo=0.0, hi=1.0, lo_open=True),
        Param("fault.crack_model", "str", "fillet", "-",
              "Root crack: how it thins the tooth (docs/FAULTS.md). fillet: from the "
              "fillet's 30 deg tangent point, its shadow falling to nothing at the tip "
              "circle; tian: from the beam's root, every wider section keeps the tip's "
              "distance from the centreline (Tian 2004); chen_shao: from the beam's "
              "root, the limit line from the tip to the tooth's tip corner (Chen & Shao "
              "2011).", choices=CRACK_MODELS),
        Param("fault.crack_profile", "str", "parabolic", "-",
              "Root crack: its depth across the face: parabolic, q0 sqrt(1 - w / (e L)); "
              "uniform, q0 over the whole extent (as in Tian 2004).",
              choices=CRACK_PROFILES),
        *location_keys("crack", "crack"),
    )

    def describe(self, params: Values) -> str:
        return (f"{params['fault.crack_depth_mm']:g} mm crack on "
                f"{params['fault.crack_gear']} tooth {params['fault.crack_tooth']}")

    def validate(self, params: Values) -> None:
        check_tooth(params, self.name)

    def variant(self, params: Values) -> dict[str, str]:
        return {"crack_model": params["fault.crack_model"],
                "crack_profile": params["fault.crack_profile"]}

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        if not self.present(params):
            return []
        g = params["fault.crack_gear"]
        f = flanks[g]
        thinning = crack_thinning(f.geo, params["fault.crack_depth_mm"] * 1e-3,
                                  math.radians(params["fault.crack_angle_deg"]),
                                  params["fault.crack_extent"], f.width, f.slices,
                                  params["fault.crack_model"], params["fault.crack_profile"])
        return [ToothChange(g, params["fault.crack_tooth"], "crack", thinning=thinning)]


KIND = Crack()
