"""Tooth faults and run-out, as changes to single teeth (physics only; docs/FAULTS.md).

Each fault sits on a named tooth (the index counts from the tooth that enters the mesh at
t = 0) of the pinion or the gear, and every severity's zero is the healthy gear. A
damaged tooth is described per face slice (the potential-energy model's spur sections
along the face, model/potential_energy.py) by:

- ``thinning``: half thickness removed from its sections (m, at each point of the tooth's
  profile), which raises its bending, shear and axial compliance: a root crack;
- ``cover`` and ``depth``: the share of the flank's width (per roll bin along the profile)
  where material is missing, and how deep (m): spalls, pits and wear. Where the missing
  depth exceeds the local deflection the flank loses contact; where it does not, the
  flank carries the load with that much less deflection (a profile deviation in delta_L);
- ``tip_roll``: the roll distance (m) beyond which the tooth has no flank (tip loss), and
  ``missing``: no flank at all.

Models and their sources:
- root crack (Tian 2004; Chen & Shao 2011): a straight crack from the root section on the
  loaded side, at angle nu to the centreline, depth q (along the crack), over a share of
  the face width from w = 0 with its depth falling parabolically, q(w) = q0 sqrt(1 -
  w/(e L)). The sections above the crack's root keep only the material between the crack
  and the far flank: their effective half thickness is (h + h')/2, with h' the distance
  from the centreline to the crack, and above its tip to a limit line that meets the
  profile at the tip circle. Hertz and the fillet foundation are unchanged.
- spall: a rectangular patch of the flank (a range of roll distance along the profile,
  a share of the face width centred on the face, a depth).
- pitting: circular pits of one diameter and depth, placed at random over the active
  flank (a counter-based draw keyed by the seed, the gear and the tooth) until they
  cover the asked share of its area.
- tooth breakage: the tip cut at a radius tip_loss below the tip circle; a missing tooth.
- wear (Archard): the depth removed grows with the sliding distance, which is
  proportional to the distance from the pitch point; so it is zero at the pitch point and
  largest, ``fault.wear_depth_um``, at the end of the active profile farther from it,
  linear in between, on every tooth of the worn gear.
Eccentricity (run-out) is not a tooth's damage: model/equations.py moves the pitch
circle's centre (``eccentricity``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gear_vib_node.config.params import TOOTH_FAULTS
from gear_vib_node.errors import ParamError
from gear_vib_node.model.randomness import PITS, generator
from gear_vib_node.model.tooth import ToothGeometry

CRACK_MIN_HALF = 0.05  # a crack leaves at least this share of each section's half thickness



@dataclass
class Damage:
    """What is wrong with one tooth, per face slice (arrays (slices, points)); None/empty
    where nothing is."""

    slices: int
    thinning: np.ndarray | None = None  # (slices, profile points), m
    cover: np.ndarray | None = None  # (slices, roll bins), share of the slice's width
    depth: np.ndarray | None = None  # (slices, roll bins), m
    tip_roll: float = math.inf
    missing: bool = False
    names: list[str] = field(default_factory=list)

    @property
    def healthy(self) -> bool:
        return not self.names

    @property
    def uniform(self) -> bool:
        """Alike in every slice (its stiffness needs no slicing)."""
        return all(a is None or np.all(a == a[:1]) for a in (self.thinning, self.cover,
                                                             self.depth))

    @property
    def has_gap(self) -> bool:
        return self.cover is not None and bool(np.any(self.cover > 0.0))

    def add_thinning(self, t: np.ndarray) -> None:
        self.thinning = t if self.thinning is None else self.thinning + t

    def add_gap(self, cover: np.ndarray, depth: np.ndarray) -> None:
        """Add a patch of missing material; where two overlap the deeper one counts."""
        if self.cover is None:
            self.cover, self.depth = cover, depth
            return
        self.depth = np.where(cover > 0, np.maximum(self.depth, depth), self.depth)
        self.cover = np.maximum(self.cover, cover)


def slice_centres(width: float, slices: int) -> np.ndarray:
    """Face positions w (m) of the slices' middles."""
    return (np.arange(slices) + 0.5) * width / slices


CRACK_START_TANGENT = math.radians(30.0)  # ISO 6336-3's critical section: 30 deg tangent


def crack_start(geo: ToothGeometry) -> tuple[float, float]:
    """(h, y) of the crack's root: the point of the fillet where its tangent makes 30 deg
    with the centreline, the critical section of the root stress (ISO 6336-3)."""
    radius, theta = geo.fillet()
    h, y = radius * np.sin(theta), radius * np.cos(theta)
    slope = np.arctan2(np.abs(np.gradient(h)), np.abs(np.gradient(y)))  # from the centreline
    i = int(np.argmin(np.abs(slope - CRACK_START_TANGENT)))
    return float(h[i]), float(y[i])


def crack_thinning(geo: ToothGeometry, depth: float, angle: float, extent: float,
                   width: float, slices: int) -> np.ndarray:
    """Half thickness removed (m) from the tooth's profile points, per slice.

    The crack runs straight from its root (``crack_start``) into the tooth at ``angle`` to
    the centreline, ``q`` long in a slice (q falls across the face, see the module). A
    section between the crack's root and its tip keeps the material from the far flank to
    the crack, h' = h_s - (y - y_s) tan(nu) from the centreline on the cracked side. Above
    the tip, what the crack shadows falls linearly to nothing at the tip circle: Chen &
    Shao's (2011) limit line, but drawn against the profile rather than as a chord to the
    tooth's top corner, which would cut the convex involute even for a vanishing crack
    (a 1 um crack would then lower the mesh stiffness by 0.8 %). The effective half
    thickness is (h + h') / 2.
    """
    y, h = geo.profile
    h_s, y_s = crack_start(geo)
    y_top = y[-1]
    w = slice_centres(width, slices)
    reach = extent * width
    out = np.zeros((slices, y.size))
    t_nu = math.tan(angle)
    for s in range(slices):
        q = depth * math.sqrt(max(0.0, 1.0 - w[s] / reach)) if w[s] < reach else 0.0
        if q <= 0.0:
            continue
        y_tip = y_s + q * math.cos(angle)
        h_tip = h_s - q * math.sin(angle)
        if y_tip >= y_top or h_tip <= -(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h)):
            raise ParamError(
                f"fault.crack_depth_mm: {depth * 1e3:g} mm crosses the tooth at "
                f"fault.crack_angle_deg {math.degrees(angle):g}; allowed: a crack that "
                f"ends inside it (at most about {_max_crack(geo, angle) * 1e3:.2f} mm here)")
        cut_at_tip = float(np.interp(y_tip, y, h)) - h_tip
        h_limit = np.where(y <= y_tip, h_s - (y - y_s) * t_nu,
                           h - cut_at_tip * (y_top - y) / (y_top - y_tip))
        h_prime = np.where(y >= y_s, np.minimum(h, h_limit), h)
        out[s] = 0.5 * (h - h_prime)
    return out


def _max_crack(geo: ToothGeometry, angle: float) -> float:
    """The deepest crack (m) at ``angle`` that ends inside the tooth."""
    y, h = geo.profile
    h_s, y_s = crack_start(geo)
    for q in np.linspace(0.0, 4 * geo.m, 4001)[1:]:
        y_tip = y_s + q * math.cos(angle)
        h_tip = h_s - q * math.sin(angle)
        if y_tip >= y[-1] or h_tip <= -(1 - 2 * CRACK_MIN_HALF) * float(np.interp(y_tip, y, h)):
            return float(q - 4 * geo.m / 4000)
    return 4 * geo.m


def active_rolls(own_sq: float, mate_sq: float, D0: float) -> tuple[float, float]:
    """(start, end) of a tooth's active profile as roll distances (m) on its own gear."""
    return D0 - mate_sq, own_sq


def patch(roll: np.ndarray, slices: int, lo: float, hi: float, w_lo: float, w_hi: float,
          width: float, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """(cover, depth) of a rectangular patch rolls [lo, hi] x face [w_lo, w_hi] (m)."""
    edges = np.linspace(0.0, width, slices + 1)
    share = np.clip((np.minimum(edges[1:], w_hi) - np.maximum(edges[:-1], w_lo))
                    / (width / slices), 0.0, 1.0)
    inside = (roll >= lo) & (roll <= hi)
    cover = share[:, None] * inside[None, :]
    return cover, np.where(cover > 0, depth, 0.0)


def pits(roll: np.ndarray, rb: float, slices: int, lo: float, hi: float, width: float,
         area: float, diameter: float, depth: float, key: tuple[int, ...]
         ) -> tuple[np.ndarray, np.ndarray]:
    """(cover, depth) of random pits over the active flank, covering ``area`` of it.

    The flank is mapped by its arc length along the profile, s = rho^2 / (2 r_b), and the
    face position w, on a grid of a quarter of the pit radius; pits are discs of
    ``diameter`` at uniform random centres (Philox keyed by ``key``), drawn in batches
    until the covered share reaches ``area`` (overlaps count once, so the batches follow
    1 - exp(-n a / A)); each roll node's cover is the share of its bin hit, per slice."""
    seed, gear, tooth = key
    rng = generator(seed, PITS, (gear << 32) | tooth)
    r = 0.5 * diameter
    h = 0.25 * r
    s_lo, s_hi = lo**2 / (2 * rb), hi**2 / (2 * rb)
    n_s = max(int(math.ceil((s_hi - s_lo) / h)), 1)
    n_w = max(int(math.ceil(width / h)), 1)
    hit = np.zeros((n_w, n_s), bool)
    di, dj = np.mgrid[-4:5, -4:5]
    disc = (di**2 + dj**2) * h * h <= r * r
    di, dj = di[disc], dj[disc]
    pit_area = math.pi * r * r
    for _ in range(64):
        share = hit.mean()
        if share >= area:
            break
        need = math.log((1.0 - share) / (1.0 - area)) * (s_hi - s_lo) * width / pit_area
        n = max(1, int(math.ceil(0.5 * need)) if need > 8 else int(math.ceil(need)))
        cw = np.floor(rng.uniform(0.0, width, n) / h).astype(np.int64)
        cs = np.floor(rng.uniform(0.0, s_hi - s_lo, n) / h).astype(np.int64)
        iw = (cw[:, None] + di[None, :]).ravel()
        js = (cs[:, None] + dj[None, :]).ravel()
        ok = (iw >= 0) & (iw < n_w) & (js >= 0) & (js < n_s)
        hit[iw[ok], js[ok]] = True
    cover = _node_cover(hit, roll, rb, s_lo, h, slices, width)
    return cover, np.where(cover > 0, depth, 0.0)


def _node_cover(hit: np.ndarray, roll: np.ndarray, rb: float, s_lo: float, h: float,
                slices: int, width: float) -> np.ndarray:
    """(slices, roll nodes): the share of each node's bin (half way to its neighbours) and
    slice that ``hit`` (face x arc grid of spacing h from arc s_lo) covers."""
    n_w, n_s = hit.shape
    w_slice = np.minimum(((np.arange(n_w) + 0.5) * h * slices / width).astype(np.int64),
                         slices - 1)
    per_slice = np.zeros((slices, n_s))
    np.add.at(per_slice, w_slice, hit.astype(float))
    per_slice /= np.maximum(np.bincount(w_slice, minlength=slices), 1)[:, None]
    arc = roll**2 / (2 * rb)
    edges = np.concatenate([[-np.inf], 0.5 * (arc[1:] + arc[:-1]), [np.inf]])
    centres = s_lo + (np.arange(n_s) + 0.5) * h
    node = np.searchsorted(edges, centres) - 1
    sums = np.zeros((slices, roll.size))
    np.add.at(sums.T, node, per_slice.T)
    counts = np.bincount(node, minlength=roll.size)
    cover = sums / np.maximum(counts, 1)
    # a bin narrower than the grid takes the nearest grid column
    empty = counts == 0
    if np.any(empty):
        nearest = np.clip(np.round((arc[empty] - s_lo) / h - 0.5).astype(np.int64), 0, n_s - 1)
        inside = (arc[empty] >= s_lo) & (arc[empty] <= s_lo + n_s * h)
        cover[:, empty] = np.where(inside, per_slice[:, nearest], 0.0)
    return cover


def wear_gap(roll: np.ndarray, slices: int, lo: float, hi: float, pitch: float,
             depth: float) -> tuple[np.ndarray, np.ndarray]:
    """(cover, depth) of Archard wear: depth proportional to |rho - rho_pitch|, reaching
    ``depth`` at the end of the active profile [lo, hi] farther from the pitch point, and
    going on at that slope beyond it (where the contact reaches when the centres move)."""
    d = depth * np.abs(roll - pitch) / wear_reach(lo, hi, pitch)
    return np.ones((slices, roll.size)), np.broadcast_to(d, (slices, roll.size)).copy()


def wear_reach(lo: float, hi: float, pitch: float) -> float:
    """The distance (m) from the pitch point to the farther end of the active profile."""
    return max(pitch - lo, hi - pitch)


def wear_grid(params, pg) -> tuple[float, float, float]:
    """The wear for the kernel: its gear (0 none, 1 pinion, 2 gear), the pitch point's
    roll distance on that gear (m) and the wear depth per roll distance from it (m/m)."""
    depth = params["fault.wear_depth_um"] * 1e-6
    if depth <= 0.0:
        return 0.0, 0.0, 0.0
    pinion = params["fault.wear_gear"] == "pinion"
    geo = pg.pinion if pinion else pg.gear
    lo, hi = active_rolls(pg.sq1o if pinion else pg.sq2o, pg.sq2o if pinion else pg.sq1o,
                          pg.D0)
    pitch = pitch_roll(geo)
    return 1.0 if pinion else 2.0, pitch, depth / wear_reach(lo, hi, pitch)


def pitch_roll(geo: ToothGeometry) -> float:
    """Roll distance (m) of the pitch point on a tooth: r_b tan(alpha)."""
    return geo.rb * math.tan(geo.alpha)


def roll_at_radius(geo: ToothGeometry, radius: float) -> float:
    """Roll distance (m) of the involute point at ``radius``."""
    return math.sqrt(max(radius**2 - geo.rb**2, 0.0))


TOOTH_FAULT_KEYS = (*TOOTH_FAULTS.values(), "fault.missing_tooth")


def any_tooth_fault(params) -> bool:
    """Whether a tooth fault (not run-out) is present."""
    return any(bool(params[k]) for k in TOOTH_FAULT_KEYS)


def fault_names(params) -> list[str]:
    """What is wrong, in words: "crack on pinion tooth 0", ... (tooth faults only)."""
    out = []
    if params["fault.crack_depth_mm"] > 0:
        out.append(f"{params['fault.crack_depth_mm']:g} mm crack on "
                   f"{params['fault.crack_gear']} tooth {params['fault.crack_tooth']}")
    if params["fault.spall_depth_um"] > 0:
        out.append(f"{params['fault.spall_depth_um']:g} um spall on "
                   f"{params['fault.spall_gear']} tooth {params['fault.spall_tooth']}")
    if params["fault.pitting_area"] > 0:
        out.append(f"{100 * params['fault.pitting_area']:g} % pitting on "
                   f"{params['fault.pitting_gear']} teeth {params['fault.pitting_tooth']}+"
                   f"{params['fault.pitting_teeth']}")
    if params["fault.missing_tooth"]:
        out.append(f"missing {params['fault.breakage_gear']} tooth "
                   f"{params['fault.breakage_tooth']}")
    elif params["fault.tip_loss_mm"] > 0:
        out.append(f"{params['fault.tip_loss_mm']:g} mm tip loss on "
                   f"{params['fault.breakage_gear']} tooth {params['fault.breakage_tooth']}")
    if params["fault.wear_depth_um"] > 0:
        out.append(f"{params['fault.wear_depth_um']:g} um wear on the {params['fault.wear_gear']}")
    return out


def faulty_gears(params) -> list[str]:
    """The gears ("pinion", "gear") with a tooth fault, in that order."""
    on = {"crack": params["fault.crack_depth_mm"] > 0,
          "spall": params["fault.spall_depth_um"] > 0,
          "pitting": params["fault.pitting_area"] > 0,
          "breakage": params["fault.tip_loss_mm"] > 0 or params["fault.missing_tooth"],
          "wear": params["fault.wear_depth_um"] > 0}
    gears = {params[f"fault.{kind}_gear"] for kind, yes in on.items() if yes}
    return [g for g in ("pinion", "gear") if g in gears]


def tooth_damages(params, pg, roll1: np.ndarray, roll2: np.ndarray, slices: int):
    """(base1, teeth1, base2, teeth2): each gear's damage on every tooth (wear; None when
    healthy) and its damaged teeth {index: Damage} (the base damage included)."""
    geos = {"pinion": pg.pinion, "gear": pg.gear}
    rolls = {"pinion": roll1, "gear": roll2}
    sqs = {"pinion": pg.sq1o, "gear": pg.sq2o}
    mates = {"pinion": pg.sq2o, "gear": pg.sq1o}
    base: dict[str, Damage | None] = {"pinion": None, "gear": None}
    if params["fault.wear_depth_um"] > 0:
        g = params["fault.wear_gear"]
        lo, hi = active_rolls(sqs[g], mates[g], pg.D0)
        d = Damage(slices, names=["wear"])
        d.add_gap(*wear_gap(rolls[g], slices, lo, hi, pitch_roll(geos[g]),
                            params["fault.wear_depth_um"] * 1e-6))
        base[g] = d
    teeth: dict[str, dict[int, Damage]] = {"pinion": {}, "gear": {}}

    def tooth(gear: str, index: int) -> Damage:
        if index not in teeth[gear]:
            d = Damage(slices)
            b = base[gear]
            if b is not None:
                d.add_gap(b.cover.copy(), b.depth.copy())
                d.names += b.names
            teeth[gear][index] = d
        return teeth[gear][index]

    if params["fault.crack_depth_mm"] > 0:
        g = params["fault.crack_gear"]
        d = tooth(g, params["fault.crack_tooth"])
        d.add_thinning(crack_thinning(geos[g], params["fault.crack_depth_mm"] * 1e-3,
                                      math.radians(params["fault.crack_angle_deg"]),
                                      params["fault.crack_extent"], pg.width, slices))
        d.names.append("crack")
    if params["fault.spall_depth_um"] > 0:
        g = params["fault.spall_gear"]
        lo, hi = active_rolls(sqs[g], mates[g], pg.D0)
        centre = lo + params["fault.spall_position"] * (hi - lo)
        half = 0.5 * params["fault.spall_length_mm"] * 1e-3
        half_w = 0.5 * params["fault.spall_width"] * pg.width
        d = tooth(g, params["fault.spall_tooth"])
        d.add_gap(*patch(rolls[g], slices, centre - half, centre + half,
                         0.5 * pg.width - half_w, 0.5 * pg.width + half_w, pg.width,
                         params["fault.spall_depth_um"] * 1e-6))
        d.names.append("spall")
    if params["fault.pitting_area"] > 0:
        g = params["fault.pitting_gear"]
        lo, hi = active_rolls(sqs[g], mates[g], pg.D0)
        first = params["fault.pitting_tooth"]
        for k in range(params["fault.pitting_teeth"]):
            index = (first + k) % geos[g].z
            d = tooth(g, index)
            d.add_gap(*pits(rolls[g], geos[g].rb, slices, lo, hi, pg.width,
                            params["fault.pitting_area"], params["fault.pitting_pit_mm"] * 1e-3,
                            params["fault.pitting_depth_um"] * 1e-6,
                            (params["fault.pitting_seed"], 0 if g == "pinion" else 1, index)))
            d.names.append("pitting")
    if params["fault.tip_loss_mm"] > 0 or params["fault.missing_tooth"]:
        g = params["fault.breakage_gear"]
        d = tooth(g, params["fault.breakage_tooth"])
        geo = geos[g]
        d.tip_roll = roll_at_radius(geo, geo.ra - params["fault.tip_loss_mm"] * 1e-3)
        d.missing = bool(params["fault.missing_tooth"])
        d.names.append("missing tooth" if d.missing else "tip loss")
    return base["pinion"], teeth["pinion"], base["gear"], teeth["gear"]
