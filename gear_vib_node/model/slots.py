"""The slots of the arrays the compiled kernels exchange: the packed scalar parameters
(``P``) and the channels of one output sample (``OUT``), and the size of the state.

Constants, and the one figure read straight off the packed vector that the fault kinds
and the packing both need, so that every kernel and whoever packs or reads their arrays
share them without importing each other.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from gear_vib_node.model.outputs import OUTPUTS

N_STATE = 14
N_DOF = 7

# Slots of the packed scalar vector p, in order. The names say what each holds; the
# comment of ``pack`` gives the units. The INV_ slots hold reciprocals (and LOAD_NU
# BK_LOAD_CONSTANT / nu0), so that the right-hand side multiplies where it would divide
# by a parameter: a division is a dozen cycles the next stage of a step waits on.
P = IntEnum("P", [
    "R1B", "R2B", "RBSUM", "CX0", "CY0", "D0", "ALPHA_T", "INV_AT", "COS_AT", "SIN_AT",
    "COS_B0", "SIN_B0", "COSB", "SINB", "SIGNB", "TAN_BB", "COS_BB", "PBT", "WIDTH", "SQ1O",
    "SQ2O", "Z1", "RATIO", "PRESENT", "M1", "M2", "GEAR_MASS_EQ", "J1", "J2", "KXY", "KZ",
    "CXY1", "CZ1", "CXY2", "CZ2", "KU", "CM", "B0", "RA", "FRACTAL", "FRICTION",
    "BKPREF", "VMIN", "MUMIN", "MUMAX", "G", "OMEGA1", "TH1REF", "TREF", "FLUCTW",
    "T2", "MEANK", "PE", "Z2", "ECC", "E1", "PHI1", "E2", "PHI2", "PE_WHOLE", "NOISE_T0",
    "NOISE_DT", "INV_M1", "INV_M2", "INV_MEQ", "INV_R2B", "INV_TAN_BB", "INV_COS_BB",
    "LOAD_NU", "INV_VEPS", "INV_PBT", "UNB", "U1", "PSI1", "U2", "PSI2",
], start=0)
N_PARAM = len(P)

# Slots of the per-sample output vector: the channels of signals.OUTPUTS, in order
OUT = IntEnum("OUT", [name.upper() for name in OUTPUTS], start=0)
N_AUX = len(OUT)


def nominal_mesh_force(p: np.ndarray) -> float:
    """The static mesh force (N) along the line of action that carries the load torque:
    T2 / (r_b2 cos beta); ``p`` the packed parameter vector."""
    return abs(p[P.T2]) / (p[P.R2B] * p[P.COSB])
