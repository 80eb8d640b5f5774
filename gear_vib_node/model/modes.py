"""Natural frequencies of the linearised model: the support modes that set the resonance
speeds (the paper's Fig. 8), and the highest mode, which sets the solver's smallest step.

The linearisation keeps the teeth in contact with the cycle-mean (ISO) mesh stiffness
along the nominal line of action (the traditional model's fixed geometry), no damping.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.model.geometry import geometry_of
from gear_vib_node.model.packing import Values, mean_mesh_stiffness, support_stiffness_xy


def linear_system(params: Values) -> tuple[np.ndarray, np.ndarray]:
    """(M, K) of q = [x1, y1, z1, x2, y2, z2, u2]: kg and N/m (u2 in m on the base circle)."""
    geo = geometry_of(params)
    psi, cb, sb = geo.alpha_t, math.cos(geo.beta), math.sin(geo.beta)
    g = np.array([-math.sin(psi) * cb, -math.cos(psi) * cb, -sb, math.sin(psi) * cb,
                  math.cos(psi) * cb, sb, -cb])
    m1, m2 = params["mass.pinion_kg"], params["mass.gear_kg"]
    m_eq = params["mass.gear_inertia_kgmm2"] * 1e-6 / geo.r2b**2
    kxy, kz = support_stiffness_xy(params), params["supports.axial_stiffness"]
    mass = np.diag([m1] * 3 + [m2] * 3 + [m_eq])
    stiff = np.diag([kxy, kxy, kz, kxy, kxy, kz, 0.0])
    stiff = stiff + mean_mesh_stiffness(params) * np.outer(g, g)
    return mass, stiff


def natural_frequencies(params: Values) -> np.ndarray:
    """The seven natural frequencies (Hz) of the linearised model, ascending."""
    mass, stiff = linear_system(params)
    lam = np.linalg.eigvals(np.linalg.solve(mass, stiff))
    return np.sort(np.sqrt(np.abs(lam.real))) / (2.0 * math.pi)
