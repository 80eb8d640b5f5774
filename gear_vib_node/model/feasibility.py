"""Whether a parameter set can be simulated: the checks beyond single-key ranges.

- The highest natural frequency of the linearised model stays at or below MAX_MODE_HZ.
  The solver is explicit: its step cannot exceed a fraction of the period of the fastest
  mode, so a tiny mass or inertia on a stiff mesh or support would make every simulated
  second cost millions of steps (the run would look hung). 1 MHz is 20 times the top of
  the usual 51.2 kHz output and two decades above the Table 2 pair's fastest mode.
- A static equilibrium exists (model.equilibrium): the teeth can carry the load.
- The limits each fault kind declares (model/faults/): what the model cannot describe.
- Each bore is narrower than its gear's root circle: the tooth-resolved stiffness rests the
  teeth on the rim between the two (Sainsot's fillet foundation).

Every refusal is a ParamError that name the key to change.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model import faults
from gear_vib_node.model.equilibrium import static_equilibrium
from gear_vib_node.model.modes import linear_system
from gear_vib_node.model.packing import Values, pack
from gear_vib_node.model.pair import pair_geometry

MAX_MODE_HZ = 1.0e6

# the parameter that carries the mass of each coordinate of q
_MASS_KEYS = ("mass.pinion_kg",) * 3 + ("mass.gear_kg",) * 3 + ("mass.gear_inertia_kgmm2",)


def check_modes(params: Values) -> None:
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


def check_bores(params: Values) -> None:
    """Refuse a bore as wide as its gear's root circle (no rim left under the teeth)."""
    pair = pair_geometry(params)
    for name, tooth in (("pinion", pair.pinion), ("gear", pair.gear)):
        key = f"gear.{name}_bore_mm"
        root_mm = 2e3 * tooth.rf
        if params[key] >= root_mm:
            raise ParamError(f"{key}: {params[key]:g} mm is not inside the {name}'s root "
                             f"circle ({root_mm:.4g} mm across); allowed below {root_mm:.4g} "
                             "mm")


def check(params: Values) -> None:
    """Every check of this module; raises ParamError (NoEquilibriumError) on the first
    failure: the modes, each fault kind's limits (model/faults/), the equilibrium."""
    check_modes(params)
    check_bores(params)
    packed = pack(params)
    faults.check_feasible(params, packed.p)
    static_equilibrium(packed)
