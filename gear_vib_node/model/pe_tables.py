"""The tooth-resolved mesh stiffness by the potential-energy method, tabulated once per
parameter set and read by the compiled right-hand side (model/pe_lines.py).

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
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from gear_vib_node.model import faults
from gear_vib_node.model.damage import NO_DEVIATION, FlankDeviation, tooth_damages
from gear_vib_node.model.pair import (
    N_ROLL,
    PairGeometry,
    d_range,
    flanks_of,
    pair_geometry,
    roll_grids,
)
from gear_vib_node.model.pe_lines import (
    COVER,
    DEPTH,
    DEVIATED,
    ENTRY,
    GAPPED,
    GRID_SIZE,
    KCUM,
    KLINE,
    KMOM,
    KU,
    N_LINE_ROWS,
    PLAIN,
    SLICED,
    pe_lines,
)
from gear_vib_node.model.tooth import compliance

Values = Mapping[str, Any]

N_RHO = 401  # points of the tables along the line of action
N_D = 41  # points of the tables in D (the centre distance's projection)


class MeshTables(NamedTuple):
    """The arrays the kernel reads (for the contact-line model: 1-element dummies).

    ``k``: (3, tables, N_D, N_RHO), at KU k_u (N/m per m of face), at KCUM its integral
    along rho1 (N/m), at KMOM the integral of k_u rho1 (N); ``pair``: (profiles1,
    profiles2) -> first table of that pair of tooth profiles; ``mode``: per table, 0 plain
    (one table for the whole face), 1 sliced (the next ``slices`` tables are its face
    slices), 2 sliced with flank gaps, 3 deviated (plain, with the profile deviation of
    grid[13:16]); ``teeth``: (2, max(Z1, Z2)), the profile of each pinion tooth (row 0,
    its first Z1 entries) and gear tooth (row 1, Z2); ``flanks``: (2, 2, profiles,
    slices, N_ROLL), per gear (pinion 0, gear 1) each profile's missing flank along its
    own roll distance: at COVER the share of the slice width, at DEPTH the depth (m);
    ``grid``: rho0, 1/drho, n_rho, D0, 1/dD, n_D, rho_a0, slices, roll1_0, 1/droll1,
    roll2_0, 1/droll2, n_roll (m, 1/m), then the profile deviation on every tooth of a
    gear (damage.FlankDeviation): its gear (0 none, 1 pinion, 2 gear), its centre's roll
    distance on it (m) and the deviation per roll distance from it (m/m), then Z1 and Z2.

    Few arrays, stacked, because a call passes every array field by field (data, shape
    and strides), and the potential-energy kernels are called, not inlined (inlined in
    the solver's three copies of the right-hand side, they took its cold compile from
    76 s to 133 s): taking 7 arrays instead of 17 made a run with a thinned tooth 1.2 to
    1.75 times as fast (bench/bench_speed.py), to the same bits.
    """

    k: np.ndarray
    pair: np.ndarray
    mode: np.ndarray
    teeth: np.ndarray
    flanks: np.ndarray
    grid: np.ndarray


def has_flank_gaps(tables: MeshTables) -> bool:
    """Whether a tooth misses flank material (a gap or a deviation): its stiffness then
    depends on the load."""
    return bool(np.any((tables.mode == GAPPED) | (tables.mode == DEVIATED)))


def empty_tables() -> MeshTables:
    """Dummies for models that read no tables."""
    return MeshTables(np.zeros((3, 1, 1, 1)), np.zeros((1, 1), np.int64),
                      np.zeros(1, np.int64), np.zeros((2, 1), np.int64),
                      np.zeros((2, 2, 1, 1, 1)), np.zeros(GRID_SIZE))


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
                         damage, foundation: bool = True) -> list[np.ndarray]:
    """A profile's total compliance per slice (one entry when it is alike across);
    ``foundation`` False leaves Sainsot's fillet foundation out (a rigid base)."""
    if damage is None or damage.thinning is None:
        return [compliance(geo, roll, youngs, poisson, foundation=foundation).total]
    rows = damage.thinning if not damage.uniform else damage.thinning[:1]
    return [compliance(geo, roll, youngs, poisson, thinning=t, foundation=foundation).total
            for t in rows]


def build_tables(params: Values) -> tuple[MeshTables, PairGeometry]:
    """The tables of a parameter set: one profile per gear for healthy teeth (or teeth
    with a deviation alike on every tooth), one more per changed tooth (the fault kinds'
    effects, model/faults/), and a table (or one per slice) for every pair of profiles."""
    pg = pair_geometry(params)
    roll1, roll2 = roll_grids(pg)
    slices = int(params["mesh.face_slices"])
    changes, deviations = faults.tooth_effects(params, flanks_of(pg, roll1, roll2, slices))
    base1, teeth1, base2, teeth2 = tooth_damages(changes, deviations, slices,
                                                 {"pinion": roll1, "gear": roll2})
    profiles1 = [base1, *teeth1.values()]
    profiles2 = [base2, *teeth2.values()]
    teeth = np.zeros((2, max(pg.pinion.z, pg.gear.z)), np.int64)  # MeshTables.teeth
    for gear, damaged in enumerate((teeth1, teeth2)):
        for i, tooth in enumerate(damaged, start=1):
            teeth[gear, tooth] = i
    found = bool(params["mesh.fillet_foundation"])
    comp1 = [_profile_compliances(pg.pinion, roll1, pg.youngs[0], pg.poisson[0], d, found)
             for d in profiles1]
    comp2 = [_profile_compliances(pg.gear, roll2, pg.youngs[1], pg.poisson[1], d, found)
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
            # the deviation alone (the base profiles): exact by its interval
            deviated = gapped and i == 0 and j == 0
            sliced = (gapped and not deviated) or len(c1) > 1 or len(c2) > 1
            mode = DEVIATED if deviated else GAPPED if gapped else SLICED if sliced else PLAIN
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
                     (N_ROLL - 1) / (roll2[-1] - roll2[0]), N_ROLL, *_deviation_grid(deviations),
                     pg.pinion.z, pg.gear.z])
    tables = MeshTables(np.concatenate(k_tabs, axis=1), pair, np.array(modes, np.int64), teeth,
                        _flanks(profiles1, profiles2, slices), grid)
    return tables, pg


def _deviation_grid(deviations: list[FlankDeviation]) -> tuple[float, float, float]:
    """MeshTables.grid's deviation entries: the kernel tabulates one deviation."""
    if len(deviations) > 1:
        raise ValueError(f"{len(deviations)} profile deviations on every tooth; the tables "
                         "hold one")
    return deviations[0].grid() if deviations else NO_DEVIATION


def _structure(index: int, damage) -> int:
    """Which tables a tooth profile needs: 0 where its tooth is whole (healthy, or only
    missing flank material), else its own index."""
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

    Missing flank material makes the stiffness depend on the load: with ``load``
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
