"""The tooth-resolved mesh stiffness by the potential-energy method, tabulated once per
parameter set and read by the compiled right-hand side.

A pair of teeth in contact at roll distance rho1 along the line of action from the
pinion's base tangent point (rho2 = D - rho1 from the gear's, D = d sin a_n the length
T1T2) has, per unit face width, the stiffness

    k_u(rho1, D) = 1 / (c_h + c_1(rho1) + c_2(D - rho1))

with c_i each tooth's bending, shear, axial and fillet-foundation compliance
(model/tooth.py) and c_h the Hertz compliance. A helical pair is sliced into transverse
spur sections along the face width; the contact point of the slice at face position w
is shifted by w tan(beta_b) along the line of action. A tooth pair's stiffness is the
sum over its slices in contact, and for slices that are alike (a healthy tooth) that sum
is the integral along the contact line,

    k_pair = int k_u(rho1(w), D) dw = [K(rho_hi, D) - K(rho_lo, D)] / tan(beta_b),

with K the integral of k_u along rho1: tabulated over (rho1, D) once, so the right-hand
side reads two table values per pair and integrates nothing. A spur pair reads k_u.

Tooth identity: the pinion tooth that enters the zone of action (its face end w = 0 at
the nominal start of active contact) at theta1 = 0 is tooth 0, and it meets gear tooth 0
there. A tooth's contact line runs at rho1 = rho_a0 + (phi - N) p_bt + w tan(beta_b)
(phi the mesh phase theta1 Z1 / 2 pi, in cycles) for the entry count N: pinion tooth
N mod Z1 meets gear tooth N mod Z2. Per-tooth tables are indexed by a profile number per
tooth (``MeshTables.teeth``); a healthy gear's teeth share profile 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.tooth import Compliance, ToothGeometry, compliance, hertz_stiffness

N_RHO = 401  # points of the tables along the line of action
N_D = 41  # points of the tables in D (the centre distance's projection)
N_ROLL = 241  # contact points at which each tooth's compliance is computed


class MeshTables(NamedTuple):
    """The arrays the kernel reads (for the contact-line model: 1-element dummies).

    ``k``: (3, tables, N_D, N_RHO), at KU k_u (N/m per m of face), at KCUM its integral
    along rho1 (N/m), at KMOM the integral of k_u rho1 (N); ``pair``: (profiles1,
    profiles2) -> first table of that pair of tooth profiles; ``mode``: per table, 0 plain
    (one table for the whole face), 1 sliced (the next ``slices`` tables are its face
    slices), 2 sliced with flank gaps, 3 worn (plain, with the wear profile of
    grid[13:16]); ``teeth``: (2, max(Z1, Z2)), the profile of each pinion tooth (row 0,
    its first Z1 entries) and gear tooth (row 1, Z2); ``flanks``: (2, 2, profiles,
    slices, N_ROLL), per gear (pinion 0, gear 1) each profile's missing flank along its
    own roll distance: at COVER the share of the slice width, at DEPTH the depth (m);
    ``grid``: rho0, 1/drho, n_rho, D0, 1/dD, n_D, rho_a0, slices, roll1_0, 1/droll1,
    roll2_0, 1/droll2, n_roll (m, 1/m), then the wear: its gear (0 none, 1 pinion, 2 gear),
    the pitch point's roll distance on it (m) and the depth per roll distance from it
    (m/m), then Z1 and Z2.

    Few arrays, stacked, because a call passes every array field by field (data, shape
    and strides), and the potential-energy kernels are called, not inlined (inlined in
    the solver's three copies of the right-hand side, they took its cold compile from
    76 s to 133 s): taking 7 arrays instead of 17 made a run with a cracked tooth 1.2 to
    1.75 times as fast (bench/bench_speed.py), to the same bits.
    """

    k: np.ndarray
    pair: np.ndarray
    mode: np.ndarray
    teeth: np.ndarray
    flanks: np.ndarray
    grid: np.ndarray


PLAIN, SLICED, GAPPED, WORN = 0, 1, 2, 3
KU, KCUM, KMOM = 0, 1, 2  # the quantities of MeshTables.k
COVER, DEPTH = 0, 1  # the quantities of MeshTables.flanks
GRID_SIZE = 18
# Rows of the lines array pe_lines fills, one column per tooth pair in contact (the
# integrator's Workspace.lines): rho1 of the line at w = 0 less the zone's start (m), its
# face range (m), its secant stiffness (N/m) and its entry count
SIG, W_LO, W_HI, KLINE, ENTRY = range(5)
N_LINE_ROWS = 5


def has_flank_gaps(tables: MeshTables) -> bool:
    """Whether a tooth misses flank material (spall, pits, wear): its stiffness then
    depends on the load."""
    return bool(np.any((tables.mode == GAPPED) | (tables.mode == WORN)))


def empty_tables() -> MeshTables:
    """Dummies for models that read no tables."""
    return MeshTables(np.zeros((3, 1, 1, 1)), np.zeros((1, 1), np.int64),
                      np.zeros(1, np.int64), np.zeros((2, 1), np.int64),
                      np.zeros((2, 2, 1, 1, 1)), np.zeros(GRID_SIZE))


@dataclass(frozen=True)
class PairGeometry:
    """Both teeth and what the tables need (SI)."""

    pinion: ToothGeometry
    gear: ToothGeometry
    youngs: tuple[float, float]
    poisson: tuple[float, float]
    width: float  # face width L (m)
    tan_bb: float

    @property
    def sq1o(self) -> float:
        """sqrt(R1o^2 - R1b^2): the pinion tip's roll distance (m)."""
        return math.sqrt(self.pinion.ra**2 - self.pinion.rb**2)

    @property
    def sq2o(self) -> float:
        """sqrt(R2o^2 - R2b^2): the gear tip's roll distance (m)."""
        return math.sqrt(self.gear.ra**2 - self.gear.rb**2)

    @property
    def d0(self) -> float:
        return self.pinion.r + self.gear.r

    @property
    def D0(self) -> float:
        """T1T2 at the nominal centre distance (m)."""
        return self.d0 * math.sin(self.pinion.alpha)

    @property
    def p_bt(self) -> float:
        return 2.0 * math.pi * self.pinion.rb / self.pinion.z

    @property
    def hertz_compliance(self) -> float:
        """c_h per unit face width (m^2/N)."""
        return 1.0 / hertz_stiffness(1.0, self.youngs, self.poisson)


def pair_geometry(params) -> PairGeometry:
    """Both teeth of the parameter set's pair, in the transverse plane."""
    from gear_vib_node.model.equations import geometry_of

    geo = geometry_of(params)
    mn = geo.mn
    mt = mn / math.cos(geo.beta)
    common = {"m": mt, "alpha": geo.alpha_t, "ha": geo.ha * mn,
              "hf": params["gear.dedendum_factor"] * mn,
              "rho": params["gear.root_fillet_factor"] * mn}
    pinion = ToothGeometry(geo.z1, r_bore=params["gear.pinion_bore_mm"] * 0.5e-3, **common)
    gear = ToothGeometry(geo.z2, r_bore=params["gear.gear_bore_mm"] * 0.5e-3, **common)
    youngs = (params["material.pinion_youngs_modulus_gpa"] * 1e9,
              params["material.gear_youngs_modulus_gpa"] * 1e9)
    poisson = (params["material.pinion_poisson_ratio"], params["material.gear_poisson_ratio"])
    return PairGeometry(pinion, gear, youngs, poisson, geo.width, math.tan(geo.beta_b))


def d_range(pg: PairGeometry) -> tuple[float, float]:
    """The D (m) the tables cover: from centres a quarter path of contact closer than
    nominal to centres so far apart that a quarter base pitch of path is left."""
    z_act0 = pg.sq1o + pg.sq2o - pg.D0
    return pg.D0 - 0.25 * z_act0, pg.sq1o + pg.sq2o - 0.25 * pg.p_bt


def roll_grids(pg: PairGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The roll distances (m) on each gear at which compliances and flank damage are
    tabulated: all the tables can ask for."""
    d_lo, _ = d_range(pg)
    return (np.linspace(max(d_lo - pg.sq2o, 0.0), pg.sq1o, N_ROLL),
            np.linspace(max(d_lo - pg.sq1o, 0.0), pg.sq2o, N_ROLL))


def tooth_compliances(pg: PairGeometry) -> tuple[Compliance, Compliance]:
    """Each healthy tooth's compliance over the roll distances the tables can ask for."""
    roll1, roll2 = roll_grids(pg)
    return (compliance(pg.pinion, roll1, pg.youngs[0], pg.poisson[0]),
            compliance(pg.gear, roll2, pg.youngs[1], pg.poisson[1]))


def unit_stiffness(pg: PairGeometry, c1: Compliance, c2: Compliance, rho1: np.ndarray,
                   D: float) -> np.ndarray:
    """k_u (N/m per m of face) of a pair at roll distances rho1 (m) and T1T2 = D (m)."""
    comp1 = np.interp(rho1, c1.roll, c1.total)
    comp2 = np.interp(D - rho1, c2.roll, c2.total)
    return 1.0 / (pg.hertz_compliance + comp1 + comp2)


def _pair_tables(pg: PairGeometry, comp1: list[np.ndarray], comp2: list[np.ndarray],
                 d1, d2, roll1: np.ndarray, roll2: np.ndarray, rho: np.ndarray,
                 Ds: np.ndarray) -> np.ndarray:
    """k_u and the integrals of k_u and k_u rho1 (3, slices, N_D, N_RHO: MeshTables.k) of
    one pair of tooth profiles: each slice's compliances, no stiffness where either tooth
    has no flank."""
    n = max(len(comp1), len(comp2))
    k_tab = np.empty((3, n, N_D, N_RHO))
    ku, kcum, kmom = k_tab[KU], k_tab[KCUM], k_tab[KMOM]
    for sl in range(n):
        c1 = comp1[min(sl, len(comp1) - 1)]
        c2 = comp2[min(sl, len(comp2) - 1)]
        for i, D in enumerate(Ds):
            k = 1.0 / (pg.hertz_compliance + np.interp(rho, roll1, c1)
                       + np.interp(D - rho, roll2, c2))
            if d1 is not None:
                k = np.where((rho <= d1.tip_roll) & (not d1.missing), k, 0.0)
            if d2 is not None:
                k = np.where((D - rho <= d2.tip_roll) & (not d2.missing), k, 0.0)
            ku[sl, i] = k
            kcum[sl, i, 0] = 0.0
            kcum[sl, i, 1:] = np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(rho))
            kr = k * rho
            kmom[sl, i, 0] = 0.0
            kmom[sl, i, 1:] = np.cumsum(0.5 * (kr[1:] + kr[:-1]) * np.diff(rho))
    return k_tab


def _profile_compliances(geo, roll: np.ndarray, youngs: float, poisson: float,
                         damage) -> list[np.ndarray]:
    """A profile's total compliance per slice (one entry when it is alike across)."""
    if damage is None or damage.thinning is None:
        return [compliance(geo, roll, youngs, poisson).total]
    rows = damage.thinning if not damage.uniform else damage.thinning[:1]
    return [compliance(geo, roll, youngs, poisson, thinning=t).total for t in rows]


def build_tables(params) -> tuple[MeshTables, PairGeometry]:
    """The tables of a parameter set: one profile per gear for healthy teeth, one more
    per damaged tooth (model/faults.py), and a table (or one per slice) for every pair of
    profiles."""
    from gear_vib_node.model.faults import tooth_damages, wear_grid

    pg = pair_geometry(params)
    roll1, roll2 = roll_grids(pg)
    slices = int(params["mesh.face_slices"])
    base1, teeth1, base2, teeth2 = tooth_damages(params, pg, roll1, roll2, slices)
    profiles1 = [base1, *teeth1.values()]
    profiles2 = [base2, *teeth2.values()]
    teeth = np.zeros((2, max(pg.pinion.z, pg.gear.z)), np.int64)  # MeshTables.teeth
    for gear, damaged in enumerate((teeth1, teeth2)):
        for i, tooth in enumerate(damaged, start=1):
            teeth[gear, tooth] = i
    comp1 = [_profile_compliances(pg.pinion, roll1, pg.youngs[0], pg.poisson[0], d)
             for d in profiles1]
    comp2 = [_profile_compliances(pg.gear, roll2, pg.youngs[1], pg.poisson[1], d)
             for d in profiles2]
    d_lo, d_hi = d_range(pg)
    rho0 = d_lo - pg.sq2o
    rho = np.linspace(rho0, pg.sq1o, N_RHO)
    Ds = np.linspace(d_lo, d_hi, N_D)
    pair = np.zeros((len(profiles1), len(profiles2)), np.int64)
    k_tabs, modes = [], []
    # flank gaps change no compliance: teeth alike but for them share their tables
    shape1 = [_structure(i, d) for i, d in enumerate(profiles1)]
    shape2 = [_structure(j, d) for j, d in enumerate(profiles2)]
    built: dict[tuple[int, int, int], int] = {}
    for i, (d1, c1) in enumerate(zip(profiles1, comp1, strict=True)):
        for j, (d2, c2) in enumerate(zip(profiles2, comp2, strict=True)):
            gapped = (d1 is not None and d1.has_gap) or (d2 is not None and d2.has_gap)
            worn = gapped and i == 0 and j == 0  # the wear alone: exact by its interval
            sliced = (gapped and not worn) or len(c1) > 1 or len(c2) > 1
            mode = WORN if worn else GAPPED if gapped else SLICED if sliced else PLAIN
            key = (shape1[i], shape2[j], mode)
            if key in built:
                pair[i, j] = built[key]
                continue
            if sliced:  # every slice its own table, even where they are alike
                c1 = c1 * slices if len(c1) == 1 else c1
                c2 = c2 * slices if len(c2) == 1 else c2
            k_tab = _pair_tables(pg, c1, c2, d1, d2, roll1, roll2, rho, Ds)
            pair[i, j] = built[key] = len(modes)
            modes += [mode] * k_tab.shape[1]
            k_tabs.append(k_tab)
    grid = np.array([rho0, (N_RHO - 1) / (rho[-1] - rho0), N_RHO, d_lo,
                     (N_D - 1) / (d_hi - d_lo), N_D, pg.D0 - pg.sq2o, slices,
                     roll1[0], (N_ROLL - 1) / (roll1[-1] - roll1[0]), roll2[0],
                     (N_ROLL - 1) / (roll2[-1] - roll2[0]), N_ROLL, *wear_grid(params, pg),
                     pg.pinion.z, pg.gear.z])
    tables = MeshTables(np.concatenate(k_tabs, axis=1), pair, np.array(modes, np.int64), teeth,
                        _flanks(profiles1, profiles2, slices), grid)
    return tables, pg


def _structure(index: int, damage) -> int:
    """Which tables a tooth profile needs: 0 where its tooth is whole (healthy, or only
    missing flank material: spall, pits, wear), else its own index."""
    if damage is None or (damage.thinning is None and damage.tip_roll == math.inf
                          and not damage.missing):
        return 0
    return index


def _flanks(profiles1: list, profiles2: list, slices: int) -> np.ndarray:
    """MeshTables.flanks (2, 2, profiles, slices, N_ROLL): zero for profiles without
    flank gaps, and for the rows past a gear's own profiles."""
    flanks = np.zeros((2, 2, max(len(profiles1), len(profiles2)), slices, N_ROLL))
    for gear, profiles in enumerate((profiles1, profiles2)):
        for i, d in enumerate(profiles):
            if d is not None and d.cover is not None:
                flanks[gear, COVER, i], flanks[gear, DEPTH, i] = d.cover, d.depth
    return flanks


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
def _wear_at(rho1, D, grid):
    """The wear's profile deviation (m) at the contact point rho1 (m)."""
    centre = grid[14] if grid[13] == 1.0 else D - grid[14]
    return grid[15] * abs(rho1 - centre)


@kernel
def _worn_line(ra, rb, inv_tan, D, delta, t, k, grid, j, fy):
    """(tangent stiffness N/m, gap term N) of a helical line from rho1 = ra to rb on
    teeth worn alike across the face: the wear e = c |rho1 - rho_p| is below the
    compression on one interval around the pitch point, so both integrals are exact, of
    k_u and of k_u rho1 over it (the back flank, delta <= 0, is whole)."""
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
    Teeth worn alike go by the wear's interval (``_worn_line``); a pair whose teeth differ
    across the face (a fault) is integrated slice by slice (``_sliced_line``). With every
    tooth alike and whole ``pe_lines_whole`` gives the same numbers.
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
        elif mode[t] == WORN:
            k, g = _worn_line(s0 + lo * tan_bb, s0 + hi * tan_bb, inv_tan, D, delta, t,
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
        if mode[t] == PLAIN or mode[t] == WORN:
            k = _lookup(k_tab, KU, t, (s0 - x0) * inv_dx, j, fy, n_rho) * width
            if mode[t] == WORN and delta > 0.0:
                e = _wear_at(s0, D, grid)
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


def whole_teeth(tables: MeshTables) -> bool:
    """Every tooth alike and whole: ``pe_lines_whole`` serves."""
    return tables.k.shape[1] == 1 and tables.mode[0] == PLAIN


NO_PAIR = np.iinfo(np.int64).min  # an entry count no pair has (counts may be negative)


def mesh_stiffness_curve(params, points: int = 200, cycles: int = 1,
                         load: float | None = None) -> dict[str, np.ndarray]:
    """The PE mesh stiffness at nominal geometry over ``cycles`` mesh periods (``points``
    per period): ``phase`` (cycles), ``total`` (N/m), ``pairs`` (points x columns, N/m:
    a tooth pair keeps its column, entry count N mod columns, from entry to exit),
    ``entry`` (the entry count of each column's pair, NO_PAIR where none) and ``pinion_tooth``
    of the leading pair.

    Flank gaps (spalls, pits, wear) make the stiffness depend on the load: with ``load``
    (N, the mesh force along the line of action) the curve is the secant stiffness
    load / delta at the compression delta that carries it; without, the tangent
    stiffness of whole flanks."""
    from gear_vib_node.model.stiffness import MAX_LINES

    tables, pg = build_tables(params)
    gapped = has_flank_gaps(tables)
    phase = np.arange(points * cycles) / points
    columns = int(math.ceil((pg.sq1o + pg.sq2o - pg.D0 + pg.width * pg.tan_bb) / pg.p_bt)) + 1
    out = np.zeros((phase.size, columns))
    entries = np.full((phase.size, columns), NO_PAIR, np.int64)
    total = np.empty(phase.size)
    lead = np.empty(phase.size)
    found = np.zeros((N_LINE_ROWS, MAX_LINES))
    kline, entry = found[KLINE], found[ENTRY]

    def lines(ph: float, delta: float) -> tuple[int, float, float]:
        n, k, _, g = pe_lines(ph, pg.D0 - pg.sq2o, pg.sq1o, pg.width, pg.p_bt, pg.tan_bb,
                              pg.D0, delta, *tables, found)
        return n, k, g

    for i, ph in enumerate(phase):
        n, k, _ = lines(ph, -1.0)
        if gapped and load is not None and load > 0.0 and k > 0.0:
            n, k = _secant(lines, ph, load, k)
        total[i] = k
        col = entry[:n].astype(np.int64) % columns
        out[i, col] = kline[:n]
        entries[i, col] = entry[:n].astype(np.int64)
        lead[i] = entry[0] % pg.pinion.z if n else -1
    return {"phase": phase, "total": total, "pairs": out, "entry": entries,
            "pinion_tooth": lead}


def _secant(lines, ph: float, load: float, k_whole: float) -> tuple[int, float]:
    """(pairs, secant stiffness N/m) at the compression that carries ``load`` (N).

    The force k(delta) delta - g(delta) is convex in delta (flank points join as it
    grows), so Newton's step delta = (load + g) / k from the whole-flank compression
    converges from above after its first step; it stops at 1e-12 relative."""
    delta = load / k_whole
    n = 0
    for _ in range(100):
        n, k, g = lines(ph, delta)
        if k <= 0.0:  # nothing touches yet: press further
            delta *= 2.0
            continue
        new = (load + g) / k
        if abs(new - delta) <= 1e-12 * delta:
            delta = new
            break
        delta = new
    return n, load / delta
