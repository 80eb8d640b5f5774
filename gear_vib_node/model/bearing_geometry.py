"""A deep-groove ball bearing's geometry: its ball set, its fault frequencies, its
races' radii and its Hertz contact constants (docs/BEARINGS.md). Plain Python, no
compiled code: the table, the keys' checks and the reading side import it without numba
(model/bearing.py holds the kernels)."""

from __future__ import annotations

import math
from dataclasses import dataclass

STEEL_E = 2.08e11  # Pa, bearing steel (AISI 52100)
STEEL_NU = 0.3
GROOVE_RATIO = 0.52  # raceway groove radius / ball diameter, both races (Harris: 0.515-0.53)


@dataclass(frozen=True)
class BallBearing:
    """A deep-groove ball bearing's ball set: Z balls of ``ball_mm`` on a pitch circle of
    ``pitch_mm`` at contact angle ``contact_deg``, raceway grooves of ``groove_ratio``
    times the ball's diameter."""

    balls: int
    ball_mm: float
    pitch_mm: float
    contact_deg: float = 0.0
    groove_ratio: float = GROOVE_RATIO

    @property
    def ratio(self) -> float:
        """d cos(alpha) / D."""
        return self.ball_mm * math.cos(math.radians(self.contact_deg)) / self.pitch_mm

    def frequencies(self) -> dict[str, float]:
        """The fault frequencies per shaft revolution (orders): the cage (FTF), the ball
        passes on the outer and the inner race (BPFO, BPFI) and the ball's spin (BSF; a
        ball defect strikes the races at 2 BSF)."""
        r = self.ratio
        z = self.balls
        return {"ftf": 0.5 * (1.0 - r), "bpfo": 0.5 * z * (1.0 - r),
                "bpfi": 0.5 * z * (1.0 + r),
                "bsf": self.pitch_mm / (2.0 * self.ball_mm) * (1.0 - r * r)}

    def race_radii(self) -> tuple[float, float]:
        """The outer and the inner race's radius at the contact (m)."""
        d, dp = self.ball_mm * 1e-3, self.pitch_mm * 1e-3
        c = math.cos(math.radians(self.contact_deg))
        return 0.5 * (dp + d * c), 0.5 * (dp - d * c)

    def relative_radii(self) -> tuple[float, float]:
        """The ball's and each race's relative radius in the rolling direction (m), outer
        then inner: how deep a ball sinks into a gap of the race (or a race into a gap of
        the ball) that it bridges."""
        r = 0.5e-3 * self.ball_mm
        ro, ri = self.race_radii()
        return 1.0 / (1.0 / r - 1.0 / ro), 1.0 / (1.0 / r + 1.0 / ri)

    def contact_constants(self) -> tuple[float, float, float]:
        """(k_i, k_o, k_c) (N/m^1.5): each race's Hertz point-contact constant, Q =
        k delta^1.5, from its curvature sums with Brewe & Hamrock's (1977) ellipticity
        and elliptic integrals, and the two in series, 1/k_c^(2/3) = 1/k_i^(2/3) +
        1/k_o^(2/3)."""
        r = 0.5e-3 * self.ball_mm
        inv_ry = 1.0 / r - 1.0 / (self.groove_ratio * 2.0 * r)
        ro, ri = self.race_radii()
        e_prime = STEEL_E / (1.0 - STEEL_NU**2)
        k = [_hertz(1.0 / r + 1.0 / ri, inv_ry, e_prime),
             _hertz(1.0 / r - 1.0 / ro, inv_ry, e_prime)]
        return k[0], k[1], (k[0] ** (-2 / 3) + k[1] ** (-2 / 3)) ** -1.5

    def problem(self) -> str:
        """What makes the geometry impossible, in words ("" when none)."""
        if self.balls < 3:
            return f"{self.balls} balls: a bearing needs at least 3"
        if not 0.0 < self.ball_mm < 0.5 * self.pitch_mm:
            return (f"a {self.ball_mm:g} mm ball on a {self.pitch_mm:g} mm pitch circle: the "
                    "ball must be smaller than the pitch radius")
        if self.balls * self.ball_mm >= math.pi * self.pitch_mm:
            return (f"{self.balls} balls of {self.ball_mm:g} mm do not fit on a "
                    f"{self.pitch_mm:g} mm pitch circle ({math.pi * self.pitch_mm:.4g} mm)")
        if not self.groove_ratio > 0.5:
            return "the groove radius must exceed the ball's"
        return ""


def _hertz(inv_rx: float, inv_ry: float, e_prime: float) -> float:
    """The point contact's constant K (N/m^1.5), Q = K delta^1.5, of curvature sums
    1/R_x and 1/R_y (1/m; R_y >= R_x) and reduced modulus E' (Pa): K = pi k E'
    sqrt(2 E R / (9 F^3)), Hamrock & Dowson's deflection inverted."""
    rx, ry = 1.0 / inv_rx, 1.0 / inv_ry
    alpha = ry / rx
    k = 1.0339 * alpha**0.636
    e_int = 1.0003 + 0.5968 / alpha
    f_int = 1.5277 + 0.6023 * math.log(alpha)
    radius = 1.0 / (inv_rx + inv_ry)
    return math.pi * k * e_prime * math.sqrt(2.0 * e_int * radius / (9.0 * f_int**3))

