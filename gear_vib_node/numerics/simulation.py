"""A run: parameters -> static equilibrium -> chunks of channels on the uniform output grid.

Time origin: t = 0 s is the start of the run, from the static equilibrium, with the
pinion's angle theta1(0) = 0. Output sample k sits at exactly t_k = k / fs; chunks are
consecutive ranges of k, so the time column never drifts, gaps or repeats.

Besides the grid, ``sample`` gives the state and channels at any later times (Poincare
sections, steady-state cycles), and ``fork`` an independent copy (a second trajectory for
the Lyapunov exponent). The packed parameter arrays the kernels read stay private.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params
from gear_vib_node.config.scenario import Action, Scenario, scenario_of
from gear_vib_node.contract.channels import CONDITION, condition_row
from gear_vib_node.jit import kernel
from gear_vib_node.model.equations import pinion_motion
from gear_vib_node.model.equilibrium import static_equilibrium
from gear_vib_node.model.feasibility import check_modes
from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.model.packing import Packed, pack
from gear_vib_node.model.slots import OUT, P, state_size
from gear_vib_node.numerics.dopri5 import (
    S_HLAST,
    S_NFEV,
    S_REJECTED,
    S_STEPS,
    SolverState,
    advance_to,
    tolerance_vector,
)
from gear_vib_node.numerics.profiles import (
    LoadProfile,
    RandomLoad,
    SpeedProfile,
    held,
    load_at,
    speed_at,
)

FIRST_STEP_S = 1e-6  # the first trial step of a fresh start (s); the controller adapts it
# parameters that never reach the model: a live change of them leaves the solver alone
NOT_MODEL_KEYS = ("realtime.", "node.", "record.", "qos.", "diagnostics.", "spectrum.",
                  "operating.speed_ramp_rpm_per_s", "scenario.", "tacho.", "sensor.",
                  "housing.", "daq.")
SPEED, TORQUE = "operating.speed_rpm", "operating.pinion_torque"
RPM = 60.0 / (2.0 * math.pi)  # rpm per rad/s


@dataclass
class Chunk:
    """Consecutive output samples: ``t`` (s), the state rows and every channel by name."""

    first_index: int
    t: np.ndarray
    states: np.ndarray  # the state rows; with the ball supports, then their housing forces
    values: np.ndarray  # (n, N_AUX), columns in OUTPUTS order
    params: Params | None = None  # the parameters in force at its end
    condition: np.ndarray | None = None  # rows of signals.CONDITION: at its start, changes

    def condition_rows(self) -> np.ndarray:
        """The ground truth: one row at the chunk's start and one at each change in it."""
        if self.condition is not None:
            return self.condition
        return np.array([condition_row(self.params, float(self.t[0]))])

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

    def table(self) -> np.ndarray:
        """The samples as one (n, 1 + N_AUX) array: ``t``, then OUTPUTS in order."""
        return np.column_stack([self.t, self.values])

    def gather(self, columns: np.ndarray, out: np.ndarray) -> None:
        """``out[:] = table()[:, columns]`` (out: n rows by len(columns)), in one compiled
        pass without the table: the node writes each topic's samples this way straight
        into its message (wire.multiarray_buffer)."""
        _gather(self.t, np.ascontiguousarray(self.values), columns, out)


@kernel
def _gather(t: np.ndarray, values: np.ndarray, columns: np.ndarray, out: np.ndarray) -> None:
    """out[r, j] = t[r] where columns[j] is 0, else values[r, columns[j] - 1]."""
    for r in range(out.shape[0]):
        for j in range(columns.size):
            c = columns[j]
            out[r, j] = t[r] if c == 0 else values[r, c - 1]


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

    def __init__(self, params: Params, _state: SolverState | None = None,
                 _packed: Packed | None = None, scenario: Scenario | None = None):
        self.fs = float(params["output.sample_rate_hz"])
        self.scenario = scenario if scenario is not None else scenario_of(params)
        self._pending: list[Action] = []  # scenario actions (and ramp steps) to come
        self._queued_until = -math.inf  # scenario actions are queued up to this time (s)
        self._motion = np.zeros((4, 0))  # the speed profile in force (none: constant)
        self._load = np.zeros((3, 0))  # the load profile in force (none: constant)
        self._noise = RandomLoad.of(params)
        self._changes: list[tuple[int, np.ndarray]] = []  # condition rows since a chunk began
        self._base = params  # the set given from outside; updates are diffed against it
        self.params = self._at_start(params)
        if _packed is None:
            check_modes(self.params)
        self.max_step = float(params["solver.max_step_s"])
        self._packed = self._pack(self.params) if _packed is None else _packed
        self._set_tolerances(float(params["solver.rtol"]), float(params["solver.atol"]))
        if _state is None:
            _state = SolverState.start(0.0, static_equilibrium(self._packed),
                                       h0=min(FIRST_STEP_S, self.max_step))
        self.state = _state
        self.next_index = 0
        self._last: tuple[float, np.ndarray] | None = None  # the last output (t s, state)

    def _at_start(self, params: Params) -> Params:
        """The parameters at t = 0: the scenario's sets at its very start applied."""
        self._queue_actions(0.0)
        while self._pending and self._index_of(self._pending[0]) <= 0:
            action = self._pending.pop(0)
            if action.is_ramp:
                self._pending.insert(0, action)  # ramps start from the first sample
                break
            params = params.updated(action.values)
        return params

    def _pack(self, params: Params, theta1_ref: float = 0.0, t_ref: float = 0.0) -> Packed:
        """The kernels' arrays: the parameters, the profiles in force, the random load
        over the coming step."""
        m = pack(params, theta1_ref=theta1_ref, t_ref=t_ref)._replace(
            motion=self._motion, load=self._load)
        return self._with_noise(m, t_ref, t_ref)

    def _with_noise(self, m: Packed, t_lo: float, t_hi: float) -> Packed:
        """``m`` with the random load's samples covering [t_lo, t_hi] (s): the kernel
        reads sample i at t / dt - i0, the same index however the window is cut."""
        if self._noise is None:
            return m
        i0, values = self._noise.window(t_lo, t_hi)
        p = m.p.copy()
        p[P.NOISE_T0], p[P.NOISE_DT] = float(i0), self._noise.dt
        return m._replace(p=p, noise=values * p[P.Z2] / p[P.Z1])

    def _set_tolerances(self, rtol: float, atol: float) -> None:
        self.rtol = rtol
        self.atol = tolerance_vector(atol, state_size(self._packed.p))

    # ---- time ----------------------------------------------------------------------
    @property
    def t_next(self) -> float:
        """Time (s) of the next output sample."""
        return self.next_index / self.fs

    @property
    def solver_time(self) -> float:
        """Time (s) the solver has reached: the end of its last accepted step."""
        return self.state.t

    @property
    def mesh_period(self) -> float:
        """Nominal mesh period 2 pi / (Omega1 Z1) (s)."""
        return 2.0 * math.pi / (self._packed.p[P.OMEGA1] * self._packed.p[P.Z1])

    def pinion_motion(self, t: float) -> tuple[float, float, float]:
        """Prescribed pinion angle (rad), speed (rad/s), acceleration (rad/s^2) at t (s)."""
        th, om, al = pinion_motion(t, self._packed)
        return float(th), float(om), float(al)

    def solver_stats(self) -> dict[str, int]:
        """Accepted and rejected steps and right-hand-side evaluations so far."""
        sc = self.state.scalars
        return {"steps": int(sc[S_STEPS]), "rejected": int(sc[S_REJECTED]),
                "rhs_evaluations": int(sc[S_NFEV])}

    @property
    def stop_at(self) -> float | None:
        """The simulated time (s) the scenario ends the run (``end: stop``), else None."""
        return self.scenario.stop_at if self.scenario is not None else None

    def in_force(self, t: float) -> dict[str, float]:
        """The speed (rpm) and torque (N*m) in force at t: a ramp's value, not its target.

        Held (no ramp in its course), each is its key's value as given: converted to the
        packed rad/s or gear-side torque and back it would not be (800 rpm came back as
        800.0000000000001), and the condition must print what the manifest prints."""
        p = self._packed.p
        speed = (float(self.params[SPEED]) if held(self._motion, t)
                 else speed_at(self._motion, p[P.OMEGA1], t) * RPM)
        torque = (float(self.params[TORQUE]) if held(self._load, t)
                  else load_at(self._load, p[P.T2], t) * p[P.Z1] / p[P.Z2])
        return {"speed_rpm": speed, "pinion_torque": torque}

    def _condition_now(self, t: float) -> np.ndarray:
        return np.array(condition_row(self.params, t, self.in_force(t)))

    # ---- stepping ------------------------------------------------------------------
    def run_samples(self, n: int) -> Chunk:
        """The next ``n`` output samples."""
        k = np.arange(self.next_index, self.next_index + n, dtype=np.int64)
        t = k / self.fs
        self._changes = [(self.next_index, self._condition_now(float(t[0]) if n else 0.0))]
        states, values = self._advance(t)
        rows = [r for i, (k0, r) in enumerate(self._changes)
                if i + 1 == len(self._changes) or self._changes[i + 1][0] != k0]
        chunk = Chunk(self.next_index, t, states, values, self.params,
                      np.array(rows).reshape(-1, len(CONDITION)))
        self.next_index += n
        return chunk

    def run_for(self, duration: float) -> Chunk:
        """The samples in the next ``duration`` seconds (rounded to whole samples)."""
        return self.run_samples(int(round(duration * self.fs)))

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states, channels) at the ascending times ``t`` (s), none before the solver's
        last step start: each is the dense output of the very step that contains it. The
        output grid resumes after the last of them."""
        t = np.asarray(t, dtype=np.float64)
        states, values = self._advance(t)
        if t.size:
            self.resume_after(float(t[-1]))
        return states, values

    def skip(self, duration: float) -> None:
        """Advance ``duration`` seconds without output (a transient to discard)."""
        self.sample(np.array([self.t_next + duration]))

    def _advance(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states, channels) at the ascending times t, the scenario's actions applied on
        the way: an action from sample k on restarts the solver at sample k - 1, so
        every time after it is computed with its values, however t is cut."""
        if t.size == 0:
            return self._integrate(t)
        self._queue_actions(float(t[-1]))
        parts = []
        while self._pending:
            k = self._index_of(self._pending[0])
            t_switch = (k - 1) / self.fs
            if t_switch >= t[-1]:
                break
            before = t[t <= t_switch]
            upto = before if before.size and before[-1] == t_switch else np.append(
                before, t_switch)
            parts.append((before.size, self._integrate(upto)))
            t = t[before.size:]
            self._apply(self._pending.pop(0), k)
        whole = self._integrate(t)
        if not parts:  # no action on the way: the arrays as they come, no copy
            return whole
        parts.append((t.size, whole))
        states = np.concatenate([s[:n] for n, (s, _) in parts])
        values = np.concatenate([v[:n] for n, (_, v) in parts])
        return states, values

    def _integrate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._noise is not None and t.size:
            p = self._packed.p
            have = (p[P.NOISE_T0] * p[P.NOISE_DT],
                    (p[P.NOISE_T0] + self._packed.noise.size - 1) * p[P.NOISE_DT])
            need = (self.state.t, float(t[-1]) + 2.0 * self.max_step)
            if need[0] < have[0] or need[1] > have[1]:
                self._packed = self._with_noise(self._packed, *need)
        states, values = advance_to(self.state, t, self._packed, self.rtol, self.atol,
                                    self.max_step)
        if t.size:
            self._last = (float(t[-1]), states[-1, :self.state.y.size].copy())
        return states, values

    # ---- the scenario ------------------------------------------------------------------
    def _index_of(self, action: Action) -> int:
        """The first output sample an action acts on: at or after its time."""
        return int(math.ceil(round(action.t * self.fs, 6)))

    def _queue_actions(self, t_hi: float) -> None:
        """Queue the scenario's actions up to t_hi (s) and a margin, in time order."""
        if self.scenario is None or t_hi <= self._queued_until:
            return
        upto = t_hi + 1.0
        new = self.scenario.actions_between(
            self._queued_until if math.isfinite(self._queued_until) else -1.0, upto)
        self._queued_until = upto
        self._pending = sorted(self._pending + new, key=lambda a: a.t)

    def _apply(self, action: Action, k: int) -> None:
        """An action from sample k on: sets, exact ramps of speed and torque, and stepped
        ramps (queued as scenario.ramp_steps sets) of every other key."""
        changes = dict(action.values)
        ramps = {}
        if action.is_ramp:
            for key in [key for key in changes if key not in (SPEED, TORQUE)]:
                self._queue_steps(action, key, changes.pop(key))
            ramps = {key: action.over for key in changes}
        if changes:
            self._change(changes, ramps, action.t)
        self._changes.append((k, self._condition_now(k / self.fs)))

    def _queue_steps(self, action: Action, key: str, target: float) -> None:
        """A ramp of ``key`` as equal steps from the value in force to ``target``."""
        start = float(self.params[key])
        n = int(self.params["scenario.ramp_steps"])
        integer = SCHEMA[key].type == "int"
        steps = []
        for i in range(1, n + 1):
            value = start + (target - start) * i / n
            steps.append(Action(action.t + action.over * i / n,
                                {key: int(round(value)) if integer else value},
                                entry=action.entry))
        self._pending = sorted(self._pending + steps, key=lambda a: a.t)

    def fork(self, y: np.ndarray | None = None, t: float | None = None,
             rtol: float | None = None, atol: float | None = None) -> Simulation:
        """An independent copy: the same parameters and output grid; the solver state
        copied, or (with ``y``) started afresh from state ``y`` at time ``t`` (default the
        solver's time); optionally with other tolerances (atol in m)."""
        if y is None:
            state = self.state.copy()
        else:
            t0 = self.solver_time if t is None else float(t)
            state = SolverState.start(t0, np.asarray(y, dtype=np.float64),
                                      h0=min(FIRST_STEP_S, self.max_step))
        twin = copy.copy(self)  # the same parameters, profiles and scenario to come
        twin.state = state
        twin._pending = list(self._pending)
        twin._changes = list(self._changes)
        twin._set_tolerances(self.rtol if rtol is None else rtol,
                             float(self.atol[0]) if atol is None else atol)
        return twin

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
            _, values = self._advance(t)
            dte = values[:, OUT.DTE_LOA].reshape(cycles_per_batch, points_per_cycle)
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
        theta1, _, _ = self.pinion_motion(t_now)
        self._packed = self._pack(self.params, theta1_ref=theta1, t_ref=t_now)
        self.state = SolverState.start(t_now, static_equilibrium(self._packed),
                                       h0=min(FIRST_STEP_S, self.max_step))

    # ---- live changes ----------------------------------------------------------------
    def update(self, params: Params) -> None:
        """Apply what changed in ``params`` (against the last set given here) from the last
        output sample on, so that every later sample (the next chunk whole) is computed
        with it, keeping the state and the pinion's angle continuous (no reset, no jump
        in the mesh phase). Values a scenario set stay unless ``params`` changes them.

        A speed change ramps at operating.speed_ramp_rpm_per_s (0: a step). The solver's
        last step reaches past the last sample (it would serve the next samples with the
        old values): the integration restarts from the state at the sample, the dense
        output of that step, with the step size it had. A change that does not reach the
        model (pacing, node, recording) touches neither."""
        changes = {k: v for k, v in params.values.items() if self._base.values.get(k) != v}
        self._base = params
        if not changes:
            return
        self._change(changes, {})
        if self._last is not None:
            self._changes.append((int(round(self._last[0] * self.fs)) + 1,
                                  self._condition_now(self._last[0] + 1.0 / self.fs)))

    def _change(self, changes: dict, ramps: dict[str, float], t_from: float | None = None
                ) -> None:
        """``changes`` in force from the last output sample; ``ramps``: key -> seconds
        over which the speed or the torque goes to its new value (else a step, or the
        speed at its ramp rate), from ``t_from`` (s; default: that sample), which lies
        before the next sample."""
        params = self.params.updated(changes)
        if all(k.startswith(NOT_MODEL_KEYS) for k in changes):
            self.params = params
            return
        t_switch = self.state.t
        if self._last is not None and self._last[0] < t_switch:
            t_switch, y = self._last
            h = float(self.state.scalars[S_HLAST])
            counts = self.state.scalars[[S_STEPS, S_REJECTED, S_NFEV]]
            self.state = SolverState.start(t_switch, y, h0=h if h > 0.0 else min(
                FIRST_STEP_S, self.max_step))
            self.state.scalars[[S_STEPS, S_REJECTED, S_NFEV]] = counts
        theta1, _, _ = self.pinion_motion(t_switch)
        t0 = t_switch if t_from is None else max(t_from, t_switch)
        p = self._packed.p
        if SPEED in changes:
            omega0 = speed_at(self._motion, p[P.OMEGA1], t_switch)
            omega1 = changes[SPEED] / RPM
            rate = float(params["operating.speed_ramp_rpm_per_s"])
            duration = ramps.get(SPEED, abs(omega1 - omega0) * RPM / rate if rate > 0 else 0.0)
            # the angle at t0 on the way there at omega0, so that theta1 stays continuous
            self._motion = (SpeedProfile.ramp(t0, theta1 + omega0 * (t0 - t_switch), omega0,
                                              omega1, duration).array()
                            if duration > 0.0 else np.zeros((4, 0)))
        if TORQUE in changes:
            duration = ramps.get(TORQUE, 0.0)
            torque1 = changes[TORQUE] * p[P.Z2] / p[P.Z1]
            self._load = (LoadProfile.ramp(t0, load_at(self._load, p[P.T2], t_switch),
                                           torque1, duration).array()
                          if duration > 0.0 else np.zeros((3, 0)))
        self._packed = self._pack(params, theta1_ref=theta1, t_ref=t_switch)
        self.params = params
        self._set_tolerances(float(params["solver.rtol"]), float(params["solver.atol"]))
        self.max_step = float(params["solver.max_step_s"])
