"""Pitting: circular pits at random over the active flank of consecutive teeth
(docs/FAULTS.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import Flank, ToothChange
from gear_vib_node.model.faults.kind import (
    FaultKind,
    Values,
    check_tooth,
    location_keys,
    teeth_of,
)
from gear_vib_node.model.randomness import PITS, generator
from gear_vib_node.schema.param import Param

DOC = """\
**Pitting**. Discs `fault.pitting_pit_mm` across and `fault.pitting_depth_um` deep,
placed uniformly at random over the active flank of `fault.pitting_teeth` consecutive
teeth from `fault.pitting_tooth` on, until they cover `fault.pitting_area` of it (overlaps
count once). The flank is mapped by its arc length along the involute, s = rho^2 / (2
r_b), and the face position, on a grid of a quarter of the pit radius. The pits come from
a counter-based draw keyed by the seed, the gear and the tooth (Philox), so a tooth's
pits do not depend on how many other teeth are pitted, nor on the chunking of the run.
Each pit is a spall in miniature (the same gap model). Limits: all pits of one size and
depth; a pit smaller than the face slice is represented by its share of the slice.
"""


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


class Pitting(FaultKind):
    """Pits over the flanks of consecutive teeth."""

    name = "pitting"
    severity = ("fault.pitting_area",)
    doc = DOC
    keys = (
        Param("fault.pitting_area", "float", 0.0, "-",
              "Pitting: share of the flank's active area covered by pits; 0 = no pitting.",
              lo=0.0, hi=0.5, live=True),
        Param("fault.pitting_depth_um", "float", 20.0, "um", "Pitting: depth of each pit.",
              lo=0.0, hi=500.0, lo_open=True, live=True),
        Param("fault.pitting_pit_mm", "float", 0.4, "mm", "Pitting: diameter of each pit.",
              lo=0.05, hi=5.0),
        Param("fault.pitting_teeth", "int", 1, "-",
              "Pitting: number of consecutive teeth pitted, from fault.pitting_tooth on (at "
              "most the gear's number of teeth).", lo=1, hi=1000),
        Param("fault.pitting_seed", "int", 0, "-",
              "Pitting: seed of the pits' layout (a counter-based draw per tooth).", lo=0,
              hi=2**31 - 1),
        *location_keys("pitting", "pitting"),
    )

    def describe(self, params: Values) -> str:
        return (f"{100 * params['fault.pitting_area']:g} % pitting on "
                f"{params['fault.pitting_gear']} teeth {params['fault.pitting_tooth']}+"
                f"{params['fault.pitting_teeth']}")

    def validate(self, params: Values) -> None:
        """The first pitted tooth exists, and no more teeth are pitted than there are."""
        check_tooth(params, self.name)
        gear = params["fault.pitting_gear"]
        z = teeth_of(params, gear)
        if params["fault.pitting_teeth"] > z:
            raise ParamError(f"fault.pitting_teeth: {params['fault.pitting_teeth']} is more "
                             f"than the {gear} has; allowed 1 .. {z}")

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        if not self.present(params):
            return []
        g = params["fault.pitting_gear"]
        f = flanks[g]
        first = params["fault.pitting_tooth"]
        out = []
        for k in range(params["fault.pitting_teeth"]):
            index = (first + k) % f.geo.z
            gap = pits(f.roll, f.geo.rb, f.slices, f.lo, f.hi, f.width,
                       params["fault.pitting_area"], params["fault.pitting_pit_mm"] * 1e-3,
                       params["fault.pitting_depth_um"] * 1e-6,
                       (params["fault.pitting_seed"], 0 if g == "pinion" else 1, index))
            out.append(ToothChange(g, index, "pitting", gap=gap))
        return out


KIND = Pitting()
