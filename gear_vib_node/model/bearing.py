"""Deep-groove ball bearings: the ``ball`` support model (docs/BEARINGS.md).

Each body's radial support is a journal (its bearing's inner ring and its shaft's end, a
mass of its own) on a ball bearing whose outer ring sits in the housing. The shaft's
lateral stiffness joins the body to its journal; the balls join the journal to the
housing. Ball j sits at phi_j = phi_c + 2 pi j / Z, the cage at phi_c = FTF theta_s +
lag, theta_s the shaft's angle and lag the cage's random slip (a state of its own). Its
contact is Hertzian, delta_j = x cos phi_j + y sin phi_j - c_r - Delta_j, and pushes the
journal back with k_c max(delta_j, 0)^1.5 (Harris & Kotzalas; Sawalhi & Randall 2008).
A localised defect adds Delta_j to the ball over it, along the ball's path over its edges.

Numerics only: the geometry, the contact constant, the fault frequencies and the
compiled forces. model/packing.py reads the keys and fills the rows (model/slots.B).
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model import libm
from gear_vib_node.model.hashed_normal import normal_at
from gear_vib_node.model.randomness import CAGE_SLIP
from gear_vib_node.model.slots import B_TABLE, HOUSING, J_POS, J_VEL, LAG, MAX_BALLS, B

OUTER, INNER, BALL = 1, 2, 3  # the defect codes of B.DEFECT
TWO_PI = 2.0 * np.pi
# the ball supports' scratch (Workspace.supports): the bodies' applied forces (N: x1, y1,
# x2, y2) and reciprocal masses (1/kg), then per bearing the slip cache (slip_rate): one
# array passed where three were (a call passes each array's fields one by one)
FORCES, INV_MASSES, SLIP_CACHE = 0, 4, 6
SUPPORT_SCRATCH = SLIP_CACHE + 2 * 3


# cos and sin on [-pi/4, pi/4]: Taylor coefficients to x^16 and x^15, whose first terms
# left out (x^18 / 18!, x^17 / 17!) are below 5e-17 there
_COS = (1.0, -1 / 2, 1 / 24, -1 / 720, 1 / 40320, -1 / 3628800, 1 / 479001600,
        -1 / 87178291200, 1 / 20922789888000)
_SIN = (1.0, -1 / 6, 1 / 120, -1 / 5040, 1 / 362880, -1 / 39916800, 1 / 6227020800,
        -1 / 1307674368000)
HALF_PI = 0.5 * np.pi
# reciprocals: the kernels multiply, a division takes some 15 cycles on the hot path
INV_HALF_PI = 2.0 / np.pi
INV_TWO_PI = 0.5 / np.pi


@kernel(inline=True)
def cos_sin(a):
    """(cos a, sin a): by quadrant and two polynomials, to 2e-16 for |a| up to 1 rad and
    1e-16 of |a| beyond (the reduction's rounding), 2.5 times faster than the library's
    sincos in the right-hand side."""
    q = np.floor(a * INV_HALF_PI + 0.5)
    x = a - q * HALF_PI
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    # Estrin's scheme: the terms in pairs, four multiplications deep where Horner's chain
    # is eight; the cage's angle is on the critical path of every evaluation
    c = ((_COS[0] + _COS[1] * x2) + x4 * (_COS[2] + _COS[3] * x2)) + x8 * (
        ((_COS[4] + _COS[5] * x2) + x4 * (_COS[6] + _COS[7] * x2)) + x8 * _COS[8])
    s = x * (((_SIN[0] + _SIN[1] * x2) + x4 * (_SIN[2] + _SIN[3] * x2)) + x8 * (
        (_SIN[4] + _SIN[5] * x2) + x4 * (_SIN[6] + _SIN[7] * x2)))
    k = int(q - 4.0 * np.floor(q / 4.0))
    if k == 0:
        return c, s
    if k == 1:
        return -s, c
    if k == 2:
        return -c, -s
    return s, -c


@kernel(inline=True)
def _wrap(x):
    """x in [-pi, pi)."""
    return x - TWO_PI * np.floor((x + np.pi) * INV_TWO_PI)


@kernel(inline=True)
def _edge_drop(arc, half, depth, radius):
    """The drop (m) of a body of relative radius ``radius`` over a gap of half width
    ``half`` (m), at ``arc`` (m) from the gap's centre: it pivots on the entry edge, then
    on the exit edge (the nearer one), never deeper than ``depth``."""
    a = abs(arc)
    if a >= half:
        return 0.0
    e = min(half - a, radius)
    return min(depth, radius - np.sqrt(radius * radius - e * e))


@kernel(inline=True)
def defect_drop(cage, theta_s, b, k):
    """(ball, drop): the ball over the defect (-1 for none) and how far its contact
    opens (m), for cage angle ``cage`` and shaft angle ``theta_s`` (rad)."""
    kind = b[k, B.DEFECT]
    if kind == BALL:
        spin = b[k, B.SPIN] * (cage - b[k, B.PHI0]) + b[k, B.ANGLE]
        rb = b[k, B.RB]
        drop = (_edge_drop(_wrap(spin) * rb, b[k, B.HALF_W], b[k, B.DEPTH], b[k, B.RXO])
                + _edge_drop(_wrap(spin - np.pi) * rb, b[k, B.HALF_W], b[k, B.DEPTH], b[k, B.RXI]))
        return 0, drop
    where = b[k, B.ANGLE] + (theta_s if kind == INNER else 0.0)
    rel = _wrap(where - cage)
    j = int(np.floor(rel * b[k, B.INV_PITCH] + 0.5))
    off = rel - j * b[k, B.PITCH]
    if j < 0:
        j += int(b[k, B.Z])
    radius = b[k, B.RI] if kind == INNER else b[k, B.RO]
    rx = b[k, B.RXI] if kind == INNER else b[k, B.RXO]
    return j, _edge_drop(off * radius, b[k, B.HALF_W], b[k, B.DEPTH], rx)


@kernel(inline=True)
def _ball_sum(xc, yc, kc, cr, jd, drop, z, b, k):
    """(fxc, fyc) (N): the balls' contact forces summed in the cage's frame, the
    displacement (xc, yc) (m) given there; ball ``jd``'s contact opened by ``drop`` (m).

    Each ball's angle in the cage's frame is read from the row's table (B_TABLE): the
    balls are independent of each other, and the processor overlaps them; two partial
    sums, even and odd balls, halve the chain of additions. The balls out of contact skip
    their square root (which ball is in contact changes once per ball pass, so the branch
    predicts well)."""
    ax, ay, bx, by = 0.0, 0.0, 0.0, 0.0
    for j in range(0, z - 1, 2):
        cj, sj = b[k, B_TABLE + j], b[k, B_TABLE + MAX_BALLS + j]
        ck, sk = b[k, B_TABLE + j + 1], b[k, B_TABLE + MAX_BALLS + j + 1]
        dj = xc * cj + yc * sj - cr - (drop if j == jd else 0.0)
        dk = xc * ck + yc * sk - cr - (drop if j + 1 == jd else 0.0)
        if dj > 0.0:
            fj = kc * dj * np.sqrt(dj)
            ax += fj * cj
            ay += fj * sj
        if dk > 0.0:
            fk = kc * dk * np.sqrt(dk)
            bx += fk * ck
            by += fk * sk
    if z % 2 == 1:
        j = z - 1
        cj, sj = b[k, B_TABLE + j], b[k, B_TABLE + MAX_BALLS + j]
        dj = xc * cj + yc * sj - cr - (drop if j == jd else 0.0)
        if dj > 0.0:
            fj = kc * dj * np.sqrt(dj)
            ax += fj * cj
            ay += fj * sj
    return ax + bx, ay + by


@kernel(inline=True)
def ball_force(x, y, cage, theta_s, b, k):
    """(fx, fy) (N): the balls' force on the journal at (x, y) (m) from the housing's
    centre, summed over the balls in contact (the load zone).

    The displacement is turned into the cage's frame once, the balls summed there
    (``_ball_sum``) and the sum turned back. A healthy bearing takes the sum with no
    defect (ball -1, drop 0) as constants, which the compiler folds away: no test per
    ball against the defective one."""
    c, s = cos_sin(cage)
    xc = x * c + y * s  # the displacement in the cage's frame
    yc = y * c - x * s
    z = int(b[k, B.Z])
    if b[k, B.DEFECT] > 0.5:
        jd, drop = defect_drop(cage, theta_s, b, k)
        fxc, fyc = _ball_sum(xc, yc, b[k, B.KC], b[k, B.CR], jd, drop, z, b, k)
    else:
        fxc, fyc = _ball_sum(xc, yc, b[k, B.KC], b[k, B.CR], -1, 0.0, z, b, k)
    return -(fxc * c - fyc * s), -(fyc * c + fxc * s)


@kernel(inline=True)
def slip_rate(theta_s, omega_s, b, k, scratch):
    """d(lag)/dt (rad/s) of bearing k's cage: it runs at FTF omega_s (1 + eps), eps the
    relative slip, drawn per shaft revolution (counter-based, keyed by the revolution) and
    linear in the shaft's angle between revolutions. ``scratch`` holds from SLIP_CACHE,
    per bearing, the last revolution's index and its two draws: a pure function of the
    angle, cached."""
    sigma = b[k, B.SLIP]
    if sigma == 0.0:
        return 0.0
    rev = abs(theta_s) * INV_TWO_PI
    n = np.floor(rev)
    c = SLIP_CACHE + 3 * k
    if scratch[c] != n:
        scratch[c] = n
        scratch[c + 1] = normal_at(b[k, B.SEED], CAGE_SLIP, n)
        scratch[c + 2] = normal_at(b[k, B.SEED], CAGE_SLIP, n + 1.0)
    frac = rev - n
    eps = sigma * (scratch[c + 1] + frac * (scratch[c + 2] - scratch[c + 1]))
    return b[k, B.CAGE] * omega_s * eps


@kernel(inline=True)
def _body_rates(body, y, theta_s, omega_s, g, b, scratch, dydt, channels):
    """support_rates for one body (0 pinion, 1 gear), its shaft at angle ``theta_s``
    (rad) turning at ``omega_s`` (rad/s)."""
    i = 3 * body
    jx = J_POS + 2 * body
    jv = J_VEL + 2 * body
    kj = b[body, B.KJ]
    cs = b[body, B.CS]
    sx = kj * (y[i] - y[jx]) + cs * (y[7 + i] - y[jv])
    sy = kj * (y[i + 1] - y[jx + 1]) + cs * (y[8 + i] - y[jv + 1])
    cage = b[body, B.PHI0] + b[body, B.CAGE] * theta_s + y[LAG + body]
    fx, fy = ball_force(y[jx], y[jx + 1], cage, theta_s, b, body)
    inv_m = scratch[INV_MASSES + body]
    dydt[7 + i] = (scratch[FORCES + 2 * body] - sx) * inv_m
    dydt[8 + i] = (scratch[FORCES + 2 * body + 1] - sy) * inv_m - g
    dydt[jx] = y[jv]
    dydt[jx + 1] = y[jv + 1]
    dydt[jv] = (sx + fx - b[body, B.CB] * y[jv]) * b[body, B.INV_MJ]
    dydt[jv + 1] = (sy + fy - b[body, B.CB] * y[jv + 1]) * b[body, B.INV_MJ] - g
    dydt[LAG + body] = slip_rate(theta_s, omega_s, b, body, scratch)
    if channels and y.size > HOUSING:  # an output row: the force on the housing too
        y[HOUSING + 2 * body] = -fx + b[body, B.CB] * y[jv]
        y[HOUSING + 2 * body + 1] = -fy + b[body, B.CB] * y[jv + 1]


@kernel
def support_rates(y, th1, om1, th2, om2, g, b, scratch, dydt, channels):
    """The ``ball`` supports into dydt: per body (0 pinion, 1 gear) its lateral
    accelerations under the applied forces (``scratch`` from FORCES: x, y per body, N)
    less its shaft's, with its reciprocal mass (from INV_MASSES, 1/kg), its journal's
    rates and accelerations between the shaft and the balls, and its cage's lag rate.
    th1, om1: the pinion's angle (rad) and speed (rad/s); th2, om2: the gear's,
    clockwise. Compiled once and called. The two bodies are written out, not looped
    over: their chains of operations (the cage's angle, its cosine, the balls) are
    independent, and straight-line code lets the processor run them side by side (1.2x
    faster than the loop). Inlined, the ball loop is compiled again in each of the
    right-hand side's three inlined sites: a cold start compiled for 87 s against 54-67
    s called (59 s before the ball supports; a call per body, inlined: 139 s), and CI's
    suite took 7 min 16 s against 5 min 49 s. ``channels``: an output sample's
    evaluation, whose row y (wider than the state) also takes each bearing's force on
    the housing (model/slots.HOUSING)."""
    _body_rates(0, y, th1, om1, g, b, scratch, dydt, channels)
    _body_rates(1, y, -th2, -om2, g, b, scratch, dydt, channels)


def static_load(row: np.ndarray, force: np.ndarray, cage: float = 0.0,
                tol: float = 1e-9) -> np.ndarray:
    """The journal's displacement (m, (2,)) at which the balls carry ``force`` (N, (2,),
    the load pushing the journal), the cage at ``cage`` (rad), the shaft at 0: Newton's
    method from the Stribeck estimate."""
    f = np.asarray(force, dtype=float)
    mag = float(np.hypot(*f))
    if mag == 0.0:
        return np.zeros(2)
    z = row[B.Z]
    delta = (4.37 * mag / z / row[B.KC]) ** (2 / 3)  # Stribeck: the top ball's share
    u = f / mag * (delta + row[B.CR])
    for _ in range(100):
        r = _balls_force(u, cage, row) + f
        jac = _stiffness(u, cage, row)
        # least squares: with one ball in contact (a large clearance) the stiffness has
        # no tangential part, and the step along the load is the one that exists
        step = np.linalg.lstsq(jac, r, rcond=None)[0]
        u = u + step
        if np.max(np.abs(step)) < tol * 1e-3:
            return u
    raise ArithmeticError("the bearing's static load did not converge")


def _balls_force(u: np.ndarray, cage: float, row: np.ndarray) -> np.ndarray:
    """The balls' force on the journal at u (N, (2,)), healthy, in numpy: what
    ``ball_force`` computes, for the Python side (a compiled call from Python would
    compile the kernel once more, 10-20 s of a cold start)."""
    z = int(row[B.Z])
    a = cage + TWO_PI * np.arange(z) / z
    e = np.stack([libm.cos(a), libm.sin(a)])
    delta = np.clip(u @ e - row[B.CR], 0.0, None)
    return -(e * (row[B.KC] * libm.power(delta, 1.5))).sum(axis=1)


def _stiffness(u: np.ndarray, cage: float, row: np.ndarray) -> np.ndarray:
    """The balls' tangent stiffness at journal displacement u (N/m, 2 x 2)."""
    k = np.zeros((2, 2))
    z = int(row[B.Z])
    for j in range(z):
        a = cage + TWO_PI * j / z
        e = np.array([math.cos(a), math.sin(a)])
        delta = float(u @ e) - row[B.CR]
        if delta > 0.0:
            k += 1.5 * row[B.KC] * math.sqrt(delta) * np.outer(e, e)
    if not np.any(k):
        k = np.eye(2) * row[B.KC] * 1e-6
    return k


def stiffness_at(row: np.ndarray, force: np.ndarray) -> tuple[float, float]:
    """(secant, tangent) radial stiffness (N/m) of a bearing under ``force`` (N, (2,)),
    along the force."""
    cage = float(row[B.PHI0])
    u = static_load(row, force, cage)
    mag = float(np.hypot(*force))
    e = np.asarray(force) / mag
    secant = mag / float(u @ e)
    return secant, float(e @ _stiffness(u, cage, row) @ e)
