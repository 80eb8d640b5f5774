"""Mesh stiffness: contact-line length on the base plane, scaled to ISO 6336-1 Method B.

The zone of action is the rectangle Z_act x L_n on the base plane. Contact lines cross it
inclined at the base helix angle beta_b, one line per tooth pair in contact, one
transverse base pitch p_bt apart. The mesh stiffness is k_u times the total length of the
lines inside the zone; k_u is fixed once so that the mean over a mesh cycle at nominal
geometry equals ISO 6336-1's c_gamma_alpha * L. The length is continuous (piecewise linear)
in time for a helical pair, which keeps the adaptive solver's steps long.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.geometry import Geometry

# ISO 6336-1:2019, Table 9 (Method B), q' in mm*um/N
ISO_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)

MAX_LINES = 16  # enough for eps_alpha + eps_beta up to ~14


def iso6336_c_gamma_alpha(
    geo: Geometry, cm: float = 0.8, cr: float = 1.0, cb: float = 0.975, x1: float = 0.0,
    x2: float = 0.0,
) -> float:
    """Mesh stiffness per unit face width c_gamma_alpha, in N/(mm*um), ISO 6336-1 Method B."""
    c = ISO_C
    cos_bb = math.cos(geo.beta_b)
    zn1 = geo.z1 / (cos_bb**2 * math.cos(geo.beta))
    zn2 = geo.z2 / (cos_bb**2 * math.cos(geo.beta))
    q = (c[0] + c[1] / zn1 + c[2] / zn2 + c[3] * x1 + c[4] * x1 / zn1 + c[5] * x2
         + c[6] * x2 / zn2 + c[7] * x1**2 + c[8] * x2**2)
    c_single = (1.0 / q) * cm * cr * cb * math.cos(geo.beta)
    eps = geo.eps_alpha
    c_ga = c_single * (0.75 * eps + 0.25)
    return 0.9 * c_ga if eps < 1.2 else c_ga


def mean_contact_length(z_act: float, width: float, p_bt: float, cos_bb: float) -> float:
    """Mean total contact-line length (m) over a mesh cycle: Z_act*L_n/(p_bt*cos beta_b)."""
    return z_act * width / (p_bt * cos_bb)


def unit_stiffness(geo: Geometry, cm: float, cr: float, cb: float) -> float:
    """k_u (N/m per m of contact line) giving ISO's mean mesh stiffness at nominal geometry."""
    k_mean = iso6336_c_gamma_alpha(geo, cm, cr, cb) * 1e9 * geo.width  # N/(mm*um) -> N/m^2
    ell = mean_contact_length(geo.path_of_contact(), geo.width, geo.p_bt, math.cos(geo.beta_b))
    return k_mean / ell


@kernel(inline=True)  # inside the right-hand side: a call costs ~10 ns
def contact_lines(phase, z_act, width, p_bt, inv_pbt, tan_bb, inv_tan_bb, inv_cos_bb, sig,
                  w_lo, w_hi, entry):
    """Contact lines inside the zone of action at mesh phase ``phase`` (cycles, any real).

    Line j meets the face w = 0 at transverse position sigma_j (m from the start of active
    contact) and runs to sigma_j + L_n tan(beta_b) at w = L_n. For each line in contact it
    fills ``sig`` (sigma_j, m), ``w_lo``/``w_hi`` (m, the face-width span inside the zone)
    and ``entry`` (the tooth pair's entry count N: its line is at sigma = (phase - N) p_bt,
    so tooth N enters the zone at phase N; model/potential_energy.py says how N names the
    teeth). ``inv_pbt``, ``inv_tan_bb`` and ``inv_cos_bb`` are 1/p_bt, 1/tan(beta_b) (0
    for a spur pair) and 1/cos(beta_b): the face span of a line waits on z_act, which
    moves with the centres, and a multiplication is a quarter of a division's latency.
    Returns (count, total_length_m).
    """
    frac = phase - np.floor(phase)
    span = width * tan_bb
    # the first candidate line starts just behind the zone's leading edge
    behind = np.ceil((span + frac * p_bt) * inv_pbt)
    sigma0 = frac * p_bt - behind * p_bt
    first = np.floor(phase) + behind  # the entry count of the first candidate line
    n = 0
    total = 0.0
    sigma = sigma0
    while sigma < z_act and n < w_lo.size:
        if tan_bb > 0.0:
            lo = max(0.0, -sigma * inv_tan_bb)
            hi = min(width, (z_act - sigma) * inv_tan_bb)
        elif 0.0 <= sigma < z_act:
            lo, hi = 0.0, width
        else:
            lo, hi = 0.0, 0.0
        if hi > lo:
            sig[n] = sigma
            w_lo[n] = lo
            w_hi[n] = hi
            entry[n] = first
            total += (hi - lo) * inv_cos_bb
            n += 1
        sigma += p_bt
        first -= 1.0
    return n, total
