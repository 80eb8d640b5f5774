"""The seven equations of motion, compiled: M q'' + C q' + K q = Q_mesh + Q_fric + Q_g + Q_load.

State ``y`` (14): q = [x1, y1, z1, x2, y2, z2, u2] and its rate, all in m and m/s, where
u2 = R2b * theta2_vib is the gear's vibratory rotation (its lead over the nominal
kinematic angle theta1*Z1/Z2) expressed as arc length on the base circle. Keeping u2 in
metres puts every coordinate on one error scale, and keeping only the vibratory part keeps
the state small for hours of streaming. The pinion's rotation is prescribed (Eq. 1).

The generalised forces come from the gradients of the relative displacements along the
line of action (delta_L) and off it (delta_O):
Q = -F_m grad(delta_L) - F_f grad(delta_O), plus the friction moment on the gear.
``mesh_projection`` is the one place those gradients are derived.

Everything here is numerics: no ROS, no I/O, no parameter keys (model/packing.py turns
a parameter set into the arrays read here).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.backlash import (
    centre_backlash,
    fractal_lookup,
)
from gear_vib_node.model.bearing import SLIP_CACHE, SUPPORT_SCRATCH, support_rates
from gear_vib_node.model.friction import (
    MAX_POINTS_PER_LINE,
    N_PT_ROWS,
    line_friction,
)
from gear_vib_node.model.geometry import centre_geometry
from gear_vib_node.model.pe_lines import (
    ENTRY,
    KLINE,
    N_LINE_ROWS,
    SIG,
    W_HI,
    W_LO,
    pe_lines,
    pe_lines_whole,
)
from gear_vib_node.model.slots import OUT, P
from gear_vib_node.model.stiffness import MAX_LINES, contact_lines


class Workspace(NamedTuple):
    """Scratch arrays of one integrator, one entry per tooth pair in the zone of action:
    line position, face span, stiffness, entry count, the pair's share of the mean load
    per length and that share's logarithm; and friction's quadrature points (``pts``,
    friction.N_PT_ROWS rows). ``lines`` holds the per-pair quantities the stiffness
    kernels find, one row each (pe_lines.SIG, W_LO, W_HI, KLINE, ENTRY): one
    array to pass to the called potential-energy kernels, not five. Kernels take its
    rows where they read them, and no field is a view of it: views would come apart in a
    pickle."""

    lines: np.ndarray
    log_share: np.ndarray
    share: np.ndarray
    pts: np.ndarray
    supports: np.ndarray


def workspace() -> Workspace:
    """A fresh Workspace (one per integrator: kernels write into it). ``supports`` is the
    ball supports' scratch (model/bearing.support_rates): the bodies' applied forces and
    reciprocal masses, then each cage's cached slip draws, whose revolution index starts
    at one no angle has."""
    supports = np.zeros(SUPPORT_SCRATCH)
    supports[SLIP_CACHE:SLIP_CACHE + 6:3] = -1.0
    return Workspace(np.zeros((N_LINE_ROWS, MAX_LINES)), np.zeros(MAX_LINES),
                     np.zeros(MAX_LINES),
                     np.zeros((N_PT_ROWS, MAX_POINTS_PER_LINE * MAX_LINES)), supports)


@kernel(inline=True)
def _segment(t, starts):
    """Index of the profile segment that holds t: the last start <= t (0 before all)."""
    k = starts.size - 1
    while k > 0 and t < starts[k]:
        k -= 1
    return k


@kernel(inline=True)
def pinion_motion(t, m):
    """Prescribed pinion angle (rad), speed (rad/s) and acceleration (rad/s^2) at t (s).

    theta1' = Omega(t) + Omega1 sum_i lambda_i sin(i w tau + phi_i), tau = t - t_ref, with
    Omega(t) = Omega1 or the piecewise-linear profile ``m.motion`` (constant before its
    first and after its last segment's start), integrated in closed form so that theta1
    never drifts; a ramp's acceleration is part of alpha1.
    """
    p = m.p
    sp = m.speed
    om = p[P.OMEGA1]
    tau = t - p[P.TREF]
    mo = m.motion
    if mo.shape[1] == 0:
        th = p[P.TH1REF] + om * tau
        omd = om
        al = 0.0
    else:
        k = _segment(t, mo[0])
        ts = t - mo[0, k]
        acc = mo[2, k] if ts >= 0.0 else 0.0
        th = mo[3, k] + mo[1, k] * ts + 0.5 * acc * ts * ts
        omd = mo[1, k] + acc * ts
        al = acc
    w = p[P.FLUCTW]
    for i in range(sp.shape[1]):
        lam = sp[0, i]
        ph = sp[1, i]
        iw = (i + 1) * w
        arg = iw * tau + ph
        th += om * lam / iw * (np.cos(ph) - np.cos(arg))
        omd += om * lam * np.sin(arg)
        al += om * lam * iw * np.cos(arg)
    return th, omd, al


@kernel(inline=True)
def load_torque(t, m):
    """The load torque on the gear (N*m) at t (s): T2, or its profile ``m.load``, plus the
    random load ``m.noise`` (linear between its samples, held beyond them)."""
    ld = m.load
    if ld.shape[1] == 0:
        torque = m.p[P.T2]
    else:
        k = _segment(t, ld[0])
        ts = t - ld[0, k]
        torque = ld[1, k] + (ld[2, k] * ts if ts > 0.0 else 0.0)
    nz = m.noise
    if nz.size > 0:
        x = t / m.p[P.NOISE_DT] - m.p[P.NOISE_T0]  # NOISE_T0: the window's first index
        if x <= 0.0:
            torque += nz[0]
        elif x >= nz.size - 1.0:
            torque += nz[nz.size - 1]
        else:
            i = int(x)
            torque += nz[i] + (x - i) * (nz[i + 1] - nz[i])
    return torque


@kernel(inline=True)
def mesh_projection(s, dx, dy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present):
    """delta_L, delta_O (m) and their gradients w.r.t. the relative centre shift (dx, dy).

    s = +1 on the drive flank (psi = a - b), -1 on the back flank (psi = a + b). The unit
    compression direction in the transverse plane is e = (-s sin psi, -cos psi): its radial
    part always pushes the centres apart; the sliding direction is o = (s cos psi, -sin psi)
    for the drive and (-cos psi, -sin psi) for the back flank, chosen so that the rolling
    part of the sliding speed is om1 rho1 - om2 rho2 on both.
    delta_L = [e.(dx, dy) - u2] cos(beta) - dz sin(beta)
    delta_O = [o.(dx, dy)] cos(beta) + dz sin(beta)
    Gradients w.r.t. dz and u2 are constants: dL/dz = -sin b, dL/du2 = -cos b, dO/dz = sin b.

    Returns (dL, dO, dL/ddx, dL/ddy, dO/ddx, dO/ddy, da/ddx, da/ddy), with a the working
    pressure angle (whose gradient feeds the backlash rate).
    """
    sin_psi = sa * cb - s * ca * sb
    cos_psi = ca * cb + s * sa * sb
    lxy = -s * dx * sin_psi - dy * cos_psi
    oxy = s * dx * cos_psi - dy * sin_psi
    dL = (lxy - u2) * cosb - dz * sinb
    dO = oxy * cosb + dz * sinb
    if present:
        # psi = a - s b with a = acos((R1b+R2b)/d), b = atan2(cy, cx)
        ax = ca * cb / (d * sa)
        ay = ca * sb / (d * sa)
        psi_x = ax + s * sb / d
        psi_y = ay - s * cb / d
    else:
        ax = 0.0
        ay = 0.0
        psi_x = 0.0
        psi_y = 0.0
    dlpsi = -s * dx * cos_psi + dy * sin_psi  # d(lxy)/dpsi
    dopsi = lxy  # d(oxy)/dpsi = -s dx sin psi - dy cos psi
    gLx = (-s * sin_psi + dlpsi * psi_x) * cosb
    gLy = (-cos_psi + dlpsi * psi_y) * cosb
    gOx = (s * cos_psi + dopsi * psi_x) * cosb
    gOy = (-sin_psi + dopsi * psi_y) * cosb
    return dL, dO, gLx, gLy, gOx, gOy, ax, ay


@kernel
def evaluate(t, y, m, ws, dydt, aux, channels=True):
    """Right-hand side dy/dt at (t, y), and every output channel into ``aux``: the entry
    for Python and for kernels outside the solver's loop (``rhs`` says what it computes)."""
    rhs(t, y, m, ws, dydt, aux, channels)


@kernel(inline=True)
def rhs(t, y, m, ws, dydt, aux, channels):
    """Right-hand side dy/dt at (t, y), and every output channel into ``aux``.

    ``m`` is the Packed parameter set, ``ws`` the integrator's Workspace. ``channels``
    False leaves ``aux`` alone: the solver's stages need the derivative only (the
    channels are taken at the output samples).

    Inlined where it is called in the solver's loop: a call passes every array of ``m``
    and ``ws`` field by field (some 200 arguments), which cost 40 ns an evaluation, a
    fifth of the right-hand side.
    """
    p = m.p
    th1, om1, al1 = pinion_motion(t, m)
    cosb = p[P.COSB]
    sinb = p[P.SINB]
    r2b = p[P.R2B]
    dx = y[0] - y[3]
    dy = y[1] - y[4]
    dz = y[2] - y[5]
    u2 = y[6]
    vdx = y[7] - y[10]
    vdy = y[8] - y[11]
    vdz = y[9] - y[12]
    v2 = y[13]
    present = p[P.PRESENT] > 0.5
    # the pitch circles' centres: the shafts', moved by any pitch offsets
    gx, gy, gvx, gvy = dx, dy, vdx, vdy
    ecc = p[P.ECC] > 0.5
    if ecc:
        ox, oy, ovx, ovy = pitch_offset(th1, om1, u2, v2, p)
        gx, gy, gvx, gvy = dx + ox, dy + oy, vdx + ovx, vdy + ovy
    if present:
        d, ca, sa, cb, sb = centre_geometry(gx, gy, p[P.CX0], p[P.CY0], p[P.RBSUM])
        db_c, db_da, a_n = centre_backlash(ca, sa, p[P.COS_AT], p[P.SIN_AT], p[P.ALPHA_T],
                                           p[P.RBSUM], p[P.INV_AT])
    else:
        d, ca, sa, cb, sb = p[P.D0], p[P.COS_AT], p[P.SIN_AT], p[P.COS_B0], p[P.SIN_B0]
        db_c, db_da, a_n = 0.0, 0.0, p[P.ALPHA_T]

    s = 1.0
    dL, dO, gLx, gLy, gOx, gOy, ax, ay = mesh_projection(
        s, gx, gy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)
    if dL < 0.0:
        s = -1.0
        dL, dO, gLx, gLy, gOx, gOy, ax, ay = mesh_projection(
            s, gx, gy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)
    vL = gLx * gvx + gLy * gvy - sinb * vdz - cosb * v2
    vO = gOx * gvx + gOy * gvy + sinb * vdz

    # backlash and its rate
    phase = th1 * p[P.Z1] / (2.0 * np.pi)
    b = p[P.B0] + db_c * cosb
    bdot = db_da * (ax * gvx + ay * gvy) * cosb
    bf = 0.0
    if p[P.FRACTAL] > 0.5:
        S, dS = fractal_lookup(phase, m.fractal)
        bf = p[P.RA] * S
        bdot += p[P.RA] * dS * om1 * p[P.Z1] / (2.0 * np.pi)
    b += bf

    # contact geometry on the base plane
    dist_t = d * sa  # T1T2, the line of action between the base tangent points
    z_act = p[P.SQ1O] + p[P.SQ2O] - dist_t
    width = p[P.WIDTH] + p[P.SIGNB] * dz if present else p[P.WIDTH]
    rho_a = dist_t - p[P.SQ2O]  # start of active contact, from the pinion's tangent point
    pe = p[P.PE] > 0.5
    gap = 0.0  # the flank gaps' part of the elastic force (N): faults only
    if pe:
        mt = m.mesh
        if p[P.PE_WHOLE] > 0.5:  # the healthy pair: the kernel with the arrays it reads
            n, k_m, ell = pe_lines_whole(
                phase, rho_a, p[P.SQ1O], width, p[P.PBT], p[P.TAN_BB], dist_t, mt.k,
                mt.grid, ws.lines)
        else:
            n, k_m, ell, gap = pe_lines(
                phase, rho_a, p[P.SQ1O], width, p[P.PBT], p[P.TAN_BB], dist_t,
                dL - b if s > 0.0 else -1.0, mt.k, mt.pair, mt.mode, mt.teeth, mt.flanks,
                mt.grid, ws.lines)
    else:
        n, ell = contact_lines(phase, z_act, width, p[P.PBT], p[P.INV_PBT], p[P.TAN_BB],
                               p[P.INV_TAN_BB], p[P.INV_COS_BB], ws.lines[SIG],
                               ws.lines[W_LO], ws.lines[W_HI], ws.lines[ENTRY])
        k_m = p[P.KU] * ell
    if p[P.MEANK] > 0.5:  # the cycle-mean stiffness (static equilibrium, linear checks)
        ell = z_act * width / (p[P.PBT] * p[P.COS_BB])
        k_m = p[P.KU] * ell
        gap = 0.0

    # dead zone; the contact is unilateral: damping may not make it pull
    c_m = p[P.CM]
    # every flank point apart: no flank, or missing material deeper than the compression
    if pe and k_m <= 0.0:
        fm = 0.0
    elif dL > b:
        fm = max(k_m * (dL - b) - gap + c_m * (vL - bdot), 0.0)
    elif dL < -b:
        fm = min(k_m * (dL + b) + c_m * (vL + bdot), 0.0)
    else:
        fm = 0.0

    om2 = om1 * p[P.RATIO] + v2 * p[P.INV_R2B]
    ff = 0.0
    tf1 = 0.0
    tf2 = 0.0
    mu = 0.0
    if p[P.FRICTION] > 0.5 and fm != 0.0 and ell > 0.0:
        inv_ell = 1.0 / ell
        # the pairs share the load by their secant stiffness (their tangent one for whole
        # flanks): F_j / F = k_j / sum k_j
        k_secant = k_m - gap / (dL - b) if gap > 0.0 else k_m
        by_stiffness = pe and p[P.MEANK] < 0.5
        if by_stiffness:
            stiffness_shares(n, ell, k_secant, p[P.COS_BB], ws)
        ff, tf1, tf2, mu = line_friction(
            n, ws.lines[SIG], ws.lines[W_LO], ws.lines[W_HI], rho_a, p[P.TAN_BB],
            p[P.INV_TAN_BB], p[P.INV_COS_BB], dist_t, om1, om2, vO, abs(fm) * inv_ell,
            p[P.LOAD_NU], by_stiffness, ws.share, ws.log_share, p[P.BKPREF], p[P.VMIN],
            p[P.INV_VEPS], p[P.MUMIN], p[P.MUMAX], ws.pts)

    # generalised forces on the pinion (the gear's are opposite, but for u2)
    qx = -fm * gLx - ff * gOx
    qy = -fm * gLy - ff * gOy
    qz = (fm - ff) * sinb
    q2 = fm * cosb + ((tf2 - load_torque(t, m)) - p[P.J2] * al1 * p[P.RATIO]) * p[P.INV_R2B]
    m1 = p[P.INV_M1]
    m2 = p[P.INV_M2]
    kxy = p[P.KXY]
    kz = p[P.KZ]
    g = p[P.G]
    for i in range(7):
        dydt[i] = y[7 + i]
    # the gear's share of the mesh forces, the bodies' rotating forces (unbalance) and
    # the coupling's force on the pinion (misalignment)
    qx1, qy1, qx2, qy2 = qx, qy, -qx, -qy
    if p[P.UNB] > 0.5:
        ux1, uy1, ux2, uy2 = rotating_forces(th1, om1, al1, u2, om2, p)
        qx1, qy1, qx2, qy2 = qx + ux1, qy + uy1, ux2 - qx, uy2 - qy
    if p[P.MIS] > 0.5:
        cx1, cy1 = coupling_force(th1, p)
        qx1, qy1 = qx1 + cx1, qy1 + cy1
    if p[P.BALL] > 0.5:  # each body on its journal, each journal on its balls
        th2 = th1 * p[P.RATIO] + u2 * p[P.INV_R2B]
        q = ws.supports
        q[0], q[1], q[2], q[3], q[4], q[5] = qx1, qy1, qx2, qy2, m1, m2
        support_rates(y, th1, om1, th2, om2, g, m.bearings, q, dydt, channels)
    else:
        dydt[7] = (qx1 - kxy * y[0] - p[P.CXY1] * y[7]) * m1
        dydt[8] = (qy1 - kxy * y[1] - p[P.CXY1] * y[8]) * m1 - g
        dydt[10] = (qx2 - kxy * y[3] - p[P.CXY2] * y[10]) * m2
        dydt[11] = (qy2 - kxy * y[4] - p[P.CXY2] * y[11]) * m2 - g
    dydt[9] = (qz - kz * y[2] - p[P.CZ1] * y[9]) * m1
    dydt[12] = (-qz - kz * y[5] - p[P.CZ2] * y[12]) * m2
    dydt[13] = q2 * p[P.INV_MEQ]
    if not channels:
        return

    # the transmission error at the shafts: what the contact's delta_L is less the offsets
    dte = dL
    dte_rate = vL
    if ecc:
        dte = mesh_projection(s, dx, dy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)[0]
        dte_rate = gLx * vdx + gLy * vdy - sinb * vdz - cosb * v2
    aux[OUT.DTE_LOA] = dte
    aux[OUT.DTE_OLOA] = dO
    aux[OUT.DTE_LOA_RATE] = dte_rate
    aux[OUT.MESH_FORCE] = fm
    aux[OUT.FRICTION_FORCE] = ff
    aux[OUT.MESH_STIFFNESS] = k_m
    aux[OUT.BACKLASH] = b
    aux[OUT.FRACTAL_BACKLASH] = bf
    aux[OUT.CONTACT_PAIRS] = n
    aux[OUT.MU] = mu
    aux[OUT.DRIVE_TORQUE] = fm * p[P.R1B] * cosb + tf1 + p[P.J1] * al1
    aux[OUT.CENTRE_DISTANCE] = d
    aux[OUT.PRESSURE_ANGLE] = a_n
    for i in range(6):
        aux[OUT.ACC_X1 + i] = dydt[7 + i]
    aux[OUT.ACC_THETA2] = dydt[13] / r2b + al1 * p[P.RATIO]
    aux[OUT.ANGLE_PINION] = th1
    aux[OUT.ANGLE_GEAR] = th1 * p[P.RATIO] + u2 / r2b
    aux[OUT.SPEED_PINION] = om1
    aux[OUT.SPEED_GEAR] = om2
    lead = leading_entry(n, ws.lines[ENTRY])
    aux[OUT.TOOTH_PINION] = tooth_index(lead, p[P.Z1]) if n > 0 else -1.0
    aux[OUT.TOOTH_GEAR] = tooth_index(lead, p[P.Z2]) if n > 0 else -1.0


@kernel(inline=True)
def pitch_offset(th1, om1, u2, v2, p):
    """(dx, dy, dvx, dvy) (m, m/s): how far the pitch offsets (model/damage.PitchOffset)
    move the pinion's pitch centre relative to the gear's, in the frame of the centres.
    The pinion's offset turns with it (counter-clockwise, from its tooth 0 at phi1); the
    gear's turns with the gear (clockwise, angle theta2 = theta1 Z1/Z2 + u2/R2b, from its
    tooth 0 at phi2)."""
    a1 = th1 + p[P.PHI1]
    th2 = th1 * p[P.RATIO] + u2 / p[P.R2B]
    om2 = om1 * p[P.RATIO] + v2 / p[P.R2B]
    a2 = p[P.PHI2] - th2
    e1, e2 = p[P.E1], p[P.E2]
    ox = e1 * np.cos(a1) - e2 * np.cos(a2)
    oy = e1 * np.sin(a1) - e2 * np.sin(a2)
    ovx = -e1 * om1 * np.sin(a1) - e2 * om2 * np.sin(a2)
    ovy = e1 * om1 * np.cos(a1) + e2 * om2 * np.cos(a2)
    return ox, oy, ovx, ovy


@kernel(inline=True)
def rotating_forces(th1, om1, al1, u2, om2, p):
    """(fx1, fy1, fx2, fy2) (N): the rotating forces (model/damage.RotatingForce) on the
    pinion's and the gear's centres. The pinion's mass turns with it, counter-clockwise
    from its tooth 0 at psi1; the gear's with the gear, clockwise (angle theta2 = theta1
    Z1/Z2 + u2/R2b) from its tooth 0 at psi2. The mass's position e(a) = (cos a, sin a)
    from the centre: the shaft's centre, the body's less U/M e, moves by M x'' = F - U e'',
    so the force on it is U a'^2 e - U a'' e_perp, e_perp = (-sin a, cos a): U w^2
    outwards and, while the body speeds up, U alpha against its turning. The gear's
    alpha is the nominal one (its vibration's is a step behind, and a part in 10^4 of
    U w^2 at the Table 2 pair's speeds)."""
    a1 = th1 + p[P.PSI1]
    th2 = th1 * p[P.RATIO] + u2 * p[P.INV_R2B]
    a2 = p[P.PSI2] - th2
    c1, s1, c2, s2 = np.cos(a1), np.sin(a1), np.cos(a2), np.sin(a2)
    r1, t1 = p[P.U1] * om1 * om1, p[P.U1] * al1
    al2 = al1 * p[P.RATIO]
    r2, t2 = p[P.U2] * om2 * om2, p[P.U2] * al2
    # the pinion: a' = w1, a'' = alpha1; the gear turns clockwise: a' = -w2, a'' = -alpha2
    return (r1 * c1 + t1 * s1, r1 * s1 - t1 * c1, r2 * c2 - t2 * s2, r2 * s2 + t2 * c2)


@kernel(inline=True)
def coupling_force(th1, p):
    """(fx1, fy1) (N): the coupling's force on the pinion's centre
    (model/damage.CouplingForce), A e^{i (2 theta1 - phase)} with (a, b) = A (cos phase,
    sin phase) in its slots: fx = a cos 2 theta1 + b sin 2 theta1, fy = a sin 2 theta1 -
    b cos 2 theta1. theta1 is the pinion's angle, speed fluctuation included."""
    c, s = np.cos(2.0 * th1), np.sin(2.0 * th1)
    a, b = p[P.MIS_A], p[P.MIS_B]
    return a * c + b * s, a * s - b * c


@kernel(inline=True)
def stiffness_shares(n, ell, k_m, cos_bb, ws):
    """How the pairs in contact share the load by stiffness, into ``ws.share``: pair j
    carries F k_j / k_m over its own length, uniformly along it (equal deflection), so
    its load per length is W' r_j, with W' = F / ell the contact-line model's and
    r_j = (k_j / len_j) / (k_m / ell) near 1 (friction.line_shares)."""
    per_length = ell / k_m if k_m > 0.0 else 0.0
    for j in range(n):
        ws.share[j] = (ws.lines[KLINE, j] * per_length * cos_bb
                       / (ws.lines[W_HI, j] - ws.lines[W_LO, j]))


@kernel(inline=True)
def leading_entry(n, entry):
    """The entry count of the pair that entered the zone first (the smallest)."""
    lead = 0.0
    for j in range(n):
        if j == 0 or entry[j] < lead:
            lead = entry[j]
    return lead


@kernel(inline=True)
def tooth_index(entry_count, z):
    """Tooth number (0 .. z-1) of entry count N on a gear of z teeth: N mod z."""
    return entry_count - z * np.floor(entry_count / z)
