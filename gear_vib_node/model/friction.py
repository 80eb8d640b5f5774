"""Sliding friction on the contact lines: Benedict-Kelley coefficient, integrated per line.

mu = 0.0127 * 1.27/(1.27 - S) * log10(29.66 W' / (nu0 V_s V_r^2)), S = 1.1 Ra (um),
W' the load per unit contact length (N/m), nu0 in cP, V_s sliding and V_r entraining
speed (m/s), after He, Gunda & Singh (2007).

Regularisation at the pitch point (V_s -> 0 sends the logarithm to infinity):
1. |V_s| is floored at ``friction.min_sliding_speed`` inside the logarithm;
2. mu is clamped to [mu_min, mu_max];
3. the direction is tanh(V_s / v_eps) instead of sign(V_s).
Each contact line is integrated in two pieces, split where V_s = 0 (the instantaneous
pitch point, shifted by the vibration velocity), with 2-point Gauss-Legendre on each.
All three steps and the split keep the friction force continuous in time, which the
adaptive solver needs; the split makes the quadrature exact in the sign, so v_eps only
matters for a spur pair, whose contact line has no extent along the path.
"""

from __future__ import annotations

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.vector_math import log_in_place

# 2-point Gauss-Legendre on [0, 1]: exact for cubics; mu is a logarithm of a linear
# function of rho1 on each piece, so two points carry it to ~1e-3 of the friction force
_GX = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])
_GW = np.array([0.5, 0.5])

# the constant of the SI form of Benedict-Kelley: mu ~ log10(BK_LOAD_CONSTANT W'/(nu0 Vs Vr^2))
BK_LOAD_CONSTANT = 29.66
# the kernels take natural logarithms and scale once: np.log costs half of np.log10
LOG10_E = 0.4342944819032518  # 1 / ln(10)
# the entraining speed is floored in the logarithm as the sliding speed is: at the instant
# of start-up both rolling speeds vanish, and mu (clamped anyway) must stay finite (m/s)
MIN_ENTRAINING_SPEED = 1e-3


def bk_prefactor(ra_um: float) -> float:
    """0.0127 * 1.27 / (1.27 - 1.1 Ra): the roughness factor of Benedict-Kelley."""
    return 0.0127 * 1.27 / (1.27 - 1.1 * ra_um)


@kernel(inline=True)
def smooth_sign(v, inv_eps):
    """tanh(v / v_eps), given inv_eps = 1 / v_eps (a product, not a division per point);
    exactly +-1 beyond 20 v_eps, where tanh rounds to it anyway.

    As (1 - e) / (1 + e) with e = exp(-2 |x|), within 2.2e-16 of np.tanh: a third of
    its cost (np.tanh goes through expm1), and friction takes one per quadrature point
    near the pitch point.
    """
    x = v * inv_eps
    if x > 20.0:
        return 1.0
    if x < -20.0:
        return -1.0
    e = np.exp(-2.0 * abs(x))
    r = (1.0 - e) / (1.0 + e)
    return r if x >= 0.0 else -r


# quadrature points a call can hold: two pieces of two points on each line (a multiple of
# 4: vector_math takes their logarithms four at a time)
MAX_POINTS_PER_LINE = 4
# rows of the points' scratch array
PT_LOG, PT_RHO, PT_VS, PT_DL, PT_SHARE, PT_LOG_SHARE, PT_SIGN = range(7)
N_PT_ROWS = 7
# ln r_j of a pair that carries no load: its mu is mu_min, as the logarithm's -inf gives
UNLOADED_LOG = -1e300


@kernel(inline=True)  # inside the right-hand side: a call costs ~10 ns
def line_friction(n, sig, w_lo, w_hi, rho_a, tan_bb, inv_tan_bb, inv_cos, dist_t, om1,
                  om2, vo, w_mean, load_nu, by_stiffness, share, log_share, pref, v_min,
                  inv_eps, mu_min, mu_max, pts):
    """Friction on all contact lines (one tooth pair each).

    rho1 = rho_a + sigma + w tan(beta_b) is the distance from the pinion's base tangent
    point along the line of action (m), rho2 = dist_t - rho1; om1, om2 the pinion and gear
    speeds (rad/s, each positive in its own sense of rotation); vo the off-line-of-action
    vibration velocity (m/s). ``inv_tan_bb`` is 1 / tan(beta_b) (0 for a spur pair) and
    ``inv_cos`` 1 / cos(beta_b).
    V_s = om1 rho1 - om2 rho2 + vo; V_r = om1 rho1 + om2 rho2.
    The load per unit length is W' = ``w_mean`` (N/m) on every line, or, ``by_stiffness``,
    W'_j = w_mean r_j with r_j = ``share[j]`` (equations.stiffness_shares); ``load_nu``
    is BK_LOAD_CONSTANT / nu0 (1/cP), ``inv_eps`` 1 / v_eps (s/m). ``log_share`` (per
    line) and ``pts`` (N_PT_ROWS x MAX_POINTS_PER_LINE per line) are scratch.

    mu at a point is c - e_i: c = pref log10(BK_LOAD_CONSTANT w_mean / nu0), the same on
    every line, and e_i = pref log10(|V_s| V_r^2 / r_j), which the mesh force does not
    enter. The sums of e_i and of the points' weights are taken first (``point_sums``),
    and the force is then a few operations on c, unless a point's mu is clamped: the
    mesh force's chain of dependent operations, which every evaluation waits on, meets
    no loop over the points.

    In three passes: the points, their logarithms and signs, the sums. The logarithms
    (four at a time: vector_math.log_in_place) and the signs' exponentials are calls of
    glibc, which save every live floating-point register around them (all are the
    caller's); among the points' other work the calls spilled and reloaded a dozen values
    each, alone in their loop they keep nothing live.
    Each point carries its line's share and the share's logarithm (``line_shares`` runs
    first), so that the sums read their rows in order.

    Returns (F_f, T_f1, T_f2, mu_mean): net friction force along the sliding direction (N),
    the friction moments on pinion and gear (N*m) and the length-averaged mu.
    """
    om_sum = om1 + om2
    om_diff = om1 - om2
    # V_s = om_sum (rho1 - rho_star) is linear in rho1 and vanishes at rho_star;
    # V_r = om_diff rho1 + om2 dist_t
    rho_star = (om2 * dist_t - vo) / om_sum if om_sum > 0.0 else 0.0
    vr0 = om2 * dist_t
    len_tot = 0.0
    line_shares(n, by_stiffness, share, log_share)
    k = 0
    for j in range(n):
        base = rho_a + sig[j]
        a = w_lo[j]
        b = w_hi[j]
        if tan_bb > 0.0:
            w_star = (rho_star - base) * inv_tan_bb
            cut = min(max(w_star, a), b)
        else:
            cut = b
        len_tot += (b - a) * inv_cos
        for piece in range(2):
            lo = a if piece == 0 else cut
            hi = cut if piece == 0 else b
            span = hi - lo
            if span <= 0.0:
                continue
            for g in range(_GX.size):
                rho1 = base + (lo + _GX[g] * span) * tan_bb
                vs = om_sum * (rho1 - rho_star)
                pts[PT_LOG, k] = bk_speeds(vs, om_diff * rho1 + vr0, v_min)
                pts[PT_RHO, k] = rho1
                pts[PT_VS, k] = vs
                pts[PT_DL, k] = _GW[g] * span * inv_cos
                pts[PT_SHARE, k] = share[j]
                pts[PT_LOG_SHARE, k] = log_share[j]
                k += 1
    log_in_place(pts[PT_LOG], k)
    for i in range(k):
        pts[PT_SIGN, i] = smooth_sign(pts[PT_VS, i], inv_eps)
    pref_e = pref * LOG10_E
    sa, sea, sar, sear, sedl, e_lo, e_hi = point_sums(k, pts, pref_e)
    c = pref_e * np.log(w_mean * load_nu)
    if c - e_hi >= mu_min and c - e_lo <= mu_max:  # no point's mu clamped
        f_tot = w_mean * (c * sa - sea)
        t1 = w_mean * (c * sar - sear)
        mu_len = c * len_tot - sedl
    else:
        f_tot, t1, mu_len = clamped_sums(k, pts, c, w_mean, pref_e, mu_min, mu_max)
    # the moment arm about the gear is rho2 = dist_t - rho1 at every point
    t2 = dist_t * f_tot - t1
    mu_mean = mu_len / len_tot if len_tot > 0.0 else 0.0
    return f_tot, t1, t2, mu_mean


@kernel(inline=True)
def bk_speeds(vs, vr, v_min):
    """|V_s| V_r^2 with both speeds floored (m^3/s^3): the argument of the speed term of
    the Benedict-Kelley logarithm."""
    avs = abs(vs)
    if avs < v_min:
        avs = v_min
    if vr < MIN_ENTRAINING_SPEED:
        vr = MIN_ENTRAINING_SPEED
    return avs * vr * vr


@kernel(inline=True)
def line_shares(n, by_stiffness, share, log_share):
    """Each line's share r_j of the mean load per length into ``share`` (1 when the load
    is shared by length) and ln r_j into ``log_share``, by the series of ``log_near_one``
    (r_j is near 1, so that an evaluation takes one logarithm of the load either way);
    UNLOADED_LOG for a line that carries nothing."""
    for j in range(n):
        if not by_stiffness:
            share[j] = 1.0
            log_share[j] = 0.0
            continue
        r = share[j]
        log_share[j] = log_near_one(r) if r > 0.0 else UNLOADED_LOG


@kernel(inline=True)
def log_near_one(r):
    """ln(r) for r > 0: 2 atanh(u) with u = (r - 1)/(r + 1) by its series where |u| < 0.1
    (five terms: exact to 1e-12), np.log elsewhere."""
    u = (r - 1.0) / (r + 1.0)
    if abs(u) >= 0.1:
        return np.log(r)
    u2 = u * u
    return 2.0 * u * (1.0 + u2 * (1.0 / 3.0 + u2 * (0.2 + u2 * (1.0 / 7.0 + u2 / 9.0))))


@kernel(inline=True)
def point_terms(pts, i, pref_e):
    """Point i's e_i = pref_e (ln(|V_s| V_r^2) - ln r_j), so that mu = c - e_i, and its
    weight a_i = r_j sign_i dl_i (m), so that its friction force is mu W' a_i."""
    e = pref_e * (pts[PT_LOG, i] - pts[PT_LOG_SHARE, i])
    return e, pts[PT_SHARE, i] * pts[PT_SIGN, i] * pts[PT_DL, i]


@kernel(inline=True)
def point_sums(k, pts, pref_e):
    """The sums over the ``k`` points that the mesh force does not enter: with the
    weight a_i = r_j sign_i dl_i (dl_i the point's length, m) and e_i = pref_e (ln(|V_s|
    V_r^2) - ln r_j): sum a_i, sum e_i a_i, sum a_i rho1_i, sum e_i a_i rho1_i,
    sum e_i dl_i, and the least and greatest e_i. Then F_f = W' (c sum a - sum e a), and
    so on, for mu = c - e_i at every point."""
    sa = 0.0
    sea = 0.0
    sar = 0.0
    sear = 0.0
    sedl = 0.0
    e_lo = np.inf
    e_hi = -np.inf
    for i in range(k):
        e, a = point_terms(pts, i, pref_e)
        dl = pts[PT_DL, i]
        ar = a * pts[PT_RHO, i]
        sa += a
        sea += e * a
        sar += ar
        sear += e * ar
        sedl += e * dl
        e_lo = min(e_lo, e)
        e_hi = max(e_hi, e)
    return sa, sea, sar, sear, sedl, e_lo, e_hi


@kernel(inline=True)
def clamped_sums(k, pts, c, w_mean, pref_e, mu_min, mu_max):
    """(F_f, T_f1, sum mu dl) point by point, mu = c - e_i clamped to [mu_min, mu_max]:
    where some point's is (next to the pitch point, or an unloaded pair)."""
    f_tot = 0.0
    t1 = 0.0
    mu_len = 0.0
    for i in range(k):
        e, a = point_terms(pts, i, pref_e)
        mu = min(max(c - e, mu_min), mu_max)
        fd = mu * w_mean * a
        f_tot += fd
        t1 += fd * pts[PT_RHO, i]
        mu_len += mu * pts[PT_DL, i]
    return f_tot, t1, mu_len
