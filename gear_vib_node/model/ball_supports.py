"""The ``ball`` support model's packed rows (model/slots.B), one per body, from a
parameter set: each body's bearing (its designation's row, then the override keys), the
defects and the cage slip the fault registry gives, the load zone's direction and the
journal's springs and dampers.

The load zone's centre is where the static load pushes the journal: the nominal mesh
force on the body (along the line of action, at the nominal pressure angle and centre
line) and the body's and the journal's weights. Ball 0 starts there, and the defects'
angles are measured from it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from gear_vib_node.model import faults, libm
from gear_vib_node.model.bearing import BALL, INNER, OUTER, stiffness_at
from gear_vib_node.model.bearing_geometry import BallBearing
from gear_vib_node.model.bearing_table import TABLE, bearing_of
from gear_vib_node.model.damage import GEARS
from gear_vib_node.model.slots import (
    B_TABLE,
    MAX_BALLS,
    N_BEARING,
    B,
    P,
    nominal_mesh_force,
)

Values = Mapping[str, Any]
DEFECT_CODES = {"outer": OUTER, "inner": INNER, "ball": BALL}


def static_loads(p: np.ndarray, journal_kg: tuple[float, float]) -> np.ndarray:
    """The static load (N, (2, 2): per body x, y) that pushes each journal into its
    bearing: the nominal mesh force on the body and the weights."""
    sin_psi = p[P.SIN_AT] * p[P.COS_B0] - p[P.COS_AT] * p[P.SIN_B0]
    cos_psi = p[P.COS_AT] * p[P.COS_B0] + p[P.SIN_AT] * p[P.SIN_B0]
    fm = nominal_mesh_force(p)
    mesh = fm * p[P.COSB] * np.array([sin_psi, cos_psi])  # on the pinion
    g = p[P.G]
    return np.array([mesh - [0.0, (p[P.M1] + journal_kg[0]) * g],
                     -mesh - [0.0, (p[P.M2] + journal_kg[1]) * g]])


def bearing_rows(params: Values, p: np.ndarray) -> tuple[np.ndarray, float]:
    """(rows, k_xy): the two bodies' packed bearing rows (2, N_BEARING), and the lateral
    stiffness of shaft and bearing in series at the static load (N/m, the bodies'
    mean) that the static equilibrium's first solve takes for the supports."""
    rows = np.zeros((2, N_BEARING))
    journal = tuple(float(params[f"bearing.{b}_journal_kg"]) for b in GEARS)
    loads = static_loads(p, journal)
    defects = faults.bearing_defects(params)
    slip = faults.cage_slip(params)
    k_shaft = params["supports.shaft_stiffness_xy"]
    xi = params["supports.damping_ratio"]
    series = []
    for i, body in enumerate(GEARS):
        row = rows[i]
        _geometry(row, bearing_of(params, body), params["bearing.clearance_um"] * 0.5e-6)
        row[B.PHI0] = math.atan2(loads[i, 1], loads[i, 0])
        row[B.SLIP], row[B.SEED] = slip.relative_std, 2 * slip.seed + i
        row[B.MJ] = journal[i]
        row[B.INV_MJ] = 1.0 / journal[i]
        row[B.KJ] = k_shaft
        row[B.CS] = 2.0 * xi * math.sqrt(p[P.M1 if i == 0 else P.M2] * k_shaft)
        secant, tangent = stiffness_at(row, loads[i])
        row[B.CB] = 2.0 * xi * math.sqrt(journal[i] * tangent)
        series.append(secant * k_shaft / (secant + k_shaft))
        if body in defects:
            _defect(row, defects[body])
    return rows, float(np.mean(series))


def _geometry(row: np.ndarray, bearing: BallBearing, clearance_m: float) -> None:
    """The ball set's slots of a row."""
    z = bearing.balls
    f = bearing.frequencies()
    row[B.Z] = z
    row[B.KC] = bearing.contact_constants()[2]
    row[B.CR] = clearance_m
    row[B.CAGE] = f["ftf"]
    row[B.SPIN] = f["bsf"] / f["ftf"]
    row[B.PITCH] = 2 * np.pi / z
    row[B.INV_PITCH] = z / (2 * np.pi)
    angles = 2 * np.pi * np.arange(z) / z
    row[B_TABLE:B_TABLE + z] = libm.cos(angles)
    row[B_TABLE + MAX_BALLS:B_TABLE + MAX_BALLS + z] = libm.sin(angles)
    row[B.RO], row[B.RI] = bearing.race_radii()
    row[B.RXO], row[B.RXI] = bearing.relative_radii()
    row[B.RB] = 0.5e-3 * bearing.ball_mm


def _defect(row: np.ndarray, defect) -> None:
    """A defect's slots of a row (config/rules.py checks it is narrower than its ball)."""
    row[B.DEFECT] = DEFECT_CODES[defect.location]
    row[B.HALF_W] = 0.5 * defect.width
    row[B.DEPTH] = defect.depth
    row[B.ANGLE] = defect.angle + (row[B.PHI0] if defect.location != "ball" else 0.0)


def frequencies(params: Values) -> list[dict[str, Any]]:
    """Each body's bearing: its geometry, its contact constant (N/m^1.5) and its fault
    frequencies per shaft revolution and in Hz at the parameters' speed (the gear's
    shaft at n1 Z1 / Z2)."""
    n1 = params["operating.speed_rpm"] / 60.0
    shafts = {"pinion": n1, "gear": n1 * params["gear.teeth_pinion"] / params[
        "gear.teeth_gear"]}
    out = []
    for body in GEARS:
        b = bearing_of(params, body)
        orders = b.frequencies()
        out.append({
            "body": body, "designation": params[f"bearing.{body}"],
            "source": TABLE[params[f"bearing.{body}"]].source, "balls": b.balls,
            "ball_mm": b.ball_mm, "pitch_mm": b.pitch_mm, "contact_deg": b.contact_deg,
            "contact_constant_n_per_m1_5": b.contact_constants()[2],
            "shaft_hz": shafts[body], "orders": orders,
            "hz": {k: v * shafts[body] for k, v in orders.items()}})
    return out
