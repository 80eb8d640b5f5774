"""A parameter set turned into ``Packed``, the arrays the compiled kernels read: the scalar
vector ``p`` (its slots are the members of ``model.slots.P``), the fractal backlash's
table, the speed harmonics and the potential-energy stiffness tables; and what depends on
the parameters alone (nominal geometry, mean mesh stiffness, support constants).

A parameter set here is any mapping of dotted keys to validated values (config.Params,
or a plain dict): the model reads keys, it does not know the schema. The faults reach the
kernels only through the registry's generic effects (model/faults/, model/damage.py).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from gear_vib_node.model import faults
from gear_vib_node.model.backlash import fractal_table, fractal_waves
from gear_vib_node.model.ball_supports import bearing_rows
from gear_vib_node.model.damage import GEARS
from gear_vib_node.model.friction import BK_LOAD_CONSTANT, bk_prefactor
from gear_vib_node.model.geometry import geometry_of, involute
from gear_vib_node.model.pe_tables import (
    MeshTables,
    build_tables,
    empty_tables,
    mesh_stiffness_curve,
    whole_teeth,
)
from gear_vib_node.model.slots import N_BEARING, N_PARAM, P
from gear_vib_node.model.stiffness import iso6336_c_gamma_alpha, unit_stiffness

GRAVITY = 9.80665  # m/s^2
Values = Mapping[str, Any]


class Packed(NamedTuple):
    """What the kernels read of a parameter set: ``p`` (N_PARAM scalars, slots ``P``),
    ``fractal`` (the W-M sum of backlash.fractal_waves tabulated over one mesh cycle,
    3 x N+1: backlash.fractal_table),
    ``speed`` (2 x H: relative amplitudes and phases of the pinion speed harmonics),
    ``mesh`` (the potential-energy stiffness tables, or dummies), ``motion`` (4 x S: the
    pinion's speed profile, segments of start time s, speed rad/s, acceleration rad/s^2
    and angle rad at their start; none: the constant speed OMEGA1), ``load`` (3 x S: the
    gear's load torque profile, segments of start time s, torque N*m and its rate N*m/s;
    none: the constant T2), ``noise`` (the random load on the gear, N*m: sample j is
    at (NOISE_T0 + j) NOISE_DT, NOISE_T0 a whole number; empty: none) and ``bearings``
    (2 x N_BEARING: the ball supports' rows, slots model.slots.B; zeros when linear)."""

    p: np.ndarray
    fractal: np.ndarray
    speed: np.ndarray
    mesh: MeshTables
    motion: np.ndarray = np.zeros((4, 0))
    load: np.ndarray = np.zeros((3, 0))
    noise: np.ndarray = np.zeros(0)
    bearings: np.ndarray = np.zeros((2, N_BEARING))


def iso_mean_stiffness(params: Values) -> float:
    """ISO 6336-1 Method B mean mesh stiffness c_gamma_alpha * L (N/m)."""
    geo = geometry_of(params)
    c = iso6336_c_gamma_alpha(geo, params["mesh.iso_cm"], params["mesh.iso_cr"],
                              params["mesh.iso_cb"])
    return c * 1e9 * geo.width


def mean_mesh_stiffness(params: Values) -> float:
    """The mesh stiffness model's mean over a mesh cycle at nominal geometry (N/m): ISO
    6336-1's c_gamma_alpha L for the contact-line model (and its mean), the mean of the
    tabulated curve for the potential-energy model."""
    if params["mesh.stiffness_model"] != "potential_energy":
        return iso_mean_stiffness(params)
    return _healthy_pe_mean(_table_key(params, healthy=True))


@functools.lru_cache(maxsize=8)
def _healthy_pe_mean(key: tuple) -> float:
    """The healthy pair's potential-energy mean over a mesh cycle (faults leave the mean
    the damping and the static equilibrium are scaled with)."""
    return float(np.mean(mesh_stiffness_curve(dict(key), 256)["total"]))


def series(k1: float, k2: float) -> float:
    """Series connection of two springs (N/m)."""
    return k1 * k2 / (k1 + k2)


def support_stiffness_xy(params: Values) -> float:
    """Lateral support stiffness: bearing and shaft in series (N/m)."""
    return series(params["supports.bearing_stiffness"], params["supports.shaft_stiffness_xy"])



def support_constants(params: Values) -> tuple[np.ndarray, np.ndarray]:
    """The supports as springs and dampers: stiffness (3,) per direction x, y, z (N/m, the
    same for both bodies) and damping (2, 3) per body (pinion, gear) and direction
    (N*s/m), c = 2 xi_s sqrt(m k)."""
    k = np.array([support_stiffness_xy(params)] * 2 + [params["supports.axial_stiffness"]])
    m = np.array([params["mass.pinion_kg"], params["mass.gear_kg"]])
    c = 2.0 * params["supports.damping_ratio"] * np.sqrt(np.outer(m, k))
    return k, c

def pack(params: Values, theta1_ref: float = 0.0, t_ref: float = 0.0) -> Packed:
    """A parameter set -> Packed arrays for the kernels (SI: m, rad, kg, N/m, N*s/m, s).

    ``theta1_ref``/``t_ref`` anchor the prescribed pinion angle, theta1(t_ref) = theta1_ref,
    so that a live speed change keeps the mesh phase continuous.
    """
    geo = geometry_of(params)
    geo.check()
    p = np.zeros(N_PARAM)
    p[P.R1B], p[P.R2B] = geo.r1b, geo.r2b
    p[P.RBSUM] = geo.r1b + geo.r2b
    p[P.D0] = geo.d0
    p[P.CX0], p[P.CY0] = geo.d0 * math.cos(geo.beta0), geo.d0 * math.sin(geo.beta0)
    p[P.ALPHA_T] = geo.alpha_t
    p[P.INV_AT] = involute(geo.alpha_t)
    p[P.COS_AT], p[P.SIN_AT] = math.cos(geo.alpha_t), math.sin(geo.alpha_t)
    p[P.COS_B0], p[P.SIN_B0] = math.cos(geo.beta0), math.sin(geo.beta0)
    p[P.COSB], p[P.SINB] = math.cos(geo.beta), math.sin(geo.beta)
    p[P.SIGNB] = 1.0 if geo.beta > 0.0 else 0.0
    p[P.TAN_BB], p[P.COS_BB] = math.tan(geo.beta_b), math.cos(geo.beta_b)
    p[P.PBT] = geo.p_bt
    p[P.INV_PBT] = 1.0 / geo.p_bt
    p[P.INV_TAN_BB] = 1.0 / p[P.TAN_BB] if p[P.TAN_BB] > 0.0 else 0.0
    p[P.INV_COS_BB] = 1.0 / p[P.COS_BB]
    p[P.WIDTH] = geo.width
    p[P.SQ1O] = math.sqrt(geo.r1o**2 - geo.r1b**2)
    p[P.SQ2O] = math.sqrt(geo.r2o**2 - geo.r2b**2)
    p[P.Z1], p[P.Z2] = geo.z1, geo.z2
    p[P.RATIO] = geo.z1 / geo.z2
    p[P.PRESENT] = 1.0 if params["model.kind"] == "present" else 0.0
    m1, m2 = params["mass.pinion_kg"], params["mass.gear_kg"]
    j1 = params["mass.pinion_inertia_kgmm2"] * 1e-6
    j2 = params["mass.gear_inertia_kgmm2"] * 1e-6
    p[P.M1], p[P.M2], p[P.J1], p[P.J2] = m1, m2, j1, j2
    p[P.GEAR_MASS_EQ] = j2 / geo.r2b**2  # the gear's inertia as a mass on its base circle
    # as Python floats: a reciprocal beyond the doubles is inf, without numpy's warning
    p[P.INV_M1], p[P.INV_M2], p[P.INV_MEQ] = 1.0 / m1, 1.0 / m2, geo.r2b**2 / j2
    p[P.INV_R2B] = 1.0 / geo.r2b
    k, c = support_constants(params)
    p[P.KXY], p[P.KZ] = k[1], k[2]
    p[P.CXY1], p[P.CZ1] = c[0, 1], c[0, 2]
    p[P.CXY2], p[P.CZ2] = c[1, 1], c[1, 2]
    pe = params["mesh.stiffness_model"] == "potential_energy"
    p[P.PE] = 1.0 if pe else 0.0
    k_mean = mean_mesh_stiffness(params)
    # k_u of the cycle-mean stiffness (the static equilibrium's): the model's mean per
    # metre of mean contact length, so that both models start from their own mean
    p[P.KU] = unit_stiffness(geo, params["mesh.iso_cm"], params["mesh.iso_cr"],
                             params["mesh.iso_cb"]) * (
        k_mean / iso_mean_stiffness(params) if pe else 1.0)
    p[P.CM] = 2 * params["mesh.damping_ratio"] * math.sqrt(k_mean * p[P.GEAR_MASS_EQ])
    p[P.B0] = 0.5 * params["gear.backlash_um"] * 1e-6
    p[P.RA] = params["surface.ra_um"] * 1e-6
    p[P.FRACTAL] = 1.0 if params["model.fractal"] and params["surface.ra_um"] > 0 else 0.0
    p[P.FRICTION] = 1.0 if params["model.friction"] else 0.0
    p[P.BKPREF] = bk_prefactor(params["surface.ra_um"])
    p[P.VMIN] = params["friction.min_sliding_speed"]
    p[P.INV_VEPS] = 1.0 / params["friction.sign_speed"]
    p[P.LOAD_NU] = BK_LOAD_CONSTANT / params["friction.viscosity_cp"]
    p[P.MUMIN], p[P.MUMAX] = params["friction.mu_min"], params["friction.mu_max"]
    p[P.G] = GRAVITY if params["model.gravity"] else 0.0
    p[P.OMEGA1] = 2 * math.pi * params["operating.speed_rpm"] / 60.0
    p[P.TH1REF], p[P.TREF] = theta1_ref, t_ref
    p[P.FLUCTW] = 2 * math.pi * params["operating.speed_fluctuation_hz"]
    p[P.T2] = params["operating.pinion_torque"] * geo.z2 / geo.z1
    p[P.MEANK] = 1.0 if params["mesh.stiffness_model"] == "mean" else 0.0
    p[P.E1], p[P.PHI1], p[P.E2], p[P.PHI2] = _pitch_offsets(params)
    p[P.ECC] = 1.0 if p[P.E1] > 0.0 or p[P.E2] > 0.0 else 0.0
    p[P.U1], p[P.PSI1], p[P.U2], p[P.PSI2] = _rotating_forces(params)
    p[P.UNB] = 1.0 if p[P.U1] > 0.0 or p[P.U2] > 0.0 else 0.0
    p[P.MIS_A], p[P.MIS_B] = _coupling_forces(params)
    p[P.MIS] = 1.0 if p[P.MIS_A] != 0.0 or p[P.MIS_B] != 0.0 else 0.0
    fractal = fractal_waves(params["surface.fractal_dimension"],
                            params["surface.fractal_gamma"], params["surface.fractal_ns"],
                            params["surface.fractal_n_low"], params["surface.fractal_n_high"])
    lam = list(params["operating.speed_fluctuation_amplitudes"])
    phi = list(params["operating.speed_fluctuation_phases"])[: len(lam)]
    phi += [0.0] * (len(lam) - len(phi))
    sp = np.array([lam, phi], dtype=np.float64).reshape(2, len(lam))
    tables = mesh_tables(params) if pe else empty_tables()
    p[P.PE_WHOLE] = 1.0 if pe and whole_teeth(tables) else 0.0
    bearings = np.zeros((2, N_BEARING))
    if params["supports.bearing_model"] == "ball":
        p[P.BALL] = 1.0
        # the static equilibrium's first solve takes the supports as linear springs of
        # the ball bearings' stiffness at their static loads (model/equilibrium.py)
        bearings, p[P.KXY] = bearing_rows(params, p)
    return Packed(p, _fractal_table(*fractal), sp, tables, bearings=bearings)


def _fractal_table(counts: np.ndarray, amps: np.ndarray) -> np.ndarray:
    """The fractal table of a surface, built once per surface (a live update reuses it)."""
    return _fractal_table_for(tuple(counts), tuple(amps))


@functools.lru_cache(maxsize=8)
def _fractal_table_for(counts: tuple, amps: tuple) -> np.ndarray:
    return fractal_table(np.array(counts), np.array(amps))  # shared: the kernels only read


def _per_gear(effects: Mapping[str, Any], fields: tuple[str, str]
              ) -> tuple[float, float, float, float]:
    """The two ``fields`` of the pinion's and the gear's effect (zeros without one)."""
    out: list[float] = []
    for body in GEARS:
        e = effects.get(body)
        out += [getattr(e, f) for f in fields] if e is not None else [0.0, 0.0]
    return out[0], out[1], out[2], out[3]


def _pitch_offsets(params: Values) -> tuple[float, float, float, float]:
    """(e1 m, phi1 rad, e2 m, phi2 rad): the pinion's and the gear's pitch offsets."""
    return _per_gear(faults.pitch_offsets(params), ("distance", "angle"))


def _rotating_forces(params: Values) -> tuple[float, float, float, float]:
    """(U1 kg m, psi1 rad, U2 kg m, psi2 rad): the pinion's and the gear's rotating
    forces (model/damage.RotatingForce)."""
    return _per_gear(faults.rotating_forces(params), ("mass_radius", "angle"))


def _coupling_forces(params: Values) -> tuple[float, float]:
    """(a, b) = A (cos phase, sin phase) (N) of the pinion's coupling force
    (model/damage.CouplingForce): F_x = a cos 2 theta1 + b sin 2 theta1, F_y = a sin 2
    theta1 - b cos 2 theta1."""
    forces = faults.coupling_forces(params)
    if set(forces) - {"pinion"}:
        raise ValueError("a coupling force on the gear: only the pinion's drive has one")
    f = forces.get("pinion")
    if f is None:
        return 0.0, 0.0
    return f.amplitude * math.cos(f.phase), f.amplitude * math.sin(f.phase)


# and the tooth faults' keys
_TABLE_KEYS = ("gear.", "material.", "mesh.face_slices", "mesh.fillet_foundation")


def mesh_tables(params: Values) -> MeshTables:
    """The potential-energy tables of a parameter set, built once per geometry and tooth
    damage (a live update that changes no gear, material, slicing or tooth fault key
    reuses them)."""
    return _tables_for(_table_key(params))


def _table_key(params: Values, healthy: bool = False) -> tuple:
    """The keys the tables depend on, as a hashable tuple (``healthy``: with every fault
    severity at zero)."""
    values = dict(params)
    if healthy:
        values.update(faults.healthy_values())
    tooth = set(faults.tooth_fault_keys())
    return tuple((k, v if not isinstance(v, list) else tuple(v))
                 for k, v in sorted(values.items())
                 if k.startswith(_TABLE_KEYS) or k in tooth)


@functools.lru_cache(maxsize=8)
def _tables_for(key: tuple) -> MeshTables:
    return build_tables(dict(key))[0]
