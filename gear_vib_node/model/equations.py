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

``pack`` turns validated Params into the flat arrays the kernels read; the I_* names are
the slots. Everything here is numerics: no ROS, no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.model.backlash import centre_backlash, fractal_profile, fractal_waves
from gear_vib_node.model.friction import bk_prefactor, line_friction
from gear_vib_node.model.geometry import Geometry, centre_geometry, involute
from gear_vib_node.model.jit import kernel
from gear_vib_node.model.stiffness import (
    MAX_LINES,
    contact_lines,
    iso6336_c_gamma_alpha,
    unit_stiffness,
)
from gear_vib_node.params import Params

GRAVITY = 9.80665  # m/s^2
N_STATE = 14
N_DOF = 7

# ---- slots of the packed parameter vector ------------------------------------------------
(
    I_R1B, I_R2B, I_RBSUM, I_CX0, I_CY0, I_D0, I_ALPHA_T, I_INV_AT, I_COS_AT, I_SIN_AT, I_COS_B0,
    I_SIN_B0, I_COSB, I_SINB, I_SIGNB, I_TAN_BB, I_COS_BB, I_PBT, I_WIDTH, I_SQ1O, I_SQ2O,
    I_Z1, I_RATIO, I_PRESENT, I_M1, I_M2, I_MU2, I_J1, I_J2, I_KXY, I_KZ, I_CXY1, I_CZ1,
    I_CXY2, I_CZ2, I_KU, I_CM, I_B0, I_RA, I_FRACTAL, I_FRICTION, I_NU0, I_BKPREF, I_VMIN,
    I_VEPS, I_MUMIN, I_MUMAX, I_G, I_OMEGA1, I_TH1REF, I_TREF, I_FLUCTW, I_T2, I_MEANK,
    N_PARAM,
) = range(55)

# ---- slots of the per-sample output vector (the channels, less t) -----------------------
OUTPUTS = (
    "dte_loa", "dte_oloa", "dte_loa_rate", "mesh_force", "friction_force", "mesh_stiffness",
    "backlash", "fractal_backlash", "contact_pairs", "mu", "drive_torque", "centre_distance",
    "pressure_angle", "acc_x1", "acc_y1", "acc_z1", "acc_x2", "acc_y2", "acc_z2",
    "acc_theta2",
)
(
    A_DTE, A_DTEO, A_DTE_RATE, A_FM, A_FF, A_KM, A_BT, A_BF, A_PAIRS, A_MU, A_TD, A_D,
    A_ALPHA, A_ACC,
) = range(14)
N_AUX = len(OUTPUTS)


def geometry_of(params: Params) -> Geometry:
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


def mean_mesh_stiffness(params: Params) -> float:
    """ISO 6336-1 Method B mean mesh stiffness c_gamma_alpha * L (N/m)."""
    geo = geometry_of(params)
    c = iso6336_c_gamma_alpha(geo, params["mesh.iso_cm"], params["mesh.iso_cr"],
                              params["mesh.iso_cb"])
    return c * 1e9 * geo.width


def series(k1: float, k2: float) -> float:
    """Series connection of two springs (N/m)."""
    return k1 * k2 / (k1 + k2)


def pack(params: Params, theta1_ref: float = 0.0, t_ref: float = 0.0) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """Params -> (p, fractal (2,K), speed harmonics (2,H)) arrays for the kernels.

    ``theta1_ref``/``t_ref`` anchor the prescribed pinion angle, theta1(t_ref) = theta1_ref,
    so that a live speed change keeps the mesh phase continuous.
    """
    geo = geometry_of(params)
    geo.check()
    p = np.zeros(N_PARAM)
    p[I_R1B], p[I_R2B] = geo.r1b, geo.r2b
    p[I_RBSUM] = geo.r1b + geo.r2b
    p[I_D0] = geo.d0
    p[I_CX0], p[I_CY0] = geo.d0 * math.cos(geo.beta0), geo.d0 * math.sin(geo.beta0)
    p[I_ALPHA_T] = geo.alpha_t
    p[I_INV_AT] = involute(geo.alpha_t)
    p[I_COS_AT], p[I_SIN_AT] = math.cos(geo.alpha_t), math.sin(geo.alpha_t)
    p[I_COS_B0], p[I_SIN_B0] = math.cos(geo.beta0), math.sin(geo.beta0)
    p[I_COSB], p[I_SINB] = math.cos(geo.beta), math.sin(geo.beta)
    p[I_SIGNB] = 1.0 if geo.beta > 0.0 else 0.0
    p[I_TAN_BB], p[I_COS_BB] = math.tan(geo.beta_b), math.cos(geo.beta_b)
    p[I_PBT] = geo.p_bt
    p[I_WIDTH] = geo.width
    p[I_SQ1O] = math.sqrt(geo.r1o**2 - geo.r1b**2)
    p[I_SQ2O] = math.sqrt(geo.r2o**2 - geo.r2b**2)
    p[I_Z1] = geo.z1
    p[I_RATIO] = geo.z1 / geo.z2
    p[I_PRESENT] = 1.0 if params["model.kind"] == "present" else 0.0
    m1, m2 = params["mass.pinion_kg"], params["mass.gear_kg"]
    j1 = params["mass.pinion_inertia_kgmm2"] * 1e-6
    j2 = params["mass.gear_inertia_kgmm2"] * 1e-6
    p[I_M1], p[I_M2], p[I_J1], p[I_J2] = m1, m2, j1, j2
    p[I_MU2] = j2 / geo.r2b**2
    kxy = series(params["supports.bearing_stiffness"], params["supports.shaft_stiffness_xy"])
    kz = params["supports.axial_stiffness"]
    xi_s = params["supports.damping_ratio"]
    p[I_KXY], p[I_KZ] = kxy, kz
    p[I_CXY1], p[I_CZ1] = 2 * xi_s * math.sqrt(m1 * kxy), 2 * xi_s * math.sqrt(m1 * kz)
    p[I_CXY2], p[I_CZ2] = 2 * xi_s * math.sqrt(m2 * kxy), 2 * xi_s * math.sqrt(m2 * kz)
    p[I_KU] = unit_stiffness(geo, params["mesh.iso_cm"], params["mesh.iso_cr"],
                             params["mesh.iso_cb"])
    p[I_CM] = 2 * params["mesh.damping_ratio"] * math.sqrt(
        mean_mesh_stiffness(params) * p[I_MU2])
    p[I_B0] = 0.5 * params["gear.backlash_um"] * 1e-6
    p[I_RA] = params["surface.ra_um"] * 1e-6
    p[I_FRACTAL] = 1.0 if params["model.fractal"] and params["surface.ra_um"] > 0 else 0.0
    p[I_FRICTION] = 1.0 if params["model.friction"] else 0.0
    p[I_NU0] = params["friction.viscosity_cp"]
    p[I_BKPREF] = bk_prefactor(params["surface.ra_um"])
    p[I_VMIN] = params["friction.min_sliding_speed"]
    p[I_VEPS] = params["friction.sign_speed"]
    p[I_MUMIN], p[I_MUMAX] = params["friction.mu_min"], params["friction.mu_max"]
    p[I_G] = GRAVITY if params["model.gravity"] else 0.0
    p[I_OMEGA1] = 2 * math.pi * params["operating.speed_rpm"] / 60.0
    p[I_TH1REF], p[I_TREF] = theta1_ref, t_ref
    p[I_FLUCTW] = 2 * math.pi * params["operating.speed_fluctuation_hz"]
    p[I_T2] = params["operating.pinion_torque"] * geo.z2 / geo.z1
    p[I_MEANK] = 1.0 if params["mesh.stiffness_model"] == "mean" else 0.0
    fr = np.vstack(fractal_waves(params["surface.fractal_dimension"],
                                 params["surface.fractal_gamma"], params["surface.fractal_ns"],
                                 params["surface.fractal_n_low"],
                                 params["surface.fractal_n_high"]))
    lam = list(params["operating.speed_fluctuation_amplitudes"])
    phi = list(params["operating.speed_fluctuation_phases"])[: len(lam)]
    phi += [0.0] * (len(lam) - len(phi))
    sp = np.array([lam, phi], dtype=np.float64).reshape(2, len(lam))
    return p, fr, sp


@kernel(inline=True)
def pinion_motion(t, p, sp):
    """Prescribed pinion angle (rad), speed (rad/s) and acceleration (rad/s^2) at t (s).

    theta1' = Omega1 (1 + sum_i lambda_i sin(i w tau + phi_i)), tau = t - t_ref, integrated
    in closed form so that theta1 never drifts.
    """
    om = p[I_OMEGA1]
    tau = t - p[I_TREF]
    th = p[I_TH1REF] + om * tau
    omd = om
    al = 0.0
    w = p[I_FLUCTW]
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
def evaluate(t, y, p, fr, sp, sig, wlo, whi, dydt, aux):
    """Right-hand side dy/dt at (t, y), and every output channel into ``aux``.

    ``sig``, ``wlo``, ``whi`` are scratch arrays (MAX_LINES) for the contact lines.
    """
    th1, om1, al1 = pinion_motion(t, p, sp)
    cosb = p[I_COSB]
    sinb = p[I_SINB]
    r2b = p[I_R2B]
    dx = y[0] - y[3]
    dy = y[1] - y[4]
    dz = y[2] - y[5]
    u2 = y[6]
    vdx = y[7] - y[10]
    vdy = y[8] - y[11]
    vdz = y[9] - y[12]
    v2 = y[13]
    present = p[I_PRESENT] > 0.5
    if present:
        d, ca, sa, cb, sb = centre_geometry(dx, dy, p[I_CX0], p[I_CY0], p[I_RBSUM])
        db_c, db_da, a_n = centre_backlash(ca, sa, p[I_COS_AT], p[I_SIN_AT], p[I_ALPHA_T],
                                           p[I_RBSUM], p[I_INV_AT])
    else:
        d, ca, sa, cb, sb = p[I_D0], p[I_COS_AT], p[I_SIN_AT], p[I_COS_B0], p[I_SIN_B0]
        db_c, db_da, a_n = 0.0, 0.0, p[I_ALPHA_T]

    s = 1.0
    dL, dO, gLx, gLy, gOx, gOy, ax, ay = mesh_projection(
        s, dx, dy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)
    if dL < 0.0:
        s = -1.0
        dL, dO, gLx, gLy, gOx, gOy, ax, ay = mesh_projection(
            s, dx, dy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)
    vL = gLx * vdx + gLy * vdy - sinb * vdz - cosb * v2
    vO = gOx * vdx + gOy * vdy + sinb * vdz

    # contact geometry on the base plane
    dist_t = d * sa  # T1T2, the line of action between the base tangent points
    z_act = p[I_SQ1O] + p[I_SQ2O] - dist_t
    width = p[I_WIDTH] + p[I_SIGNB] * dz if present else p[I_WIDTH]
    rho_a = dist_t - p[I_SQ2O]  # start of active contact, from the pinion's tangent point
    phase = th1 * p[I_Z1] / (2.0 * np.pi)
    n, ell = contact_lines(phase, z_act, width, p[I_PBT], p[I_TAN_BB], p[I_COS_BB],
                           sig, wlo, whi)
    if p[I_MEANK] > 0.5:  # the cycle-mean stiffness (static equilibrium, linear checks)
        ell = z_act * width / (p[I_PBT] * p[I_COS_BB])
    k_m = p[I_KU] * ell

    # backlash and its rate
    b = p[I_B0] + db_c * cosb
    bdot = db_da * (ax * vdx + ay * vdy) * cosb
    bf = 0.0
    if p[I_FRACTAL] > 0.5:
        S, dS = fractal_profile(phase, fr[0], fr[1])
        bf = p[I_RA] * S
        bdot += p[I_RA] * dS * om1 * p[I_Z1] / (2.0 * np.pi)
    b += bf

    # dead zone; the contact is unilateral: damping may not make it pull
    c_m = p[I_CM]
    if dL > b:
        fm = max(k_m * (dL - b) + c_m * (vL - bdot), 0.0)
    elif dL < -b:
        fm = min(k_m * (dL + b) + c_m * (vL + bdot), 0.0)
    else:
        fm = 0.0

    om2 = om1 * p[I_RATIO] + v2 / r2b
    ff = 0.0
    tf1 = 0.0
    tf2 = 0.0
    mu = 0.0
    if p[I_FRICTION] > 0.5 and fm != 0.0 and ell > 0.0:
        w_load = abs(fm) / ell
        log_load = np.log10(29.66 * w_load / p[I_NU0])
        ff, tf1, tf2, mu = line_friction(
            n, sig, wlo, whi, rho_a, p[I_TAN_BB], p[I_COS_BB], dist_t, om1, om2, vO,
            log_load, w_load, p[I_BKPREF], p[I_VMIN], p[I_VEPS], p[I_MUMIN], p[I_MUMAX])

    # generalised forces on the pinion (the gear's are opposite, but for u2)
    qx = -fm * gLx - ff * gOx
    qy = -fm * gLy - ff * gOy
    qz = (fm - ff) * sinb
    q2 = fm * cosb + (tf2 - p[I_T2]) / r2b - p[I_J2] * al1 * p[I_RATIO] / r2b
    m1 = p[I_M1]
    m2 = p[I_M2]
    kxy = p[I_KXY]
    kz = p[I_KZ]
    g = p[I_G]
    for i in range(7):
        dydt[i] = y[7 + i]
    dydt[7] = (qx - kxy * y[0] - p[I_CXY1] * y[7]) / m1
    dydt[8] = (qy - kxy * y[1] - p[I_CXY1] * y[8]) / m1 - g
    dydt[9] = (qz - kz * y[2] - p[I_CZ1] * y[9]) / m1
    dydt[10] = (-qx - kxy * y[3] - p[I_CXY2] * y[10]) / m2
    dydt[11] = (-qy - kxy * y[4] - p[I_CXY2] * y[11]) / m2 - g
    dydt[12] = (-qz - kz * y[5] - p[I_CZ2] * y[12]) / m2
    dydt[13] = q2 / p[I_MU2]

    aux[A_DTE] = dL
    aux[A_DTEO] = dO
    aux[A_DTE_RATE] = vL
    aux[A_FM] = fm
    aux[A_FF] = ff
    aux[A_KM] = k_m
    aux[A_BT] = b
    aux[A_BF] = bf
    aux[A_PAIRS] = n
    aux[A_MU] = mu
    aux[A_TD] = fm * p[I_R1B] * cosb + tf1 + p[I_J1] * al1
    aux[A_D] = d
    aux[A_ALPHA] = a_n
    for i in range(6):
        aux[A_ACC + i] = dydt[7 + i]
    aux[A_ACC + 6] = dydt[13] / r2b + al1 * p[I_RATIO]


def scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scratch arrays for the contact lines (one set per integrator)."""
    return np.zeros(MAX_LINES), np.zeros(MAX_LINES), np.zeros(MAX_LINES)
