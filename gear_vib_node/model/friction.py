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

from gear_vib_node.model.jit import kernel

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
def bk_log_load(w_load, nu0):
    """ln(BK_LOAD_CONSTANT W' / nu0): the load term of the logarithm (natural), W' in N/m,
    nu0 in cP; the same along every contact line of an instant."""
    return np.log(BK_LOAD_CONSTANT * w_load / nu0)


@kernel(inline=True)
def bk_mu(log_load, log_speeds, pref_e, mu_min, mu_max):
    """Benedict-Kelley mu, clamped to [mu_min, mu_max], from the load term ``log_load``
    (``bk_log_load``) and the speed term ``log_speeds`` = ln ``bk_speeds``; ``pref_e`` is
    the roughness prefactor times LOG10_E (the logarithms here are natural)."""
    mu = pref_e * (log_load - log_speeds)
    if mu < mu_min:
        return mu_min
    if mu > mu_max:
        return mu_max
    return mu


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


# quadrature points a call can hold: two pieces of two points on each line
MAX_POINTS_PER_LINE = 4
# rows of the points' scratch array
PT_LOG, PT_RHO, PT_VS, PT_DL, PT_WL, PT_LL, PT_SIGN = range(7)
N_PT_ROWS = 7


@kernel(inline=True)  # inside the right-hand side: a call costs ~10 ns
def line_friction(n, sig, w_lo, w_hi, rho_a, tan_bb, cos_bb, dist_t, om1, om2, vo,
                  w_mean, nu0, by_stiffness, share, log_load, w_load, pref, v_min, v_eps,
                  mu_min, mu_max, pts):
    """Friction on all contact lines (one tooth pair each).

    rho1 = rho_a + sigma + w tan(beta_b) is the distance from the pinion's base tangent
    point along the line of action (m), rho2 = dist_t - rho1; om1, om2 the pinion and gear
    speeds (rad/s, each positive in its own sense of rotation); vo the off-line-of-action
    vibration velocity (m/s).
    V_s = om1 rho1 - om2 rho2 + vo; V_r = om1 rho1 + om2 rho2.
    The load per unit length is W' = ``w_mean`` (N/m) on every line, or, ``by_stiffness``,
    W'_j = w_mean r_j with r_j = ``share[j]`` (``line_loads``); nu0 in cP. ``log_load``
    and ``w_load`` (per line) and ``pts`` (N_PT_ROWS x MAX_POINTS_PER_LINE per line) are
    scratch.

    In three passes: the points, their logarithms and signs, the sums. The logarithms
    and the signs' exponentials are calls of libm, which save every live floating-point
    register around them (all are the caller's); among the points' other work the calls
    spilled and reloaded a dozen values each, alone in their loop they keep nothing live.
    The sums run in the same order as in one pass, so the result is the same to the bit.
    Each point carries its line's load and the load's logarithm (``line_loads`` runs
    first), so that the sums read their rows in order: a line index stored as a float
    cost a conversion and two dependent loads per point.

    Returns (F_f, T_f1, T_f2, mu_mean): net friction force along the sliding direction (N),
    the friction moments on pinion and gear (N*m) and the length-averaged mu.
    """
    om_sum = om1 + om2
    om_diff = om1 - om2
    inv_cos = 1.0 / cos_bb
    # V_s = om_sum (rho1 - rho_star) is linear in rho1 and vanishes at rho_star;
    # V_r = om_diff rho1 + om2 dist_t
    rho_star = (om2 * dist_t - vo) / om_sum if om_sum > 0.0 else 0.0
    vr0 = om2 * dist_t
    len_tot = 0.0
    line_loads(n, bk_log_load(w_mean, nu0), w_mean, by_stiffness, share, log_load, w_load)
    k = 0
    for j in range(n):
        base = rho_a + sig[j]
        a = w_lo[j]
        b = w_hi[j]
        if tan_bb > 0.0:
            w_star = (rho_star - base) / tan_bb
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
                pts[PT_WL, k] = w_load[j]
                pts[PT_LL, k] = log_load[j]
                k += 1
    inv_eps = 1.0 / v_eps
    for i in range(k):
        pts[PT_LOG, i] = np.log(pts[PT_LOG, i])
        pts[PT_SIGN, i] = smooth_sign(pts[PT_VS, i], inv_eps)
    return friction_sums(k, pts, dist_t, len_tot, pref * LOG10_E, mu_min, mu_max)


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
def line_loads(n, log_mean, w_mean, by_stiffness, share, log_load, w_load):
    """Each line's W' (N/m) into ``w_load`` and its ``bk_log_load`` into ``log_load``:
    the mean's (``w_mean``, ``log_mean``) when the load is shared by length; W' r_j when
    by stiffness, whose logarithm ln W' + ln r_j takes the series of ``log_near_one``
    (r_j is near 1), so that an evaluation takes one logarithm of the load either way."""
    for j in range(n):
        if not by_stiffness:
            w_load[j] = w_mean
            log_load[j] = log_mean
            continue
        r = share[j]
        w_load[j] = w_mean * r
        log_load[j] = log_mean + log_near_one(r) if r > 0.0 else 0.0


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
def friction_sums(k, pts, dist_t, len_tot, pref_e, mu_min, mu_max):
    """The sums of ``line_friction`` over its ``k`` points, whose speed logarithms and
    signs are in ``pts``: (F_f, T_f1, T_f2, mu_mean), as it returns them."""
    f_tot = 0.0
    t1 = 0.0
    mu_len = 0.0
    for i in range(k):
        mu = bk_mu(pts[PT_LL, i], pts[PT_LOG, i], pref_e, mu_min, mu_max)
        dl = pts[PT_DL, i]
        fd = mu * pts[PT_WL, i] * pts[PT_SIGN, i] * dl
        f_tot += fd
        t1 += fd * pts[PT_RHO, i]
        mu_len += mu * dl
    # the moment arm about the gear is rho2 = dist_t - rho1 at every point
    t2 = dist_t * f_tot - t1
    mu_mean = mu_len / len_tot if len_tot > 0.0 else 0.0
    return f_tot, t1, t2, mu_mean
