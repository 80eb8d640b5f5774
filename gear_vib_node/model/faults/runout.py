"""Run-out: each gear's pitch circle off its shaft, turning with the gear
(docs/FAULTS.md). Not a tooth's damage: it moves the contact's centres, with every
stiffness model."""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import GEARS, PitchOffset
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.model.slots import P
from gear_vib_node.schema.param import Param

DOC = """\
**Eccentricity** (run-out). `fault.pinion_eccentricity_um` and
`fault.gear_eccentricity_um` move each gear's pitch circle off its shaft, turning with the
gear: the pinion's from its tooth 0 by `fault.pinion_eccentricity_phase_deg`, the gear's
likewise (the gear turns clockwise). In the present model the moved centres change the
centre distance, the working pressure angle, the contact geometry and the backlash once
per revolution; in the traditional model only the relative displacement along the line of
action sees them.

*The DTE with a geometric error.* `dte_loa` is the transmission error measured at the
shafts: the relative displacement of the two shafts (their centres' displacements and
the gear's rotation u2) projected on the normal line of action, what encoders on the
shafts and the bearing-to-bearing geometry see. The contact's own compression (what the
mesh force acts on) is that plus the run-out's projection. At low speed the contact's
compression stays at its static value, so the shafts' DTE follows the run-out: once per
revolution, with amplitude e cos(beta) = 0.990 e in the traditional model, and
1.166 e in the present model, where the moving centre also changes the backlash the
drive flank must close (about e sin(alpha_w) on top, in part in phase with it). The table
below gives both at 100 rpm; the tests hold the traditional one to 1 % of e cos(beta).
"""


def _keys(gear: str) -> tuple[Param, Param]:
    name = gear.capitalize()
    return (Param(f"fault.{gear}_eccentricity_um", "float", 0.0, "um",
                  f"{name} run-out: eccentricity of its pitch circle about its shaft. With "
                  "the other gear's, below what closes the backlash (a clear refusal names "
                  "the limit: 177 um for Table 2; model.kind present).", lo=0.0, hi=500.0,
                  live=True),
            Param(f"fault.{gear}_eccentricity_phase_deg", "float", 0.0, "deg",
                  f"{name} run-out: angle of the eccentricity from the {gear}'s tooth 0.",
                  lo=-360.0, hi=360.0))


def closing_runout(p: np.ndarray) -> float:
    """How far (m) the pitch centres may come closer than nominal before the backlash
    closes: Delta_b(D0 - s) = -b0, solved by bisection on the involute backlash law
    (model/backlash.py); ``p`` the packed parameter vector."""
    # the kernel, and numba with it, only when a run is checked: declaring the keys (the
    # schema, a recording's reader) must not load the compiler
    from gear_vib_node.model.backlash import centre_backlash

    def half_backlash(s: float) -> float:
        cos_a = p[P.RBSUM] / (p[P.D0] - s)
        sin_a = math.sqrt(1.0 - cos_a * cos_a)
        db = centre_backlash(cos_a, sin_a, p[P.COS_AT], p[P.SIN_AT], p[P.ALPHA_T],
                             p[P.RBSUM], p[P.INV_AT])[0]
        return p[P.B0] + db * p[P.COSB]

    lo, hi = 0.0, 0.5 * (p[P.D0] - p[P.RBSUM])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if half_backlash(mid) > 0.0 else (lo, mid)
    return lo


class Runout(FaultKind):
    """Eccentric pitch circles of the pinion and the gear."""

    name = "runout"
    severity = ("fault.pinion_eccentricity_um", "fault.gear_eccentricity_um")
    tooth_fault = False
    doc = DOC
    keys = (*_keys("pinion"), *_keys("gear"))

    def gears(self, params: Values) -> tuple[str, ...]:
        return tuple(g for g in GEARS if params[f"fault.{g}_eccentricity_um"])

    def describe(self, params: Values) -> str:
        return (f"{params['fault.pinion_eccentricity_um']:g} um pinion and "
                f"{params['fault.gear_eccentricity_um']:g} um gear run-out")

    def check_feasible(self, params: Values, p: np.ndarray) -> None:
        """Refuse run-outs that together close the backlash: the drive and back flanks
        would touch at once, a tight, double-flank mesh the model does not describe."""
        e1 = params["fault.pinion_eccentricity_um"]
        e2 = params["fault.gear_eccentricity_um"]
        if e1 + e2 == 0.0 or params["model.kind"] != "present":
            return
        limit = closing_runout(p) * 1e6
        if e1 + e2 >= limit:
            key = "fault.pinion_eccentricity_um" if e1 >= e2 else "fault.gear_eccentricity_um"
            raise ParamError(
                f"{key}: {params[key]:g} um (pinion {e1:g} um + gear {e2:g} um) can bring the "
                f"pitch centres so close that the backlash (gear.backlash_um "
                f"{params['gear.backlash_um']:g}) closes; allowed: the two together below "
                f"{limit:.0f} um here (a tight, double-flank mesh is not modelled)")

    def pitch_offsets(self, params: Values) -> list[PitchOffset]:
        return [PitchOffset(g, params[f"fault.{g}_eccentricity_um"] * 1e-6,
                            math.radians(params[f"fault.{g}_eccentricity_phase_deg"]))
                for g in GEARS]


KIND = Runout()
