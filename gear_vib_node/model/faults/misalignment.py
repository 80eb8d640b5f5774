"""Misalignment of the pinion's shaft to its drive: a flexible coupling whose lateral and
bending stiffness are two-fold pulls the shaft at twice its angle (docs/FAULTS.md). Not a
tooth's damage: it pushes the pinion's centre, with every stiffness model, at twice per
revolution of its shaft."""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import CouplingForce
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.model.slots import P, nominal_mesh_force
from gear_vib_node.schema.param import Param

OFFSET = "fault.misalignment_um"
ANGLE = "fault.misalignment_deg"
PHASE = "fault.misalignment_phase_deg"
RADIAL = "fault.coupling_radial_stiffness_n_per_mm"
BENDING = "fault.coupling_bending_stiffness_nm_per_deg"
ANISOTROPY = "fault.coupling_anisotropy"
DISTANCE = "fault.coupling_distance_mm"

DOC = """\
**Misalignment**. `fault.misalignment_um` (a parallel offset Delta) and
`fault.misalignment_deg` (an angle alpha) misalign the pinion's shaft to its drive, both
towards the direction phi = `fault.misalignment_phase_deg` in the housing's frame (from x
towards y, the pinion's turning sense). A flexible coupling joins the drive to the shaft;
its lateral stiffness is two-fold and turns with the shaft: k_r (1 + eps) along its drive
lugs (its flex plane) and k_r (1 - eps) across them, the tensor
K(theta) = k_r [I + eps R2(theta)], R2(theta) = [[cos 2 theta, sin 2 theta], [sin 2 theta,
-cos 2 theta]], theta the pinion's angle (speed fluctuation included); its bending
stiffness is k_b [I + eps R2(theta)] alike (k_r
`fault.coupling_radial_stiffness_n_per_mm`, k_b `fault.coupling_bending_stiffness_nm_per_deg`,
eps `fault.coupling_anisotropy`). That is the idealisation of a Hooke (Cardan) joint or a
two-element flexible coupling, whose two-fold symmetry makes misalignment excite even
multiples of the running speed (Xu & Marangoni 1994, "Vibration analysis of a
motor-flexible coupling-rotor system subject to misalignment and unbalance, Part I",
J. Sound Vib. 176(5) 663-679; Gibbons 1976, "Coupling misalignment forces", Proc. 5th
Turbomachinery Symposium, Texas A&M, 111-116). The offset pulls the shaft's end with
K(theta) Delta e_phi = k_r Delta e_phi + eps k_r Delta (cos(2 theta - phi), sin(2 theta -
phi)); the angle bends the coupling by alpha e_phi, and its moment, reacted over the
distance L (`fault.coupling_distance_mm`) between the coupling and the pinion's centre, is
the lateral force (k_b alpha / L) [e_phi + eps (cos(2 theta - phi), sin(2 theta - phi))].
The force on the pinion's centre is their turning part,

    F_x + i F_y = A e^{i (2 theta - phi)},   A = eps (k_r Delta + k_b alpha / L),

a force at twice the running speed (2x) turning with the shaft. At the defaults (k_r 2000
N/mm, k_b 5 N m/deg, eps 0.5, L 100 mm) 100 um and 0.5 deg give A = 112.5 N (100 N of the
offset, 12.5 N of the angle), against the nominal mesh force of 1853 N. The model has no
tilt degree of freedom and one lateral support per body: the coupling's force acts at the
pinion's centre. The steady part (k_r Delta + k_b alpha / L) e_phi is left out, as the
unbalance leaves out static parts: it makes no line, only shifts the shaft's static
position by itself over the support's stiffness (225 N, so 37 um on the Table 2 supports'
6.09 N/um, at 100 um and 0.5 deg with the default coupling; the mesh force deflects them
by 300 um), and without it the start (the static equilibrium, the ball supports' start)
is the aligned pair's. The coupling's stiffness against the shaft's own motion, K(theta)
x, is left out too: its mean belongs to the aligned pair, in the support's stiffness, and
the shaft's end at the coupling is not the pinion's centre the model moves. So are the
coupling's own axial force and the 1x that a coupling's imperfections add. Neither comes
from a symmetric coupling model: a symmetric coupling's axial forces cancel, and the
hexangular coupling of Xia et al. (2019, as petrobras/ross computes its angular force,
sum over three link pairs of |sin(theta + 4a)| e^{i(theta + pi + 4a)}, a = 0, pi/6,
pi/3) turns angular misalignment into 3x and 9x lines (0.64 and 0.03 of its amplitude
forward), with no 1x: its three pairs cancel every harmonic that is not a multiple of
three. The signature
is the vibration analyst's rule of thumb, parallel misalignment shows at 2x radially
(Sekhar & Prabhu 1995, "Effects of coupling misalignment on vibrations of rotating
machinery", J. Sound Vib. 185(4) 655-671): the pinion's bearing forces and lateral
accelerations gain a 2x line in proportion to A. The helical mesh turns the radial 2x
motion into a 2x modulation of the mesh force, whose axial part F sin beta puts a 2x line
into the pinion's axial acceleration `acc_z1`, a small one since the axial support is
stiff (2.6e-4 m/s^2 against 7.3 m/s^2 in `acc_x1` at 1000 um, traditional model; a spur
pair has none). A force A above the nominal mesh force and the pinion's weight together
would pull the teeth apart twice every revolution, and is refused with the offset (or
angle) that gives it.
"""


class Misalignment(FaultKind):
    """The pinion's shaft offset from, or angled to, its drive, through a two-fold
    coupling."""

    name = "misalignment"
    severity = (OFFSET, ANGLE)
    tooth_fault = False
    doc = DOC
    keys = (
        Param(OFFSET, "float", 0.0, "um",
              "Parallel misalignment Delta of the pinion's shaft to its drive: the coupling "
              "pulls the pinion's centre with eps k_r Delta at twice the running speed (2x).",
              lo=0.0, hi=1000.0, live=True),
        Param(ANGLE, "float", 0.0, "deg",
              "Angular misalignment alpha of the drive's axis to the pinion's shaft: the "
              "coupling's bending moment over its distance, eps k_b alpha / L, at 2x.",
              lo=0.0, hi=2.0, live=True),
        Param(PHASE, "float", 0.0, "deg",
              "Misalignment: the direction the drive sits (and leans) towards, in the "
              "housing's frame, from x towards y.", lo=-360.0, hi=360.0),
        Param(RADIAL, "float", 2000.0, "N/mm",
              "Coupling's mean lateral stiffness k_r (a small flexible coupling on a 25 mm "
              "shaft: some 1000-5000 N/mm).", lo=0.0, hi=1e5),
        Param(BENDING, "float", 5.0, "N*m/deg",
              "Coupling's mean bending (angular) stiffness k_b.", lo=0.0, hi=1000.0),
        Param(ANISOTROPY, "float", 0.5, "-",
              "Coupling's two-fold anisotropy eps: stiffness k (1 + eps) along its lugs, "
              "k (1 - eps) across them (0: isotropic, no 2x force).", lo=0.0, hi=1.0),
        Param(DISTANCE, "float", 100.0, "mm",
              "Distance L from the coupling to the pinion's centre, over which the "
              "coupling's bending moment is reacted.", lo=0.0, hi=1000.0, lo_open=True),
    )

    def gears(self, params: Values) -> tuple[str, ...]:
        return ("pinion",)

    def describe(self, params: Values) -> str:
        return (f"{params[OFFSET]:g} um parallel and {params[ANGLE]:g} deg angular "
                f"misalignment of the pinion's drive towards {params[PHASE]:g} deg")

    def coupling_forces(self, params: Values) -> list[CouplingForce]:
        amplitude = sum(_parts(params).values())
        if amplitude == 0.0:
            return []
        return [CouplingForce("pinion", amplitude, math.radians(params[PHASE]))]

    def check_feasible(self, params: Values, p: np.ndarray) -> None:
        """Refuse a 2x force above the nominal mesh force and the pinion's weight
        together: the teeth would part twice every revolution."""
        parts = _parts(params)
        force = sum(parts.values())
        limit = nominal_mesh_force(p) + p[P.M1] * p[P.G]
        if force <= limit:
            return
        key = max(parts, key=lambda k: parts[k])  # the larger part's key is named
        other = ANGLE if key == OFFSET else OFFSET
        unit = "um" if key == OFFSET else "deg"
        allowed = (limit - parts[other]) / parts[key] * params[key]
        if allowed > 0.0:
            allowed_text = f"allowed below {allowed:.4g} {unit} with {other} {params[other]:g}"
        else:
            allowed_text = f"{other} {params[other]:g} alone exceeds it"
        raise ParamError(
            f"{key}: {params[key]:g} {unit} pulls with {force:.4g} N at 2x through the "
            f"coupling, more than the mesh force and the pinion's weight hold "
            f"({limit:.4g} N); {allowed_text}")


def _parts(params: Values) -> dict[str, float]:
    """The 2x amplitude's parts (N) by severity key: eps k_r Delta and eps k_b alpha / L."""
    eps = params[ANISOTROPY]
    k_r = params[RADIAL] * 1e3  # N/m
    k_b = params[BENDING] * 180.0 / math.pi  # N*m/rad
    return {OFFSET: eps * k_r * params[OFFSET] * 1e-6,
            ANGLE: eps * k_b * math.radians(params[ANGLE]) / (params[DISTANCE] * 1e-3)}


KIND = Misalignment()
