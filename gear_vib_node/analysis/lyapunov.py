"""The largest Lyapunov exponent by two-trajectory renormalisation (Benettin et al. 1980).

Method: a reference trajectory x(t) and a companion x'(t) start a distance d0 apart. Both
are advanced by an interval tau; their distance d_k = |x' - x| is measured and the
companion is pulled back along the same direction to the distance d0,
x' <- x + d0 (x' - x) / d_k. The separation stays small (linear dynamics about the
reference) and its direction aligns with the most expanding one, so that

    lambda_1 = lim (1 / (n tau)) sum_k ln(d_k / d0)    [1/s, with tau in s]

Negative: nearby motions converge (a stable periodic orbit: lambda_1 is its least
negative Floquet exponent); positive: chaos. The running estimate after each
renormalisation is returned for convergence plots. Numerics only: no ROS, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.numerics.dopri5 import tolerance_vector
from gear_vib_node.numerics.simulation import Simulation

Step = Callable[[np.ndarray, float], np.ndarray]
Norm = Callable[[np.ndarray], float]


def state_weights(n: int) -> np.ndarray:
    """The weights of the gear's scaled norm of a state of n components: displacements
    (and angles) in m, velocities / VELOCITY_SCALE in m, as the solver's error control."""
    return 1.0 / tolerance_vector(1.0, n)


@dataclass
class LyapunovResult:
    """A Benettin estimate.

    ``exponent`` (1/s) is the final estimate; ``running`` (1/s) the estimate after each
    renormalisation, at the elapsed times ``times`` (s, from the start of the pair);
    ``log_stretch`` the ln(d_k / d0) of each interval. ``mesh_period_s`` (s) is set by
    ``gear_lle`` (NaN otherwise) for ``per_mesh_cycle``.
    """

    exponent: float
    running: np.ndarray
    times: np.ndarray
    log_stretch: np.ndarray
    interval: float
    d0: float
    mesh_period_s: float = math.nan

    @property
    def per_mesh_cycle(self) -> float:
        """The exponent per mesh cycle (dimensionless): the mean ln-growth of a
        perturbation over one mesh period, lambda_1 T_m."""
        return self.exponent * self.mesh_period_s

    @classmethod
    def from_log_stretch(cls, log_stretch: np.ndarray, interval: float, d0: float,
                         mesh_period_s: float = math.nan) -> LyapunovResult:
        """Build the result from the per-interval ln(d_k / d0)."""
        k = np.arange(1, log_stretch.size + 1)
        times = k * interval
        running = np.cumsum(log_stretch) / times
        return cls(float(running[-1]), running, times, log_stretch, interval, d0,
                   mesh_period_s)


def euclidean(v: np.ndarray) -> float:
    """The Euclidean norm, ``benettin``'s default."""
    return float(np.linalg.norm(v))


def _log_stretch(d: float, d0: float) -> float:
    """ln(d / d0), refusing a collapsed or non-finite separation, whose log means nothing."""
    if not (math.isfinite(d) and d > 0.0):
        raise RuntimeError(f"trajectory separation became {d!r}; change d0 or the interval")
    return math.log(d / d0)


def _check(d0: float, interval: float, n_renorm: int) -> None:
    if not d0 > 0.0:
        raise ValueError(f"d0 must be positive, got {d0!r}")
    if not interval > 0.0:
        raise ValueError(f"the renormalisation interval must be positive, got {interval!r}")
    if n_renorm < 1:
        raise ValueError(f"n_renorm must be at least 1, got {n_renorm!r}")


def benettin(step: Step, x0: np.ndarray, d0: float, interval: float, n_renorm: int,
             transient_steps: int = 0, norm: Norm | None = None,
             direction: np.ndarray | None = None) -> LyapunovResult:
    """The largest Lyapunov exponent (1/time unit of ``step``) of a flow or map.

    ``step(x, dt)`` returns the state advanced by dt from x (it must not rely on being
    called in any order: the reference and the companion alternate). The reference is
    first advanced ``transient_steps`` intervals to reach the attractor; then the pair
    is advanced ``n_renorm`` intervals of ``interval``, renormalised to ``d0`` (in
    ``norm``, Euclidean by default) after each. The first separation is d0 along
    ``direction`` (default: all ones). A non-autonomous system carries its time as a
    state component that the norm ignores and the direction leaves at zero.
    """
    _check(d0, interval, n_renorm)
    norm = euclidean if norm is None else norm
    x = np.array(x0, dtype=np.float64)
    for _ in range(transient_steps):
        x = step(x, interval)
    u = np.ones_like(x) if direction is None else np.asarray(direction, dtype=np.float64)
    xp = x + (d0 / norm(u)) * u
    logs = np.empty(n_renorm)
    for k in range(n_renorm):
        x = step(x, interval)
        xp = step(xp, interval)
        sep = xp - x
        d = norm(sep)
        logs[k] = _log_stretch(d, d0)
        xp = x + (d0 / d) * sep
    return LyapunovResult.from_log_stretch(logs, interval, d0)


# ---- the gear model -------------------------------------------------------------------
def scaled_norm(dy: np.ndarray) -> float:
    """The gear state's norm (m): displacements in m, velocities divided by
    solver.VELOCITY_SCALE (1/s), the scaling the solver's error control uses too."""
    return float(np.linalg.norm(dy * state_weights(dy.size)))


def pair_tolerances(rtol: float, atol: float, d0: float, y_size: float,
                    accuracy: float = 1e-3) -> tuple[float, float]:
    """(rtol, atol [m]) for the trajectory pair: no looser than the run's, and tight
    enough that a step's error, atol + rtol |y|, stays below accuracy * d0.

    Why: at the default tolerances the solver's error (~1e-9 m) is as large as the
    separation d0 itself, the two trajectories take different steps (the companion's
    perturbation excites the stiff mesh mode, which the error control sees), and the
    estimate measures integration noise; at d0 = 1e-9 m the periodic motion came out
    with lambda_1 ~ +400/s instead of ~ -20/s. ``y_size`` (m) is the scaled size of the
    state. The floors are the schema's smallest allowed tolerances.
    """
    atol_pair = max(min(atol, accuracy * d0), 1e-16)
    rtol_pair = max(min(rtol, accuracy * d0 / max(y_size, d0)), 1e-13)
    return rtol_pair, atol_pair


def gear_lle(params: Params, transient_s: float, duration_s: float, d0: float = 1e-9,
             renorm_s: float | None = None, accuracy: float = 1e-3) -> LyapunovResult:
    """The largest Lyapunov exponent (1/s) of the gear model at ``params``.

    The reference is a ``Simulation`` run for ``transient_s`` (s) from its static
    equilibrium; the companion starts from the reference's state plus d0 (m, in
    ``scaled_norm``) along all-ones in the scaled coordinates. Both are forks of the run
    (``Simulation.fork``) sampled at the same times, every ``renorm_s`` (s, default one
    mesh period), for ``duration_s`` (s, rounded to whole intervals). After each interval
    the companion is restarted at y_ref + d0 (y2 - y_ref) / |y2 - y_ref|; the reference
    keeps integrating. Both use ``pair_tolerances`` so that the integration error stays
    below ``accuracy * d0``.

    ``per_mesh_cycle`` of the result is lambda_1 times the mesh period. Raises
    RuntimeError if the solver fails.
    """
    sim = Simulation(params)
    renorm = sim.mesh_period if renorm_s is None else float(renorm_s)
    n_renorm = max(1, round(duration_s / renorm))
    _check(d0, renorm, n_renorm)
    if transient_s > 0.0:
        sim.skip(transient_s)
    t0 = sim.solver_time  # the state is known exactly here, the end of the last step
    y0 = sim.state.y.copy()
    rtol, atol = pair_tolerances(sim.rtol, float(sim.atol[0]), d0, scaled_norm(y0),
                                 accuracy)
    ref = sim.fork(rtol=rtol, atol=atol)

    def state_at(traj: Simulation, t: float) -> np.ndarray:
        states, _ = traj.sample(np.array([t]))
        return states[0, :y0.size]  # the state (the ball supports' forces follow it)

    u = 1.0 / state_weights(y0.size)  # all ones in the scaled coordinates
    companion = ref.fork(y=y0 + (d0 / scaled_norm(u)) * u, t=t0)
    logs = np.empty(n_renorm)
    for k in range(n_renorm):
        # each time from its index, so that the intervals never drift
        t = t0 + (k + 1) * renorm
        y_ref = state_at(ref, t)
        sep = state_at(companion, t) - y_ref
        d = scaled_norm(sep)
        logs[k] = _log_stretch(d, d0)
        companion = ref.fork(y=y_ref + (d0 / d) * sep, t=t)
    return LyapunovResult.from_log_stretch(logs, renorm, d0, sim.mesh_period)
