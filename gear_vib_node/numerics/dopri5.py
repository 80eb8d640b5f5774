"""Compiled adaptive Dormand-Prince 5(4) with dense output, resumable across chunks.

The integrator never steps to a chunk boundary. It steps on its own grid, and each output
time is filled by the step that contains it, from the step's quartic dense-output
polynomial (Shampine's, as in scipy's RK45). A step that reaches past the end of a chunk
is kept in the carried state and serves the next chunk's first samples. A run cut into
chunks therefore performs the very same floating-point operations as one long run. Nor
are the steps fitted to the output samples, though a step that ended on one would give
that sample's channels with its last evaluation: docs/MODEL.md section 9 says why.

Error control: the usual weighted RMS norm, with tolerance atol_i + rtol*max(|y_old|,|y_new|)
per component. Velocities get atol * VELOCITY_SCALE (a 1 kHz angular frequency), so one
``solver.atol`` in metres governs displacements and velocities alike.

No Python runs per step: ``advance`` loops in numba over steps and output samples, and
evaluates every output channel at each sample from the equations of motion: after the
stepping, in a loop of its own (see ``advance``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.equations import Workspace, evaluate, rhs, workspace
from gear_vib_node.model.packing import Packed
from gear_vib_node.model.slots import J_VEL, LAG, N_AUX, N_DOF, N_STATE, output_width

VELOCITY_SCALE = 2.0 * np.pi * 1000.0  # 1/s

# step-size controller (Hairer, Norsett & Wanner II.4; Gustafsson's PI form for accepted
# steps): a step is resized by SAFETY * err^-PI_ALPHA * err_prev^PI_BETA, kept within
# [MIN_FACTOR, MAX_FACTOR]; a rejected step shrinks by SAFETY * err^-1/5, at most to
# MIN_FACTOR; a step whose error is not finite (the trial state left the model's domain)
# is quartered. A step below MIN_STEP_REL * max(|t|, 1 s) is an underflow.
# The PI gains are below Gustafsson's 0.7/5 and 0.4/5 (0.14, 0.08): on this problem the
# step sits near the explicit method's stability limit, and the softer gains reject about
# half as many steps. In a scan of the gains (bench_accuracy, 0.5 s) they took 1-5 % fewer
# evaluations than (0.14, 0.08) for an equal or smaller dte_loa error at the default
# speed, at 500 and 3000 rpm, with the potential-energy stiffness and with friction or
# fractal off (3000 rpm and fractal off at atol 6.5e-10 and 8e-10 m, against 1e-9 m). Softer
# still, (0.11, 0.05), took fewer evaluations yet, but raised the cycle-to-cycle noise of a
# steady run without the fractal waves near the paper's 1e-8 m criterion (settle took 4
# cycles from a steady state instead of 2-3)
SAFETY = 0.9
PI_ALPHA = 0.12
PI_BETA = 0.06
MIN_FACTOR = 0.2
MAX_FACTOR = 5.0
NOT_FINITE_FACTOR = 0.25
MIN_STEP_REL = 1e-14
FIRST_ERR_PREV = 1e-4  # the PI memory of a fresh start: a neutral previous error

# Dormand-Prince 5(4) tableau (Dormand & Prince 1980)
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
# the tableau with _B as a seventh row and 1 as its node, for the loop of _step
_AB = np.vstack([np.hstack([_A, np.zeros((6, 1))]), _B])
_CB = np.append(_C, 1.0)
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
# dense output, Shampine (1986): y(t0 + x h) = y0 + h sum_s K_s sum_j P[s, j] x^(j+1)
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])

# slots of the scalar part of the carried state
S_T, S_H, S_TOLD, S_HLAST, S_STEPS, S_REJECTED, S_NFEV, S_LOG_ERRPREV = range(8)
N_SCALARS = 8

STATUS_OK = 0
STATUS_STEP_UNDERFLOW = 1
STATUS_NOT_FINITE = 2


class SolverError(RuntimeError):
    """The integration cannot go on: the step size underflowed or the state became
    non-finite. ``t`` is the time (s) the solver reached, ``status`` which of the two."""

    def __init__(self, message: str, t: float, status: int):
        super().__init__(message)
        self.t = t
        self.status = status


@dataclass
class SolverState:
    """Everything the integrator carries from one chunk to the next.

    ``y`` is the state at ``scalars[S_T]`` (the end of the last accepted step), ``f`` its
    derivative (first-same-as-last), and ``y_old``/``K`` the last step's start and stages,
    from which the dense output of times in [t_old, t] is taken.
    """

    y: np.ndarray
    f: np.ndarray
    y_old: np.ndarray
    K: np.ndarray
    scalars: np.ndarray
    ws: Workspace = field(default_factory=workspace)
    scratch: np.ndarray | None = None  # (3, the state's size): made to fit y
    aux: np.ndarray = field(default_factory=lambda: np.zeros(N_AUX))

    def __post_init__(self):
        if self.scratch is None:
            self.scratch = np.zeros((3, self.y.size))

    @classmethod
    def start(cls, t0: float, y0: np.ndarray, h0: float) -> SolverState:
        """A fresh state at (t0, y0) with first trial step h0 (s); f is filled on first use."""
        scalars = np.zeros(N_SCALARS)
        scalars[S_T] = t0
        scalars[S_TOLD] = t0
        scalars[S_H] = h0
        scalars[S_HLAST] = -1.0  # marks f as not yet evaluated
        scalars[S_LOG_ERRPREV] = np.log(FIRST_ERR_PREV)
        y0 = np.ascontiguousarray(y0, dtype=np.float64)
        return cls(y=y0.copy(), f=np.zeros(y0.size), y_old=y0.copy(),
                   K=np.zeros((7, y0.size)), scalars=scalars)

    @property
    def t(self) -> float:
        """Time (s) of the last accepted step's end."""
        return float(self.scalars[S_T])

    def copy(self) -> SolverState:
        """An independent copy (for a second trajectory, e.g. the Lyapunov estimate)."""
        return SolverState(self.y.copy(), self.f.copy(), self.y_old.copy(), self.K.copy(),
                           self.scalars.copy(), workspace())


def tolerance_vector(atol: float, n: int = N_STATE) -> np.ndarray:
    """Per-component absolute tolerances of a state of ``n`` components: atol for
    displacements (and the ball supports' cage lags, in rad), scaled for velocities."""
    tol = np.full(n, atol)
    tol[N_DOF:N_STATE] *= VELOCITY_SCALE
    if n > N_STATE:  # the ball supports' journals (model/slots.J_POS)
        tol[J_VEL:LAG] *= VELOCITY_SCALE
    return tol


@kernel(inline=True)  # into advance: a call passes y_old, K and out field by field
def _dense(x, h, y_old, K, out):
    """Fill ``out`` with the dense-output state at fraction x in [0, 1] of a step of size h
    (its first y_old.size entries: an output row may carry more, model/slots.HOUSING)."""
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    # the stages' weights at x, once per sample rather than once per component
    b0 = _P[0, 0] * x + _P[0, 1] * x2 + _P[0, 2] * x3 + _P[0, 3] * x4
    b2 = _P[2, 0] * x + _P[2, 1] * x2 + _P[2, 2] * x3 + _P[2, 3] * x4
    b3 = _P[3, 0] * x + _P[3, 1] * x2 + _P[3, 2] * x3 + _P[3, 3] * x4
    b4 = _P[4, 0] * x + _P[4, 1] * x2 + _P[4, 2] * x3 + _P[4, 3] * x4
    b5 = _P[5, 0] * x + _P[5, 1] * x2 + _P[5, 2] * x3 + _P[5, 3] * x4
    b6 = _P[6, 0] * x + _P[6, 1] * x2 + _P[6, 2] * x3 + _P[6, 3] * x4
    for i in range(y_old.size):  # stage 1 has no weight (row 1 of _P is zero)
        acc = (K[0, i] * b0 + K[2, i] * b2 + K[3, i] * b3 + K[4, i] * b4 + K[5, i] * b5
               + K[6, i] * b6)
        out[i] = y_old[i] + h * acc


@kernel(inline=True)
def _stage_state(s, h, y, K, out):
    """out = y + h sum_{j<s} _AB[s, j] K[j]: the state of stage s (6: the new state).

    One branch per stage, so that each sum has a fixed length and constant weights (the
    compiler unrolls and schedules it); a loop over j of length s cost more than a
    right-hand-side evaluation per step. The sums run j = 0, 1, ... as a loop would.
    """
    n = y.size
    if s == 1:
        for i in range(n):
            out[i] = y[i] + h * (_AB[1, 0] * K[0, i])
    elif s == 2:
        for i in range(n):
            out[i] = y[i] + h * (_AB[2, 0] * K[0, i] + _AB[2, 1] * K[1, i])
    elif s == 3:
        for i in range(n):
            out[i] = y[i] + h * (_AB[3, 0] * K[0, i] + _AB[3, 1] * K[1, i]
                                 + _AB[3, 2] * K[2, i])
    elif s == 4:
        for i in range(n):
            out[i] = y[i] + h * (_AB[4, 0] * K[0, i] + _AB[4, 1] * K[1, i]
                                 + _AB[4, 2] * K[2, i] + _AB[4, 3] * K[3, i])
    elif s == 5:
        for i in range(n):
            out[i] = y[i] + h * (_AB[5, 0] * K[0, i] + _AB[5, 1] * K[1, i]
                                 + _AB[5, 2] * K[2, i] + _AB[5, 3] * K[3, i]
                                 + _AB[5, 4] * K[4, i])
    else:
        for i in range(n):
            out[i] = y[i] + h * (_AB[6, 0] * K[0, i] + _AB[6, 1] * K[1, i]
                                 + _AB[6, 2] * K[2, i] + _AB[6, 3] * K[3, i]
                                 + _AB[6, 4] * K[4, i] + _AB[6, 5] * K[5, i])


@kernel(inline=True)  # into advance: a call passes m and ws field by field
def _step(t, h, y, f, K, y_new, ytmp, m, ws, aux):
    """One trial DP5 step from (t, y) with derivative f. Fills K, y_new; returns error vec
    in ``ytmp`` (unscaled).

    The six evaluations (five stages and the new state's, first-same-as-last) share one
    call site, so that the inlined right-hand side is compiled once here: stage 6's
    weights are _B and its time t + h.
    """
    n = y.size
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, 7):
        _stage_state(s, h, y, K, ytmp)
        rhs(t + _CB[s] * h, ytmp, m, ws, K[s], aux, False)
    for i in range(n):
        y_new[i] = ytmp[i]
    for i in range(n):
        acc = 0.0
        for s in range(7):
            acc += _E[s] * K[s, i]
        ytmp[i] = h * acc


@kernel
def advance(t_out, y, f, y_old, K, sc, ws, m, rtol, atol, max_step, out_y, out_aux, scratch,
            aux):
    """Integrate until every time in ``t_out`` (ascending, >= the last step's start) is
    filled: the state into out_y, the channels into out_aux.

    Mutates the carried state (y, f, y_old, K, sc) in place; ``scratch`` (3 x N_STATE)
    and ``aux`` (N_AUX) are its working arrays, given so that the kernel allocates
    nothing and runs without reference counting (which would count every array of ``m``
    at each call of the right-hand side). Returns (status, n_filled).

    The stepping fills the states; the channels of the filled samples are evaluated
    after it, in a loop of their own. Each stage of a step waits for the one before it,
    but the samples' evaluations are independent of each other, and alone in their loop
    the processor overlaps one with the next: 1.03x the solver's rate (quartiles
    1.02-1.05, bench_speed against the parent), with the same results to the bit. The
    step loop also keeps one inlined right-hand side instead of two.
    """
    n = y.size
    y_new = scratch[0]
    ytmp = scratch[1]
    dydt = scratch[2]
    if sc[S_HLAST] < 0.0:  # fresh start: derivative at t0, empty step
        evaluate(sc[S_T], y, m, ws, f, aux)
        sc[S_NFEV] += 1
        sc[S_HLAST] = 0.0
        for i in range(n):
            y_old[i] = y[i]
            for s in range(7):
                K[s, i] = f[i]
    k = 0
    n_out = t_out.size
    h = sc[S_H]
    status = STATUS_OK
    while k < n_out:
        t_target = t_out[k]
        if t_target <= sc[S_T]:
            # inside the last accepted step
            hl = sc[S_HLAST]
            if hl > 0.0:
                _dense((t_target - sc[S_TOLD]) / hl, hl, y_old, K, out_y[k])
            else:
                for i in range(n):
                    out_y[k, i] = y[i]
            k += 1
            continue
        # take one step forward
        t = sc[S_T]
        if h > max_step:
            h = max_step
        min_h = MIN_STEP_REL * max(abs(t), 1.0)
        while True:
            if h < min_h:
                sc[S_H] = h
                status = STATUS_STEP_UNDERFLOW
                break
            _step(t, h, y, f, K, y_new, ytmp, m, ws, aux)
            sc[S_NFEV] += 6
            # the scaled errors in a loop of their own, which the compiler vectorises (the
            # divisions four at a time), then their squares summed in order
            for i in range(n):
                ytmp[i] = ytmp[i] / (atol[i] + rtol * max(abs(y[i]), abs(y_new[i])))
            err = 0.0
            for i in range(n):
                err += ytmp[i] * ytmp[i]
            err = np.sqrt(err / n)
            if not np.isfinite(err):
                h *= NOT_FINITE_FACTOR
                sc[S_REJECTED] += 1
                continue
            if err <= 1.0:
                break
            h *= max(MIN_FACTOR, SAFETY * err ** -0.2)
            sc[S_REJECTED] += 1
        if status != STATUS_OK:
            break
        # accept
        for i in range(n):
            y_old[i] = y[i]
            y[i] = y_new[i]
            f[i] = K[6, i]
        for i in range(n):
            if not np.isfinite(y[i]):
                status = STATUS_NOT_FINITE
        if status != STATUS_OK:
            break
        sc[S_TOLD] = t
        sc[S_T] = t + h
        sc[S_HLAST] = h
        sc[S_STEPS] += 1
        # PI step control (Gustafsson): the memory of the last error damps the
        # accept/reject oscillation that plain control shows on this oscillatory problem
        # as one exponential of logarithms: two powers cost twice as much, and the
        # previous error is kept as its logarithm
        log_err = np.log(max(err, 1e-10))
        factor = SAFETY * np.exp(PI_BETA * sc[S_LOG_ERRPREV] - PI_ALPHA * log_err)
        h *= min(MAX_FACTOR, max(MIN_FACTOR, factor))
        sc[S_LOG_ERRPREV] = log_err
        sc[S_H] = h
    for j in range(k):
        rhs(t_out[j], out_y[j], m, ws, dydt, out_aux[j], True)
    return status, k


def advance_to(state: SolverState, t_out: np.ndarray, m: Packed, rtol: float,
               atol_vec: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Python entry: fill outputs at ``t_out`` (s). Returns (states, channels).

    Raises SolverError if the solver fails (step underflow or a non-finite state).
    """
    t_out = np.ascontiguousarray(t_out, dtype=np.float64)
    n = t_out.size
    out_y = np.empty((n, output_width(m.p)))
    out_aux = np.empty((n, N_AUX))
    status, filled = advance(t_out, state.y, state.f, state.y_old, state.K, state.scalars,
                             state.ws, m, rtol, atol_vec, max_step, out_y, out_aux,
                             state.scratch, state.aux)
    if status != STATUS_OK:
        why = "step size underflow" if status == STATUS_STEP_UNDERFLOW else "non-finite state"
        raise SolverError(f"solver failed at t = {state.t:.6g} s ({why}) after {filled} of "
                          f"{n} samples", state.t, status)
    return out_y, out_aux
