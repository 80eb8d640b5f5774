"""Whether a parameter set can be simulated: the checks beyond single-key ranges.

- The highest natural frequency of the linearised model stays at or below MAX_MODE_HZ.
  The solver is explicit: its step cannot exceed a fraction of the period of the fastest
  mode, so a tiny mass or inertia on a stiff mesh or support would make every simulated
  second cost millions of steps (the run would look hung). 1 MHz is 20 times the top of
  the usual 51.2 kHz output and two decades above the Table 2 pair's fastest mode.
- A static equilibrium exists (model.equilibrium): the teeth can carry the load.
- Run-out keeps the backlash open: the pinion's and the gear's eccentricities together
  may not bring the pitch centres so close that the drive and back flanks touch at once
  (a tight, double-flank mesh, which the model does not describe).

Both refusals are ParamErrors that name the key to change.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.model.backlash import centre_backlash
from gear_vib_node.model.equations import P, pack
from gear_vib_node.model.equilibrium import static_equilibrium
from gear_vib_node.model.modes import linear_system

MAX_MODE_HZ = 1.0e6

# the parameter that carries the mass of each coordinate of q
_MASS_KEYS = ("mass.pinion_kg",) * 3 + ("mass.gear_kg",) * 3 + ("mass.gear_inertia_kgmm2",)


def check_modes(params: Params) -> None:
    """Refuse a parameter set whose fastest mode is above MAX_MODE_HZ, naming the mass
    (or inertia) that moves most in it."""
    mass, stiff = linear_system(params)
    with np.errstate(over="ignore", invalid="ignore"):
        dynamic = np.linalg.solve(mass, stiff) if np.all(np.diag(mass) > 0.0) else None
    if dynamic is None or not np.all(np.isfinite(dynamic)):
        # a mass so small (or zero in double precision) that its modes overflow: the
        # smallest mass is the one to name
        f_top, key = math.inf, _MASS_KEYS[int(np.argmin(np.diag(mass)))]
    else:
        lam, vec = np.linalg.eig(dynamic)
        top = int(np.argmax(np.abs(lam.real)))
        f_top = math.sqrt(abs(lam[top].real)) / (2.0 * math.pi)
        if f_top <= MAX_MODE_HZ:
            return
        # the coordinate with the largest kinetic energy share in that mode
        energy = np.diag(mass) * np.abs(vec[:, top]) ** 2
        key = _MASS_KEYS[int(np.argmax(energy))]
    mode = f"{f_top / 1e6:.3g} MHz" if math.isfinite(f_top) else "overflow double precision"
    raise ParamError(
        f"{key}: {params[key]:g} makes the model's fastest mode {mode}; "
        f"allowed: masses, inertias and stiffnesses whose fastest mode is at most "
        f"{MAX_MODE_HZ / 1e6:g} MHz (the explicit solver's step shrinks with its period, "
        "and the run would crawl): raise the mass or inertia, or soften the stiffness")


def closing_runout(p: np.ndarray) -> float:
    """How far (m) the pitch centres may come closer than nominal before the backlash
    closes: Delta_b(D0 - s) = -b0, solved by bisection on the involute backlash law
    (model/backlash.py); ``p`` the packed parameter vector."""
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


def check_runout(params: Params) -> None:
    """Refuse run-outs that together close the backlash (see the module docstring)."""
    e1 = params["fault.pinion_eccentricity_um"]
    e2 = params["fault.gear_eccentricity_um"]
    if e1 + e2 == 0.0 or params["model.kind"] != "present":
        return
    limit = closing_runout(pack(params).p) * 1e6
    if e1 + e2 >= limit:
        key = "fault.pinion_eccentricity_um" if e1 >= e2 else "fault.gear_eccentricity_um"
        raise ParamError(
            f"{key}: {params[key]:g} um (pinion {e1:g} um + gear {e2:g} um) can bring the "
            f"pitch centres so close that the backlash (gear.backlash_um "
            f"{params['gear.backlash_um']:g}) closes; allowed: the two together below "
            f"{limit:.0f} um here (a tight, double-flank mesh is not modelled)")


def check(params: Params) -> None:
    """Every check of this module; raises ParamError (NoEquilibriumError) on the first failure."""
    check_modes(params)
    check_runout(params)
    static_equilibrium(pack(params))
