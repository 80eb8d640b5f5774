"""A run: parameters -> static equilibrium -> chunks of channels on the uniform output grid.

Time origin: t = 0 s is the start of the run, from the static equilibrium, with the
pinion's angle theta1(0) = 0. Output sample k sits at exactly t_k = k / fs; chunks are
consecutive ranges of k, so the time column never drifts, gaps or repeats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gear_vib_node.model.equations import (
    A_DTE,
    I_FRACTAL,
    I_FRICTION,
    I_MEANK,
    I_OMEGA1,
    I_Z1,
    N_AUX,
    N_DOF,
    N_STATE,
    OUTPUTS,
    evaluate,
    pack,
    pinion_motion,
    scratch,
)
from gear_vib_node.params import Params
from gear_vib_node.solver import (
    S_NFEV,
    S_REJECTED,
    S_STEPS,
    SolverState,
    advance_to,
    tolerance_vector,
)


@dataclass
class Chunk:
    """Consecutive output samples: ``t`` (s), the state rows and every channel by name."""

    first_index: int
    t: np.ndarray
    states: np.ndarray
    values: np.ndarray  # (n, N_AUX), columns in OUTPUTS order

    def __len__(self) -> int:
        return self.t.size

    def channel(self, name: str) -> np.ndarray:
        """One channel's samples (a view); ``t`` is a channel too."""
        if name == "t":
            return self.t
        return self.values[:, OUTPUTS.index(name)]

    def channels(self) -> dict[str, np.ndarray]:
        """All channels by name, ``t`` first."""
        out = {"t": self.t}
        out.update({name: self.values[:, i] for i, name in enumerate(OUTPUTS)})
        return out


@dataclass
class SteadyReport:
    """Outcome of the steady-state search: whether it converged, after how many mesh
    cycles, the last cycle-to-cycle difference (m), and the time (s) the solver reached
    (whole batches of cycles are run; output resumes after ``t_end``)."""

    converged: bool
    cycles: int
    last_difference_m: float
    t_end: float


class Simulation:
    """Steps the model on the output grid, chunk after chunk, from its static equilibrium."""

    def __init__(self, params: Params):
        self.params = params
        self.fs = float(params["output.sample_rate_hz"])
        self.p, self.fr, self.sp = pack(params)
        self.rtol = float(params["solver.rtol"])
        self.atol = tolerance_vector(float(params["solver.atol"]))
        self.max_step = float(params["solver.max_step_s"])
        y0 = static_equilibrium(self.p, self.fr, self.sp)
        self.state = SolverState.start(0.0, y0, h0=min(1e-6, self.max_step))
        self.next_index = 0

    # ---- time ----------------------------------------------------------------------
    @property
    def t_next(self) -> float:
        """Time (s) of the next output sample."""
        return self.next_index / self.fs

    @property
    def mesh_period(self) -> float:
        """Nominal mesh period 2 pi / (Omega1 Z1) (s)."""
        return 2.0 * math.pi / (self.p[I_OMEGA1] * self.p[I_Z1])

    def solver_stats(self) -> dict[str, int]:
        """Accepted and rejected steps and right-hand-side evaluations so far."""
        sc = self.state.scalars
        return {"steps": int(sc[S_STEPS]), "rejected": int(sc[S_REJECTED]),
                "rhs_evaluations": int(sc[S_NFEV])}

    # ---- stepping ------------------------------------------------------------------
    def run_samples(self, n: int) -> Chunk:
        """The next ``n`` output samples."""
        k = np.arange(self.next_index, self.next_index + n, dtype=np.int64)
        t = k / self.fs
        states, values = advance_to(self.state, t, self.p, self.fr, self.sp, self.rtol,
                                    self.atol, self.max_step)
        chunk = Chunk(self.next_index, t, states, values)
        self.next_index += n
        return chunk

    def run_for(self, duration: float) -> Chunk:
        """The samples in the next ``duration`` seconds (rounded to whole samples)."""
        return self.run_samples(int(round(duration * self.fs)))

    def skip(self, duration: float) -> None:
        """Advance ``duration`` seconds without output (a transient to discard)."""
        t_end = self.t_next + duration
        advance_to(self.state, np.array([t_end]), self.p, self.fr, self.sp, self.rtol,
                   self.atol, self.max_step)
        self.resume_after(t_end)

    def settle(self, tol_m: float, max_s: float, points_per_cycle: int = 64,
               cycles_per_batch: int = 16) -> SteadyReport:
        """Run whole mesh cycles until two consecutive ones of dte_loa differ < tol_m.

        The paper's criterion. Gives up after ``max_s`` simulated seconds (chaotic or
        multi-periodic motion never satisfies it) and says so in the report.
        """
        tm = self.mesh_period
        t0 = self.t_next
        prev: np.ndarray | None = None
        cycles = 0
        diff = math.inf
        while cycles * tm < max_s:
            i = np.arange(cycles_per_batch * points_per_cycle) + 1
            t = t0 + (cycles * points_per_cycle + i) * (tm / points_per_cycle)
            _, values = advance_to(self.state, t, self.p, self.fr, self.sp, self.rtol,
                                   self.atol, self.max_step)
            dte = values[:, A_DTE].reshape(cycles_per_batch, points_per_cycle)
            for cyc in dte:
                cycles += 1
                if prev is not None:
                    diff = float(np.max(np.abs(cyc - prev)))
                    if diff < tol_m:
                        self.resume_after(t[-1])
                        return SteadyReport(True, cycles, diff, t[-1])
                prev = cyc
        self.resume_after(t[-1])
        return SteadyReport(False, cycles, diff, float(t[-1]))

    def resume_after(self, t_end: float) -> None:
        """Continue the output grid at the first sample after t_end."""
        self.next_index = max(self.next_index, int(math.floor(t_end * self.fs)) + 1)

    def restart(self) -> None:
        """Start again from the static equilibrium at the current time, keeping the output
        grid and the pinion's angle: the recovery after a solver failure."""
        t_now = self.t_next
        theta1, _, _ = pinion_motion(t_now, self.p, self.sp)
        self.p, self.fr, self.sp = pack(self.params, theta1_ref=theta1, t_ref=t_now)
        y0 = static_equilibrium(self.p, self.fr, self.sp)
        self.state = SolverState.start(t_now, y0, h0=min(1e-6, self.max_step))

    # ---- live changes ----------------------------------------------------------------
    def update(self, params: Params) -> None:
        """Apply new parameters from the end of the solver's current step, keeping the state
        and the pinion's angle continuous (no reset, no jump in the mesh phase)."""
        t_switch = self.state.t
        theta1, _, _ = pinion_motion(t_switch, self.p, self.sp)
        p, fr, sp = pack(params, theta1_ref=theta1, t_ref=t_switch)
        self.params, self.p, self.fr, self.sp = params, p, fr, sp
        self.rtol = float(params["solver.rtol"])
        self.atol = tolerance_vector(float(params["solver.atol"]))
        self.max_step = float(params["solver.max_step_s"])


def static_equilibrium(p: np.ndarray, fr: np.ndarray, sp: np.ndarray,
                       tol_n: float = 1e-7, max_iter: int = 50) -> np.ndarray:
    """The state at rest under gravity and load, with the cycle-mean mesh stiffness.

    Newton's method on the generalised force balance (friction and fractal backlash off,
    velocities zero), from a linear predictor in which the teeth are in contact.
    Returns the 14-vector of the initial state (velocities zero).
    """
    ps = p.copy()
    ps[I_MEANK], ps[I_FRICTION], ps[I_FRACTAL] = 1.0, 0.0, 0.0
    sig, wlo, whi = scratch()
    dydt = np.empty(N_STATE)
    aux = np.empty(N_AUX)
    masses = _mass_vector(p)

    def residual(q: np.ndarray) -> np.ndarray:
        y = np.concatenate([q, np.zeros(N_DOF)])
        evaluate(0.0, y, ps, fr, sp, sig, wlo, whi, dydt, aux)
        return dydt[N_DOF:] * masses

    q = _predictor(ps)
    scale = max(1.0, float(np.max(np.abs(masses)) * 10.0))
    for _ in range(max_iter):
        r = residual(q)
        if np.max(np.abs(r)) < tol_n * scale:
            break
        jac = np.empty((N_DOF, N_DOF))
        for j in range(N_DOF):
            dq = np.zeros(N_DOF)
            dq[j] = 1e-9
            jac[:, j] = (residual(q + dq) - residual(q - dq)) / 2e-9
        q = q - np.linalg.solve(jac, r)
    else:
        raise RuntimeError("static equilibrium did not converge; check loads and stiffnesses")
    return np.concatenate([q, np.zeros(N_DOF)])


def _mass_vector(p: np.ndarray) -> np.ndarray:
    from gear_vib_node.model.equations import I_M1, I_M2, I_MU2

    m1, m2 = p[I_M1], p[I_M2]
    return np.array([m1, m1, m1, m2, m2, m2, p[I_MU2]])


def _predictor(ps: np.ndarray) -> np.ndarray:
    """A start for Newton well inside drive-flank contact.

    In contact the balance is nearly linear in q (only psi and the backlash bend it), so
    Newton from any point with the teeth pressed together lands next to the solution in
    one step; 2 mm of compression keeps the start in contact whatever the supports do.
    """
    from gear_vib_node.model.equations import I_B0, I_COSB

    q = np.zeros(N_DOF)
    q[6] = -(ps[I_B0] + 2e-3) / ps[I_COSB]  # delta_L = -u2 cos(beta) at centred gears
    return q

