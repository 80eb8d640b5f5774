"""The static equilibrium with the ``ball`` supports: the 7 coordinates of the linear
model and each body's journal (x, y), at rest with the balls where they are at the start.

The linear model's equilibrium comes first, its supports springs of the bearings' secant
stiffness at their static loads in series with the shafts (model/ball_supports.py). Each
journal then takes the place where its balls carry that support force and its weight, and
Newton's method on all 11 coordinates, from there, removes what the linear springs left
(the balls' stiffness is not the secant one the loads were estimated with).
"""

from __future__ import annotations

import numpy as np

from gear_vib_node.model.bearing import static_load
from gear_vib_node.model.equations import evaluate, pinion_motion, workspace
from gear_vib_node.model.packing import Packed
from gear_vib_node.model.slots import (
    J_POS,
    J_VEL,
    LAG,
    N_AUX,
    N_DOF,
    N_STATE,
    N_STATE_BALL,
    B,
    P,
)

POSITIONS = np.r_[0:N_DOF, J_POS:J_VEL]
RATES = np.r_[N_DOF:N_STATE, J_VEL:LAG]
FD_STEP_M = 1e-10  # central-difference step (m): well inside a ball's 1-20 um contact
ITERATIONS = 30


def journals_placed(m: Packed, q: np.ndarray) -> np.ndarray:
    """The 24-state at rest from the linear solution q (7): each journal where its balls
    carry the linear support's force and the journal's weight, each body its shaft's
    stretch beyond the journal."""
    y = np.zeros(N_STATE_BALL)
    y[:N_DOF] = q
    p = m.p
    th1 = pinion_motion(0.0, m)[0]
    for body in (0, 1):
        row = m.bearings[body]
        force = p[P.KXY] * q[3 * body: 3 * body + 2]
        load = force - np.array([0.0, row[B.MJ] * p[P.G]])
        theta = th1 if body == 0 else -th1 * p[P.RATIO]
        u = static_load(row, load, row[B.PHI0] + row[B.CAGE] * theta)
        y[J_POS + 2 * body: J_POS + 2 * body + 2] = u
        y[3 * body: 3 * body + 2] = u + force / row[B.KJ]
    return y


def ball_equilibrium(m: Packed, still: Packed, q: np.ndarray, tol_n: float) -> np.ndarray:
    """The 24-state at rest; ``still`` is ``m`` as the static balance reads it (mean
    stiffness, no friction), q the linear supports' solution."""
    y = journals_placed(m, q)
    masses = np.r_[[still.p[P.M1]] * 3, [still.p[P.M2]] * 3, still.p[P.GEAR_MASS_EQ],
                   [m.bearings[0, B.MJ]] * 2, [m.bearings[1, B.MJ]] * 2]
    ws = workspace()
    dydt = np.empty(N_STATE_BALL)
    aux = np.empty(N_AUX)

    def residual(x: np.ndarray) -> np.ndarray:
        trial = y.copy()
        trial[POSITIONS] = x
        evaluate(0.0, trial, still, ws, dydt, aux)
        return dydt[RATES] * masses

    x = y[POSITIONS].copy()
    for _ in range(ITERATIONS):
        r = residual(x)
        if np.max(np.abs(r)) < tol_n * max(1.0, 10.0 * float(np.max(masses))):
            break
        jac = np.empty((x.size, x.size))
        for j in range(x.size):
            dx = np.zeros(x.size)
            dx[j] = FD_STEP_M
            jac[:, j] = (residual(x + dx) - residual(x - dx)) / (2 * FD_STEP_M)
        x = x - np.linalg.lstsq(jac, r, rcond=None)[0]
    y[POSITIONS] = x
    return y
