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
def bk_mu(log_load, vs, vr, pref_e, v_min, mu_min, mu_max):
    """Benedict-Kelley mu at sliding speed vs and entraining speed vr (m/s).

    ``log_load`` is ``bk_log_load``, which is the same along all lines; ``pref_e`` is
    the roughness prefactor times LOG10_E (the logarithms here are natural).
    """
    avs = abs(vs)
    if avs < v_min:
        avs = v_min
    if vr < MIN_ENTRAINING_SPEED:
        vr = MIN_ENTRAINING_SPEED
    mu = pref_e * (log_load - np.log(avs * vr * vr))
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


@kernel(inline=True)  # inside the right-hand side: a call costs ~10 ns
def line_friction(n, sig, w_lo, w_hi, rho_a, tan_bb, cos_bb, dist_t, om1, om2, vo,
                  log_load, w_load, pref, v_min, v_eps, mu_min, mu_max):
    """Friction on all contact lines (one tooth pair each).

    rho1 = rho_a + sigma + w tan(beta_b) is the distance from the pinion's base tangent
    point along the line of action (m), rho2 = dist_t - rho1; om1, om2 the pinion and gear
    speeds (rad/s, each positive in its own sense of rotation); vo the off-line-of-action
    vibration velocity (m/s); ``w_load[j]`` the load per unit length W' on line j (N/m)
    and ``log_load[j]`` its ``bk_log_load``: the same on every line when the load is
    shared by length, each pair's own when it is shared by stiffness.
    V_s = om1 rho1 - om2 rho2 + vo; V_r = om1 rho1 + om2 rho2.

    Returns (F_f, T_f1, T_f2, mu_mean): net friction force along the sliding direction (N),
    the friction moments on pinion and gear (N*m) and the length-averaged mu.
    """
    f_tot = 0.0
    t1 = 0.0
    mu_len = 0.0
    len_tot = 0.0
    om_sum = om1 + om2
    om_diff = om1 - om2
    pref_e = pref * LOG10_E
    inv_cos = 1.0 / cos_bb
    inv_eps = 1.0 / v_eps
    # V_s = om_sum (rho1 - rho_star) is linear in rho1 and vanishes at rho_star;
    # V_r = om_diff rho1 + om2 dist_t
    rho_star = (om2 * dist_t - vo) / om_sum if om_sum > 0.0 else 0.0
    vr0 = om2 * dist_t
    for j in range(n):
        base = rho_a + sig[j]
        a = w_lo[j]
        b = w_hi[j]
        if tan_bb > 0.0:
            w_star = (rho_star - base) / tan_bb
            cut = min(max(w_star, a), b)
        else:
            cut = b
        ll = log_load[j]
        wl = w_load[j]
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
                vr = om_diff * rho1 + vr0
                mu = bk_mu(ll, vs, vr, pref_e, v_min, mu_min, mu_max)
                dl = _GW[g] * span * inv_cos
                fd = mu * wl * smooth_sign(vs, inv_eps) * dl
                f_tot += fd
                t1 += fd * rho1
                mu_len += mu * dl
    # the moment arm about the gear is rho2 = dist_t - rho1 at every point
    t2 = dist_t * f_tot - t1
    mu_mean = mu_len / len_tot if len_tot > 0.0 else 0.0
    return f_tot, t1, t2, mu_mean
