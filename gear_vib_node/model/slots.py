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
    "LOAD_NU", "INV_VEPS", "INV_PBT", "UNB", "U1", "PSI1", "U2", "PSI2", "BALL",
    "MIS", "MIS_A", "MIS_B",
], start=0)
N_PARAM = len(P)

# The ball supports' state, after the linear model's 14 (model/bearing.py): each body's
# journal (the inner ring and the shaft's end) x, y (m), their rates, and each cage's lag
# behind its nominal angle (rad): J_POS + 2 b, J_VEL + 2 b, LAG + b for body b.
J_POS, J_VEL, LAG = 14, 18, 22
N_STATE_BALL = 24
# With the ball supports, the output rows carry each bearing's force on the housing
# (x, y; pinion's then gear's, N) after the state: the channels' evaluation at each
# output sample writes them (model/bearing.support_rates)
HOUSING = N_STATE_BALL

# Slots of one bearing's packed row (model/bearing.py, ``Packed.bearings``): its balls,
# contact constant (N/m^1.5), radial clearance (m), cage and spin ratios, ball 0's angle
# at t = 0, the race contact radii and the relative radii a defect's edges are met with
# (m), the defect (DEFECT 0 none, 1 outer race, 2 inner race, 3 ball; half width and
# depth in m, angle in rad), the cage slip (relative std, seed), the journal's mass (kg)
# and reciprocal, the shaft's stiffness (N/m) and damping (N*s/m), the contact damping
# (N*s/m), the ball radius (m) and the balls' pitch in the cage (rad) and its reciprocal;
# then the table of the balls' angles in the cage.
B = IntEnum("B", [
    "Z", "KC", "CR", "CAGE", "SPIN", "PHI0", "RO", "RI", "RXO", "RXI",
    "DEFECT", "HALF_W", "DEPTH", "ANGLE", "SLIP", "SEED", "MJ", "INV_MJ", "KJ", "CS", "CB",
    "RB", "PITCH", "INV_PITCH",
], start=0)
# after the named slots, each ball's angle in the cage, cos then sin (MAX_BALLS each)
MAX_BALLS = 60
B_TABLE = len(B)
N_BEARING = B_TABLE + 2 * MAX_BALLS


def output_width(p: np.ndarray) -> int:
    """The width of an output row of packed parameters ``p``: the state, and with the ball
    supports each bearing's force on the housing after it (HOUSING)."""
    return N_STATE_BALL + 4 if p[P.BALL] > 0.5 else N_STATE


def state_size(p: np.ndarray) -> int:
    """The size of the state of packed parameters ``p``: the linear supports' 14, or the
    ball supports' 24."""
    return N_STATE_BALL if p[P.BALL] > 0.5 else N_STATE

# Slots of the per-sample output vector: the channels of signals.OUTPUTS, in order
OUT = IntEnum("OUT", [name.upper() for name in OUTPUTS], start=0)
N_AUX = len(OUT)


def nominal_mesh_force(p: np.ndarray) -> float:
    """The static mesh force (N) along the line of action that carries the load torque:
    T2 / (r_b2 cos beta); ``p`` the packed parameter vector."""
    return abs(p[P.T2]) / (p[P.R2B] * p[P.COSB])
