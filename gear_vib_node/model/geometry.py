"""Involute helical pair geometry: nominal values, and the time-varying centre geometry.

Conventions (see README "Conventions"):
- x runs along the initial centre line, from the gear centre towards the pinion centre
  (for beta0 = 0); y is vertical, gravity along -y; z is axial.
- The pinion turns counter-clockwise (+z), the gear clockwise; the gear's angle is counted
  positive clockwise, so the kinematic relation is R1b*theta1 = R2b*theta2.
- "Drive" flank contact has delta >= 0; "back" flank contact delta < 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.jit import kernel


def involute(x: float) -> float:
    """inv(x) = tan(x) - x (rad)."""
    return math.tan(x) - x


@dataclass(frozen=True)
class Geometry:
    """Nominal geometry in SI units (m, rad). Built once from the parameters."""

    z1: int
    z2: int
    mn: float  # normal module, m
    beta: float  # helix angle, rad
    alpha_n: float  # normal pressure angle, rad
    width: float  # face width L, m
    ha: float  # addendum factor
    beta0: float  # initial centre-line angle, rad

    @property
    def alpha_t(self) -> float:
        """Transverse pressure angle (rad)."""
        return math.atan(math.tan(self.alpha_n) / math.cos(self.beta))

    @property
    def r1(self) -> float:
        """Pinion pitch radius (m)."""
        return self.mn * self.z1 / (2.0 * math.cos(self.beta))

    @property
    def r2(self) -> float:
        """Gear pitch radius (m)."""
        return self.mn * self.z2 / (2.0 * math.cos(self.beta))

    @property
    def r1b(self) -> float:
        """Pinion base radius (m)."""
        return self.r1 * math.cos(self.alpha_t)

    @property
    def r2b(self) -> float:
        """Gear base radius (m)."""
        return self.r2 * math.cos(self.alpha_t)

    @property
    def r1o(self) -> float:
        """Pinion tip radius (m)."""
        return self.r1 + self.ha * self.mn

    @property
    def r2o(self) -> float:
        """Gear tip radius (m)."""
        return self.r2 + self.ha * self.mn

    @property
    def d0(self) -> float:
        """Nominal centre distance (m)."""
        return self.r1 + self.r2

    @property
    def beta_b(self) -> float:
        """Base helix angle (rad)."""
        return math.atan(math.tan(self.beta) * math.cos(self.alpha_t))

    @property
    def p_bt(self) -> float:
        """Transverse base pitch (m)."""
        return 2.0 * math.pi * self.r1b / self.z1

    def path_of_contact(self, d: float | None = None) -> float:
        """Length Z_act of the path of contact (m) at centre distance ``d`` (default d0)."""
        d = self.d0 if d is None else d
        a = math.acos((self.r1b + self.r2b) / d)
        return (math.sqrt(self.r1o**2 - self.r1b**2) + math.sqrt(self.r2o**2 - self.r2b**2)
                - d * math.sin(a))

    @property
    def eps_alpha(self) -> float:
        """Nominal transverse contact ratio."""
        return self.path_of_contact() / self.p_bt

    @property
    def eps_beta(self) -> float:
        """Nominal overlap ratio L sin(beta) / (pi m_n)."""
        return self.width * math.sin(self.beta) / (math.pi * self.mn)

    def check(self) -> None:
        """Reject tooth counts and addenda that leave no involute path of contact."""
        z_act = self.path_of_contact()
        if not z_act > 0.0:
            raise ParamError(
                f"gear.addendum_factor: {self.ha:g} leaves no path of contact "
                f"(Z_act = {z_act * 1e3:.3g} mm); allowed values give Z_act > 0"
            )


@kernel(inline=True)
def centre_geometry(dx, dy, cx0, cy0, rb_sum):
    """Centre distance and angles from the relative centre displacement (dx, dy) (m).

    (cx0, cy0) = d0 (cos beta0, sin beta0) is the nominal gear-to-pinion centre vector (m).

    Returns (d, cos_a, sin_a, cos_b, sin_b): d the centre distance (m), a the working
    pressure angle acos((R1b+R2b)/d), b the centre-line angle atan2(cy, cx). Angles are
    returned as cosines and sines, so that the hot path needs no trigonometry.
    """
    cx = dx + cx0
    cy = dy + cy0
    d2 = cx * cx + cy * cy
    d = np.sqrt(d2)
    inv_d = 1.0 / d
    # sin a = sqrt(d^2 - rb_sum^2) / d: its root runs beside d's, not after the division
    s2 = d2 - rb_sum * rb_sum
    if s2 < 0.0:  # centres closer than the base circles allow: no involute action
        s2 = 0.0
    cos_a = min(rb_sum * inv_d, 1.0)
    sin_a = np.sqrt(s2) * inv_d
    return d, cos_a, sin_a, cx * inv_d, cy * inv_d


def geometry_of(params: Mapping[str, Any]) -> Geometry:
    """Nominal geometry (SI) from the parameters."""
    return Geometry(
        z1=params["gear.teeth_pinion"],
        z2=params["gear.teeth_gear"],
        mn=params["gear.module_mm"] * 1e-3,
        beta=math.radians(params["gear.helix_angle_deg"]),
        alpha_n=math.radians(params["gear.pressure_angle_deg"]),
        width=params["gear.face_width_mm"] * 1e-3,
        ha=params["gear.addendum_factor"],
        beta0=math.radians(params["gear.centre_line_angle_deg"]),
    )
