"""The pair of teeth the potential-energy tables are built for: both tooth geometries in
the transverse plane, the materials, the face, and each gear's flanks as the faults'
effects see them (model/damage.Flank)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gear_vib_node.model.damage import Flank, active_rolls
from gear_vib_node.model.geometry import geometry_of
from gear_vib_node.model.tooth import ToothGeometry, hertz_stiffness

N_ROLL = 241  # contact points at which each tooth's compliance is computed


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


def pair_geometry(params: Mapping[str, Any]) -> PairGeometry:
    """Both teeth of the parameter set's pair, in the transverse plane."""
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


def flanks_of(pg: PairGeometry, roll1: np.ndarray, roll2: np.ndarray, slices: int
              ) -> dict[str, Flank]:
    """Each gear's flanks: its tooth, roll grid, active profile, face and slices."""
    return {"pinion": Flank(pg.pinion, roll1, *active_rolls(pg.sq1o, pg.sq2o, pg.D0),
                            pg.width, slices),
            "gear": Flank(pg.gear, roll2, *active_rolls(pg.sq2o, pg.sq1o, pg.D0), pg.width,
                          slices)}
