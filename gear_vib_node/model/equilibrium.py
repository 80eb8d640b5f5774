"""The static equilibrium a run starts from, and the refusal of loads it cannot carry.

The gears at rest under gravity and the mean load, with the cycle-mean mesh stiffness,
no friction, no fractal backlash and no speed fluctuation: the state the pinion's steady
rotation starts from without the long transient of zero displacement (the supports
deflect by tenths of a millimetre).

Method: Newton's method on the generalised force balance (finite-difference Jacobian)
from a start with the teeth pressed together. Where that fails (a soft support lets the
centres part so far that the balance bends strongly), a continuation in the load: the
torque and gravity are scaled from a small fraction up to the full load, each step from
the last solution, the step halved on failure and grown on success. If the continuation
stalls below the full load, the pair cannot carry it: the supports let the centres part
until the path of contact vanishes (or the teeth leave contact), and ``NoEquilibriumError``
says so, with the largest load that was carried.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.ball_start import ball_equilibrium
from gear_vib_node.model.equations import evaluate, load_torque, workspace
from gear_vib_node.model.packing import Packed
from gear_vib_node.model.slots import N_AUX, N_DOF, N_STATE, OUT, P, nominal_mesh_force

NEWTON_ITERATIONS = 50
FD_STEP_M = 1e-9  # central-difference step of the Jacobian (m)
PRESS_M = 2e-3  # the start's compression beyond the backlash (m): well inside contact
MIN_LOAD_STEP = 1e-4  # continuation gives up below this fraction of the load
FIRST_LOAD = 1e-3  # the continuation's first fraction of the load


MIN_CONTACT_RATIO = 1.0


def contact_ratio(m: Packed, aux: np.ndarray) -> float:
    """Total contact ratio (transverse + overlap) at the centre distance and working
    pressure angle of the channels ``aux``."""
    p = m.p
    z_act = p[P.SQ1O] + p[P.SQ2O] - aux[OUT.CENTRE_DISTANCE] * math.sin(aux[OUT.PRESSURE_ANGLE])
    return (z_act + p[P.WIDTH] * p[P.TAN_BB]) / p[P.PBT]


def shaft_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Distance (m) between the shafts' centres at the displacements q."""
    return math.hypot(q[0] - q[3] + p[P.CX0], q[1] - q[4] + p[P.CY0])


class NoEquilibriumError(ParamError):
    """The parameters admit no static equilibrium: the teeth cannot carry the load."""


@dataclass(frozen=True)
class _Balance:
    """The generalised force balance r(q) (N) of a Packed set at zero velocity."""

    m: Packed
    masses: np.ndarray

    @classmethod
    def of(cls, m: Packed, load: float = 1.0) -> _Balance:
        """The balance with the mean stiffness, no friction, no fractal, no speed
        fluctuation, no unbalance, no misalignment, and the load torque and gravity scaled
        by ``load``."""
        p = m.p.copy()
        p[P.MEANK], p[P.FRICTION], p[P.FRACTAL] = 1.0, 0.0, 0.0
        p[P.UNB] = 0.0  # a rotating force has no static part
        p[P.MIS] = 0.0  # nor has a coupling's, turning at twice the shaft's angle
        # the load at the start (a profile's or a random load's value there), held
        p[P.T2] = load_torque(p[P.TREF], m) * load
        p[P.G] *= load
        still = m._replace(p=p, speed=np.zeros((2, 0)), motion=np.zeros((4, 0)),
                           load=np.zeros((3, 0)), noise=np.zeros(0))
        masses = np.array([p[P.M1]] * 3 + [p[P.M2]] * 3 + [p[P.GEAR_MASS_EQ]])
        return cls(still, masses)

    def residual(self, q: np.ndarray, ws, dydt: np.ndarray, aux: np.ndarray) -> np.ndarray:
        """Net generalised force (N) on each coordinate at rest at q; aux gets the channels."""
        y = np.concatenate([q, np.zeros(N_DOF)])
        evaluate(0.0, y, self.m, ws, dydt, aux)
        return dydt[N_DOF:] * self.masses

    def physical(self, q: np.ndarray, aux: np.ndarray) -> bool:
        """A balance of a running mesh, on the physical branch: a drive-flank contact force
        under load; the shafts not closer than the supports' gravity sag allows (the
        radial tooth force pushes them apart: a balance with the centres pushed together
        is a spurious root of the non-smooth geometry; the shafts', since a run-out moves
        the pitch centres on its own); and a total contact ratio of at least
        MIN_CONTACT_RATIO at the parted pitch centres (below it the teeth would lose
        contact in every mesh cycle: the pair does not carry the load)."""
        p = self.m.p
        if p[P.T2] > 0.0 and not aux[OUT.MESH_FORCE] > 0.0:
            return False
        sag = abs(p[P.M1] - p[P.M2]) * p[P.G] / p[P.KXY]
        if shaft_distance(p, q) < p[P.D0] - sag - 1e-9:
            return False
        return contact_ratio(self.m, aux) >= MIN_CONTACT_RATIO

    def tolerance(self, tol_n: float) -> float:
        """Largest residual (N) taken as balance: tol_n times the weights (at least 1 N),
        but never below what rounding leaves of the mesh force (1e-11 of it)."""
        mesh = nominal_mesh_force(self.m.p)
        return max(tol_n * max(1.0, float(np.max(self.masses)) * 10.0), 1e-11 * mesh)


def _predictor(m: Packed) -> np.ndarray:
    """A start well inside drive-flank contact.

    In contact the balance is nearly linear in q (only psi and the backlash bend it), so
    Newton from any point with the teeth pressed together lands next to the solution in
    one step; PRESS_M of compression keeps the start in contact whatever the supports do.
    """
    q = np.zeros(N_DOF)
    q[6] = -(m.p[P.B0] + PRESS_M) / m.p[P.COSB]  # delta_L = -u2 cos(beta) at centred gears
    return q


def _newton(bal: _Balance, q: np.ndarray, tol_n: float, damped: bool) -> np.ndarray | None:
    """Newton's method from q; None if it does not converge. ``damped`` adds a backtracking
    line search on the residual and least squares where the Jacobian is singular."""
    ws = workspace()
    dydt = np.empty(N_STATE)
    aux = np.empty(N_AUX)
    tol = bal.tolerance(tol_n)
    for _ in range(NEWTON_ITERATIONS):
        r = bal.residual(q, ws, dydt, aux)
        if not np.all(np.isfinite(r)):
            return None
        if np.max(np.abs(r)) < tol:
            return q if bal.physical(q, aux) else None
        jac = np.empty((N_DOF, N_DOF))
        for j in range(N_DOF):
            dq = np.zeros(N_DOF)
            dq[j] = FD_STEP_M
            jac[:, j] = (bal.residual(q + dq, ws, dydt, aux)
                         - bal.residual(q - dq, ws, dydt, aux)) / (2 * FD_STEP_M)
        if not damped:
            try:
                q = q - np.linalg.solve(jac, r)
            except np.linalg.LinAlgError:
                return None
            continue
        step = np.linalg.lstsq(jac, r, rcond=None)[0]
        q = _line_search(bal, q, step, float(np.linalg.norm(r)), ws, dydt, aux)
        if q is None:
            return None
    return None


def _line_search(bal: _Balance, q: np.ndarray, step: np.ndarray, r_norm: float, ws,
                 dydt: np.ndarray, aux: np.ndarray) -> np.ndarray | None:
    """q - a step, a = 1, 1/2, ...: the first that lowers the residual's norm."""
    a = 1.0
    while a > 1e-6:
        trial = q - a * step
        r = bal.residual(trial, ws, dydt, aux)
        if np.all(np.isfinite(r)) and np.linalg.norm(r) < r_norm:
            return trial
        a *= 0.5
    return None


def static_equilibrium(m: Packed, tol_n: float = 1e-7) -> np.ndarray:
    """The initial state (14, or 24 with the ball supports): the static equilibrium,
    velocities zero.

    Raises NoEquilibriumError when the pair cannot carry the load (see the module docstring).
    """
    if m.p[P.BALL] > 0.5:
        # the linear springs of model/ball_supports.py first, then the journals
        p = m.p.copy()
        p[P.BALL] = 0.0
        q = static_equilibrium(m._replace(p=p), tol_n)[:N_DOF]
        return ball_equilibrium(m, _Balance.of(m).m, q, tol_n)
    full = _Balance.of(m)
    q = _newton(full, _predictor(m), tol_n, damped=False)
    if q is None:
        q = _newton(full, _predictor(m), tol_n, damped=True)
    if q is None:
        q = _continuation(m, tol_n)
    return np.concatenate([q, np.zeros(N_DOF)])


def _continuation(m: Packed, tol_n: float) -> np.ndarray:
    """The load raised in steps from FIRST_LOAD to 1, each Newton solve from the last."""
    load, step = 0.0, FIRST_LOAD
    q = _predictor(m)
    while load < 1.0:
        target = min(1.0, load + step)
        q_new = _newton(_Balance.of(m, target), q, tol_n, damped=True)
        if q_new is not None:
            load, q = target, q_new
            step *= 2.0
            continue
        step *= 0.5
        if step < MIN_LOAD_STEP:
            raise _no_equilibrium(m, load, q)
    return q


def _no_equilibrium(m: Packed, load: float, q: np.ndarray) -> NoEquilibriumError:
    """The refusal, with what was carried and why no more."""
    p = m.p
    torque_nm = p[P.T2] * p[P.RATIO]
    parted_mm = (shaft_distance(p, q) - p[P.D0]) * 1e3
    carried = f"about {load * torque_nm:.3g} N*m" if load > 0 else "no part of it"
    return NoEquilibriumError(
        f"operating.pinion_torque: {torque_nm:g} N*m has no static equilibrium: the pair "
        f"carries {carried} (its centres then part by {parted_mm:.3g} mm); beyond that the "
        f"contact ratio falls below {MIN_CONTACT_RATIO:g}; allowed: a lower torque, stiffer "
        "supports.* or a larger gear.module_mm")
