"""The potential-energy stiffness's compiled side: which tooth pairs are in contact at a
mesh phase, and their stiffness, read from the tables of model/pe_tables.py (whose
docstring gives the method and the tooth identity).

A pair of whole teeth alike across the face reads the integral table at both ends of its
line; teeth with a profile deviation alike across the face go by the interval where the
deviation is below the compression; a pair whose teeth differ across the face is
integrated slice by slice, less what missing flank material takes. Which fault made a
tooth so is not known here (model/damage.py).
"""

from __future__ import annotations

import numpy as np

from gear_vib_node.jit import kernel

PLAIN, SLICED, GAPPED, DEVIATED = 0, 1, 2, 3  # the modes of MeshTables.mode
KU, KCUM, KMOM = 0, 1, 2  # the quantities of MeshTables.k
COVER, DEPTH = 0, 1  # the quantities of MeshTables.flanks
GRID_SIZE = 18
# Rows of the lines array pe_lines fills, one column per tooth pair in contact (the
# integrator's Workspace.lines): rho1 of the line at w = 0 less the zone's start (m), its
# face range (m), its secant stiffness (N/m) and its entry count
SIG, W_LO, W_HI, KLINE, ENTRY = range(5)
N_LINE_ROWS = 5


@kernel(inline=True)
def _row(D, grid):
    """(row j, weight fy) of T1T2 = D in the tables' D grid, clamped."""
    yv = (D - grid[3]) * grid[4]
    n_d = int(grid[5])
    if yv < 0.0:
        yv = 0.0
    elif yv > n_d - 1.0:
        yv = n_d - 1.0
    j = min(int(yv), n_d - 2)
    return j, yv - j


@kernel(inline=True)
def _lookup(k, q, t, x, j, fy, n_rho):
    """Quantity ``q`` (KU, KCUM, KMOM) of table ``t`` at grid coordinate
    x = (rho - rho0) / drho, between D rows j and j + 1 with weight fy: bilinear, clamped
    to the grid."""
    if x < 0.0:
        x = 0.0
    elif x > n_rho - 1.0:
        x = n_rho - 1.0
    i = min(int(x), n_rho - 2)
    fx = x - i
    a = k[q, t, j, i] + fx * (k[q, t, j, i + 1] - k[q, t, j, i])
    b = k[q, t, j + 1, i] + fx * (k[q, t, j + 1, i + 1] - k[q, t, j + 1, i])
    return a + fy * (b - a)


@kernel(inline=True)
def _wrap(n, z):
    """n mod z for a whole number n of either sign (0 .. z-1), in floating point: an
    integer modulo can raise (division by zero), and an exception path costs reference
    counting (see pe_lines)."""
    return int(n - z * np.floor(n / z))


@kernel(inline=True)
def _gap_at(flanks, gear, prof, sl, roll, r0, inv_dr, n_roll):
    """(cover share, depth m) of a profile's flank on ``gear`` (0 pinion, 1 gear) at roll
    distance ``roll``, slice sl."""
    x = (roll - r0) * inv_dr
    if x < 0.0:
        x = 0.0
    elif x > n_roll - 1.0:
        x = n_roll - 1.0
    i = min(int(x), n_roll - 2)
    f = x - i
    cover = flanks[gear, COVER]
    depth = flanks[gear, DEPTH]
    c = cover[prof, sl, i] + f * (cover[prof, sl, i + 1] - cover[prof, sl, i])
    d = depth[prof, sl, i] + f * (depth[prof, sl, i + 1] - depth[prof, sl, i])
    return c, d


@kernel(inline=True)
def _flank(k_u, delta, c1, e1, c2, e2):
    """(tangent stiffness, gap term k_u e) per unit length at a point whose flanks miss
    material over shares c1, c2 at depths e1, e2: the four combinations of the two
    flanks, each in contact where its missing depth is below the compression delta."""
    k = 0.0
    g = 0.0
    for a in range(2):
        wa = c1 if a else 1.0 - c1
        ea = e1 if a else 0.0
        for b in range(2):
            w = wa * (c2 if b else 1.0 - c2)
            e = ea + (e2 if b else 0.0)
            if w > 0.0 and delta > e:
                k += w * k_u
                g += w * k_u * e
    return k, g


# 2-point Gauss-Legendre on [0, 1], for the slices of a pair with flank gaps
_G1 = 0.5 - 0.5 / np.sqrt(3.0)
_G2 = 0.5 + 0.5 / np.sqrt(3.0)


@kernel
def _sliced_line(s0, lo, hi, tan_bb, width, D, delta, gapped, t, p1, p2, k, flanks, grid):
    """(tangent stiffness N/m, gap term N) of one pair whose teeth differ across the face:
    slice by slice, exactly (the integral table of each slice's own k_u), less what the
    flanks' missing material takes, by 2-point Gauss on each slice: so a line clear of
    the damage is exactly the whole flank's."""
    j, fy = _row(D, grid)
    x0 = grid[0]
    inv_dx = grid[1]
    n_rho = int(grid[2])
    slices = int(grid[7])
    n_roll = int(grid[12])
    dw = width / slices
    k_tot = 0.0
    g_tot = 0.0
    for sl in range(slices):
        a = max(lo, sl * dw)
        b = min(hi, (sl + 1) * dw)
        if b <= a:
            continue
        if tan_bb > 0.0:
            xa = (s0 + a * tan_bb - x0) * inv_dx
            xb = (s0 + b * tan_bb - x0) * inv_dx
            whole = (_lookup(k, KCUM, t + sl, xb, j, fy, n_rho)
                     - _lookup(k, KCUM, t + sl, xa, j, fy, n_rho)) / tan_bb
        else:
            whole = _lookup(k, KU, t + sl, (s0 - x0) * inv_dx, j, fy, n_rho) * (b - a)
        if not gapped:
            k_tot += whole
            continue
        lost = 0.0
        for g in range(2):
            w = a + (_G1 if g == 0 else _G2) * (b - a)
            rho1 = s0 + w * tan_bb
            k_u = _lookup(k, KU, t + sl, (rho1 - x0) * inv_dx, j, fy, n_rho)
            c1, e1 = _gap_at(flanks, 0, p1, sl, rho1, grid[8], grid[9], n_roll)
            c2, e2 = _gap_at(flanks, 1, p2, sl, D - rho1, grid[10], grid[11], n_roll)
            kf, gg = _flank(k_u, delta, c1, e1, c2, e2)
            lost += 0.5 * (b - a) * (k_u - kf)
            g_tot += 0.5 * (b - a) * gg
        k_tot += max(whole - lost, 0.0)
    return k_tot, g_tot


@kernel(inline=True)
def _deviation_at(rho1, D, grid):
    """The profile deviation (m) alike on every tooth at the contact point rho1 (m)."""
    centre = grid[14] if grid[13] == 1.0 else D - grid[14]
    return grid[15] * abs(rho1 - centre)


@kernel
def _deviated_line(ra, rb, inv_tan, D, delta, t, k, grid, j, fy):
    """(tangent stiffness N/m, gap term N) of a helical line from rho1 = ra to rb on
    teeth with a profile deviation alike across the face: the deviation
    e = c |rho1 - rho_c| is below the compression on one interval around its centre
    rho_c, so both integrals are exact, of k_u and of k_u rho1 over it (the back flank,
    delta <= 0, is whole)."""
    x0 = grid[0]
    inv_dx = grid[1]
    n_rho = int(grid[2])
    c = grid[15]
    centre = grid[14] if grid[13] == 1.0 else D - grid[14]
    if delta > 0.0:
        ra = max(ra, centre - delta / c)
        rb = min(rb, centre + delta / c)
    if rb <= ra:
        return 0.0, 0.0
    k_a = _lookup(k, KCUM, t, (ra - x0) * inv_dx, j, fy, n_rho)
    k_b = _lookup(k, KCUM, t, (rb - x0) * inv_dx, j, fy, n_rho)
    if delta <= 0.0:
        return (k_b - k_a) * inv_tan, 0.0
    mid = min(max(centre, ra), rb)
    k_m = _lookup(k, KCUM, t, (mid - x0) * inv_dx, j, fy, n_rho)
    m_a = _lookup(k, KMOM, t, (ra - x0) * inv_dx, j, fy, n_rho)
    m_m = _lookup(k, KMOM, t, (mid - x0) * inv_dx, j, fy, n_rho)
    m_b = _lookup(k, KMOM, t, (rb - x0) * inv_dx, j, fy, n_rho)
    left = centre * (k_m - k_a) - (m_m - m_a)
    right = (m_b - m_m) - centre * (k_b - k_m)
    return (k_b - k_a) * inv_tan, c * (left + right) * inv_tan


@kernel(inline=True)
def _line_counts(phase, rho_lo, rho_hi, width, p_bt, tan_bb, rho_a0):
    """The entry counts N of the pairs that may be in contact at ``phase``: the helical
    loop runs over [n_first, helical_end), the spur loop over [n_first, spur_end) (one of
    the two runs no pass)."""
    span = width * tan_bb
    n_first = int(np.ceil(phase - (rho_hi - rho_a0) / p_bt))
    n_last = int(np.floor(phase - (rho_lo - rho_a0 - span) / p_bt))
    spur = tan_bb <= 0.0
    return n_first, n_first if spur else n_last + 1, n_last + 1 if spur else n_first


@kernel(inline=True)
def _keep_line(n, lines, s0, rho_lo, lo, hi, k, g, delta, big_n):
    """Store pair n's line: its start, face range, secant stiffness and entry count."""
    lines[SIG, n] = s0 - rho_lo
    lines[W_LO, n] = lo
    lines[W_HI, n] = hi
    lines[KLINE, n] = k - g / delta if g > 0.0 else k
    lines[ENTRY, n] = big_n


@kernel
def pe_lines_whole(phase, rho_lo, rho_hi, width, p_bt, tan_bb, D, k_tab, grid, lines):
    """``pe_lines`` for teeth that are all alike and whole (one table, no flank gaps):
    the healthy pair, on the hot path with only the arrays it reads. Returns (pairs,
    stiffness N/m, contact-line length m)."""
    rho_a0 = grid[6]
    n_first, helical_end, spur_end = _line_counts(phase, rho_lo, rho_hi, width, p_bt,
                                                  tan_bb, rho_a0)
    j, fy = _row(D, grid)
    x0 = grid[0]
    inv_dx = grid[1]
    n_rho = int(grid[2])
    inv_tan = 1.0 / tan_bb if tan_bb > 0.0 else 0.0
    inv_cos_bb = np.sqrt(1.0 + tan_bb * tan_bb)
    n_max = lines.shape[1]
    n = 0
    total = 0.0
    length = 0.0
    for big_n in range(n_first, helical_end):
        s0 = rho_a0 + (phase - big_n) * p_bt  # rho1 of the line at w = 0
        lo = max(0.0, (rho_lo - s0) * inv_tan)
        hi = min(width, (rho_hi - s0) * inv_tan)
        if hi <= lo or n >= n_max:
            continue
        xa = (s0 + lo * tan_bb - x0) * inv_dx
        xb = (s0 + hi * tan_bb - x0) * inv_dx
        k = (_lookup(k_tab, KCUM, 0, xb, j, fy, n_rho)
             - _lookup(k_tab, KCUM, 0, xa, j, fy, n_rho)) * inv_tan
        _keep_line(n, lines, s0, rho_lo, lo, hi, k, 0.0, 1.0, big_n)
        total += k
        length += (hi - lo) * inv_cos_bb
        n += 1
    for big_n in range(n_first, spur_end):
        s0 = rho_a0 + (phase - big_n) * p_bt
        if s0 < rho_lo or s0 >= rho_hi or n >= n_max:
            continue
        k = _lookup(k_tab, KU, 0, (s0 - x0) * inv_dx, j, fy, n_rho) * width
        _keep_line(n, lines, s0, rho_lo, 0.0, width, k, 0.0, 1.0, big_n)
        total += k
        length += width
        n += 1
    return n, total, length


@kernel
def pe_lines(phase, rho_lo, rho_hi, width, p_bt, tan_bb, D, delta, k_tab, pair, mode, teeth,
             flanks, grid, lines):
    """The tooth pairs in contact at mesh phase ``phase`` (cycles) and their stiffness.

    The zone of action is rho1 in [rho_lo, rho_hi] (m) and w in [0, width]; the tables
    are the fields of MeshTables, passed one by one; ``delta`` (m) is the compression of
    the drive flanks beyond the backlash (negative on the back flank, where the flank
    gaps of faults do not reach). For each pair, ordered from the one that entered first,
    it fills a column of ``lines``: at SIG rho1 of the line at w = 0, minus the zone's
    start rho_lo (m, as the contact-line model does), at W_LO, W_HI its face range (m),
    at KLINE the pair's secant stiffness (its share of the load: N/m) and at ENTRY the
    entry count N. Returns
    (pairs, tangent stiffness N/m, contact-line length m, gap term N): the elastic mesh
    force is stiffness * delta - gap term.

    A pair of whole teeth alike across the face reads the integral table at both ends of
    its line (however short: the difference stays accurate to 1e-9 of k_u even for a line
    one nanometre long), a spur pair k_u at its contact: two loops with computed bounds.
    Teeth with a profile deviation alike go by its interval (``_deviated_line``); a pair
    whose teeth differ across the face is integrated slice by slice (``_sliced_line``).
    With every tooth alike and whole ``pe_lines_whole`` gives the same numbers.
    """
    rho_a0 = grid[6]
    n_first, helical_end, spur_end = _line_counts(phase, rho_lo, rho_hi, width, p_bt,
                                                  tan_bb, rho_a0)
    j, fy = _row(D, grid)
    x0 = grid[0]
    inv_dx = grid[1]
    n_rho = int(grid[2])
    z1 = grid[16]
    z2 = grid[17]
    inv_tan = 1.0 / tan_bb if tan_bb > 0.0 else 0.0
    inv_cos_bb = np.sqrt(1.0 + tan_bb * tan_bb)
    n_max = lines.shape[1]
    n = 0
    total = 0.0
    gaps = 0.0
    length = 0.0
    for big_n in range(n_first, helical_end):
        s0 = rho_a0 + (phase - big_n) * p_bt  # rho1 of the line at w = 0
        lo = max(0.0, (rho_lo - s0) * inv_tan)
        hi = min(width, (rho_hi - s0) * inv_tan)
        if hi <= lo or n >= n_max:
            continue
        p1 = teeth[0, _wrap(big_n, z1)]
        p2 = teeth[1, _wrap(big_n, z2)]
        t = pair[p1, p2]
        g = 0.0
        if mode[t] == PLAIN:
            xa = (s0 + lo * tan_bb - x0) * inv_dx
            xb = (s0 + hi * tan_bb - x0) * inv_dx
            k = (_lookup(k_tab, KCUM, t, xb, j, fy, n_rho)
                 - _lookup(k_tab, KCUM, t, xa, j, fy, n_rho)) * inv_tan
        elif mode[t] == DEVIATED:
            k, g = _deviated_line(s0 + lo * tan_bb, s0 + hi * tan_bb, inv_tan, D, delta, t,
                              k_tab, grid, j, fy)
        else:
            k, g = _sliced_line(s0, lo, hi, tan_bb, width, D, delta,
                                mode[t] == GAPPED and delta > 0.0, t, p1, p2, k_tab,
                                flanks, grid)
        _keep_line(n, lines, s0, rho_lo, lo, hi, k, g, delta, big_n)
        total += k
        gaps += g
        length += (hi - lo) * inv_cos_bb
        n += 1
    for big_n in range(n_first, spur_end):
        s0 = rho_a0 + (phase - big_n) * p_bt
        if s0 < rho_lo or s0 >= rho_hi or n >= n_max:
            continue
        p1 = teeth[0, _wrap(big_n, z1)]
        p2 = teeth[1, _wrap(big_n, z2)]
        t = pair[p1, p2]
        g = 0.0
        if mode[t] == PLAIN or mode[t] == DEVIATED:
            k = _lookup(k_tab, KU, t, (s0 - x0) * inv_dx, j, fy, n_rho) * width
            if mode[t] == DEVIATED and delta > 0.0:
                e = _deviation_at(s0, D, grid)
                if e < delta:
                    g = k * e
                else:
                    k = 0.0
        else:
            k, g = _sliced_line(s0, 0.0, width, 0.0, width, D, delta,
                                mode[t] == GAPPED and delta > 0.0, t, p1, p2, k_tab,
                                flanks, grid)
        _keep_line(n, lines, s0, rho_lo, 0.0, width, k, g, delta, big_n)
        total += k
        gaps += g
        length += width
        n += 1
    return n, total, length, gaps
