"""What a fault does to the model, in the model's own terms: no fault kind is named here.

Each fault kind (model/faults/) turns its keys into these effects; the potential-energy
tables and the compiled right-hand side consume them, and know nothing else of faults:

- ``ToothChange``: one tooth of one gear changed, per face slice (the potential-energy
  model's spur sections along the face, model/pe_tables.py):
  - ``thinning``: half thickness removed from its sections (m, at each point of the
    tooth's profile), which raises its bending, shear and axial compliance;
  - ``gap``: (cover, depth), the share of the flank's width (per roll bin along the
    profile) where material is missing, and how deep (m). Where the missing depth exceeds
    the local deflection the flank loses contact; where it does not, the flank carries the
    load with that much less deflection (a profile deviation in delta_L);
  - ``tip_roll``: the roll distance (m) beyond which the tooth has no flank, and
    ``missing``: no flank at all (a contact mask).
- ``FlankDeviation``: a profile deviation on every tooth of one gear, alike across the
  face, that grows linearly with the roll distance from a point of the profile:
  e = amplitude |rho - centre| / reach. The tables take it exactly, by the interval where
  it is below the compression, and it joins the gap of every changed tooth of that gear.
- ``PitchOffset``: a body's pitch circle moved off its shaft's centre by a distance that
  turns with the body (a rigid-body offset): the right-hand side moves the contact's
  centres by it.
- ``RotatingForce``: a force on a body's centre that turns with it (a mass off its axis).
- ``CouplingForce``: a force on a body's centre that turns at twice its angle (a two-fold
  flexible coupling pulling a misaligned shaft).
- ``BearingDefect`` and ``CageSlip``: a localised defect in a ball bearing, and how its
  cage slips (the ``ball`` support model, model/bearing.py).

``Damage`` is what the tables read of one tooth: the effects on it, accumulated.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from gear_vib_node.model.tooth import ToothGeometry

GEARS = ("pinion", "gear")  # the two bodies with teeth, in the order of the model's arrays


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


@dataclass(frozen=True)
class ToothChange:
    """One effect on one tooth: ``gear`` (pinion or gear), ``tooth`` (its index, from the
    tooth that enters the mesh at t = 0) and ``name`` (what to call it, in words)."""

    gear: str
    tooth: int
    name: str
    thinning: np.ndarray | None = None
    gap: tuple[np.ndarray, np.ndarray] | None = None
    tip_roll: float | None = None
    missing: bool = False


@dataclass(frozen=True)
class FlankDeviation:
    """A profile deviation on every tooth of ``gear``: amplitude |rho - centre| / reach
    (m), rho the roll distance (m) on that gear."""

    gear: str
    name: str
    centre: float
    amplitude: float
    reach: float

    def gap(self, roll: np.ndarray, slices: int) -> tuple[np.ndarray, np.ndarray]:
        """(cover, depth) at the roll distances ``roll``: the whole width, every slice."""
        d = self.amplitude * np.abs(roll - self.centre) / self.reach
        return np.ones((slices, roll.size)), np.broadcast_to(d, (slices, roll.size)).copy()

    def grid(self) -> tuple[float, float, float]:
        """The deviation for the kernel: its gear (1 pinion, 2 gear), the centre (m) and
        the deviation per roll distance from it (m/m)."""
        return 1.0 if self.gear == "pinion" else 2.0, self.centre, self.amplitude / self.reach


NO_DEVIATION = (0.0, 0.0, 0.0)  # FlankDeviation.grid of no deviation


@dataclass(frozen=True)
class PitchOffset:
    """``body``'s pitch circle ``distance`` (m) off its shaft's centre, at ``angle`` (rad)
    from its tooth 0, turning with it."""

    body: str
    distance: float
    angle: float


@dataclass(frozen=True)
class RotatingForce:
    """A force on ``body``'s centre that turns with it, from a mass off its axis: the
    unbalance ``mass_radius`` (kg m, the mass times its radius) at ``angle`` (rad) from the
    body's tooth 0. At angular speed w and acceleration a it pulls with U w^2 along that
    direction and U a across it (the body's own turning sense)."""

    body: str
    mass_radius: float
    angle: float


@dataclass(frozen=True)
class CouplingForce:
    """A force on ``body``'s centre that turns at twice the body's angle theta, from a
    coupling whose lateral stiffness is two-fold (stiffer along its lugs than across
    them): F_x + i F_y = ``amplitude`` e^{i (2 theta - phase)} (N; ``phase`` in rad, in
    the housing's frame). Only the pinion, whose shaft a drive turns, carries one."""

    body: str
    amplitude: float
    phase: float


@dataclass(frozen=True)
class BearingDefect:
    """A localised defect in ``body``'s ball bearing: on its outer race (fixed in the
    housing), its inner race (turning with the shaft) or one ball (turning with the
    ball's spin, carried by the cage); ``width`` along the rolling direction and
    ``depth`` (m), at ``angle`` (rad) from the centre of the load zone (a ball defect:
    its spin angle from facing the outer race) at t = 0."""

    body: str
    location: str  # "outer" | "inner" | "ball"
    width: float
    depth: float
    angle: float


@dataclass(frozen=True)
class CageSlip:
    """The bearings' cages slip: their speed varies by ``relative_std`` from one shaft
    revolution to the next, the draws keyed by ``seed``."""

    relative_std: float
    seed: int


@dataclass(frozen=True)
class Flank:
    """One gear's flanks as the tables see them: its tooth, the roll distances (m) its
    compliances and flank maps are tabulated at, its active profile [lo, hi] (roll
    distances, m), the face width (m) and its slices."""

    geo: ToothGeometry
    roll: np.ndarray
    lo: float
    hi: float
    width: float
    slices: int


def active_rolls(own_sq: float, mate_sq: float, D0: float) -> tuple[float, float]:
    """(start, end) of a tooth's active profile as roll distances (m) on its own gear."""
    return D0 - mate_sq, own_sq


def slice_centres(width: float, slices: int) -> np.ndarray:
    """Face positions w (m) of the slices' middles."""
    return (np.arange(slices) + 0.5) * width / slices


def pitch_roll(geo: ToothGeometry) -> float:
    """Roll distance (m) of the pitch point on a tooth: r_b tan(alpha)."""
    return geo.rb * math.tan(geo.alpha)


def roll_at_radius(geo: ToothGeometry, radius: float) -> float:
    """Roll distance (m) of the involute point at ``radius``."""
    return math.sqrt(max(radius**2 - geo.rb**2, 0.0))


def tooth_damages(changes: Iterable[ToothChange], deviations: Iterable[FlankDeviation],
                  slices: int, rolls: dict[str, np.ndarray]):
    """(base1, teeth1, base2, teeth2): each gear's damage on every tooth (a deviation;
    None without) and its changed teeth {index: Damage}, the base damage included, in the
    order the changes first reach them. ``rolls``: each gear's roll grid (m)."""
    base: dict[str, Damage | None] = {"pinion": None, "gear": None}
    for dev in deviations:
        d = Damage(slices, names=[dev.name])
        d.add_gap(*dev.gap(rolls[dev.gear], slices))
        base[dev.gear] = d
    teeth: dict[str, dict[int, Damage]] = {"pinion": {}, "gear": {}}
    for change in changes:
        d = teeth[change.gear].get(change.tooth)
        if d is None:
            d = teeth[change.gear][change.tooth] = Damage(slices)
            b = base[change.gear]
            if b is not None:
                d.add_gap(b.cover.copy(), b.depth.copy())
                d.names += b.names
        if change.thinning is not None:
            d.add_thinning(change.thinning)
        if change.gap is not None:
            d.add_gap(*change.gap)
        if change.tip_roll is not None:
            d.tip_roll = change.tip_roll
        d.missing = d.missing or change.missing
        d.names.append(change.name)
    return base["pinion"], teeth["pinion"], base["gear"], teeth["gear"]
