"""Nonlinear-dynamics analysis: Lyapunov exponents of known systems and of the gear model,
period detection on synthetic and simulated Poincare sections."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from gear_vib_node.analysis.lyapunov import benettin, gear_lle, pair_tolerances, scaled_norm
from gear_vib_node.analysis.poincare import (
    detect_period,
    distinct_points,
    mesh_period_s,
    period_label,
    poincare_points,
    revolution_period_s,
    section_times,
)
from gear_vib_node.config.params import Params
from gear_vib_node.numerics.dopri5 import VELOCITY_SCALE
from gear_vib_node.numerics.simulation import Simulation

QUIET = {"model.friction": False, "model.fractal": False, "operating.speed_rpm": 1000.0}
LORENZ_LLE = 0.9056  # sigma=10, rho=28, beta=8/3 (Sprott 2003)


# ---- Lyapunov exponents of systems with known answers -----------------------------------
def _rk4(f, h: float):
    """A step(x, dt) of fixed-step RK4 with steps of at most h."""

    def step(x: np.ndarray, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / h - 1e-9))
        hh = dt / n
        for _ in range(n):
            k1 = f(x)
            k2 = f(x + 0.5 * hh * k1)
            k3 = f(x + 0.5 * hh * k2)
            k4 = f(x + hh * k3)
            x = x + (hh / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    return step


def _lorenz(x: np.ndarray, sigma: float = 10.0, rho: float = 28.0,
            beta: float = 8.0 / 3.0) -> np.ndarray:
    return np.array([sigma * (x[1] - x[0]), x[0] * (rho - x[2]) - x[1],
                     x[0] * x[1] - beta * x[2]])


def test_lorenz_largest_exponent():
    res = benettin(_rk4(_lorenz, 0.01), np.array([1.0, 1.0, 1.0]), d0=1e-8, interval=0.5,
                   n_renorm=1000, transient_steps=20)
    assert res.exponent == pytest.approx(LORENZ_LLE, rel=0.05)
    assert res.running.shape == (1000,)
    assert res.times[-1] == pytest.approx(500.0)
    assert res.running[-1] == res.exponent


def test_exponential_growth_is_exact():
    """x' = a x: every interval stretches by exp(a tau), whatever d0 and tau."""
    a = 0.7
    res = benettin(lambda x, dt: x * math.exp(a * dt), np.array([2.0]), d0=0.3,
                   interval=0.25, n_renorm=8)
    assert np.allclose(res.running, a, rtol=1e-12)
    assert np.allclose(res.log_stretch, a * 0.25, rtol=1e-12)


def test_damped_oscillator_exponent_is_minus_zeta_omega():
    """Linear, so the separation obeys the same damped motion: lambda = -zeta omega_n."""
    zeta, omega = 0.05, 2.0 * math.pi
    a = np.array([[0.0, 1.0], [-omega**2, -2.0 * zeta * omega]])
    res = benettin(lambda x, dt: expm(a * dt) @ x, np.array([1.0, 0.0]), d0=1e-6,
                   interval=0.5, n_renorm=400)
    assert res.exponent < 0.0
    assert res.exponent == pytest.approx(-zeta * omega, rel=0.1)


def test_benettin_rejects_bad_arguments():
    with pytest.raises(ValueError):
        benettin(lambda x, dt: x, np.zeros(2), d0=0.0, interval=1.0, n_renorm=3)
    with pytest.raises(RuntimeError):  # a flow that collapses the separation
        benettin(lambda x, dt: np.zeros_like(x), np.zeros(2), d0=1e-3, interval=1.0,
                 n_renorm=3)


# ---- period detection on synthetic sections ----------------------------------------------
def _cycle(values: list[tuple[float, float]], n: int, noise: float,
           seed: int = 1) -> np.ndarray:
    """n points cycling through ``values``, plus uniform noise of half-width ``noise``."""
    rng = np.random.default_rng(seed)
    pts = np.array([values[k % len(values)] for k in range(n)], dtype=np.float64)
    return pts + rng.uniform(-noise, noise, pts.shape)


@pytest.mark.parametrize("values", [
    [(1.0, -0.5)],
    [(1.0, -0.5), (1.3, 0.2)],
    [(0.1, 0.0), (0.9, 0.4), (0.5, -0.3)],
    [(1.0, -0.5), (1.3, 0.2), (1.1, -0.1), (1.25, 0.3)],
])
def test_periodic_sequences_are_detected(values):
    p = len(values)
    pts = _cycle(values, 100, noise=1e-7)  # below every tolerance (>= 1e-6 here)
    assert detect_period(pts) == p
    assert period_label(detect_period(pts)) == f"period-{p}"
    assert distinct_points(pts) == p


def test_noise_above_tolerance_is_not_periodic():
    pts = _cycle([(1.0, -0.5), (1.3, 0.2)], 100, noise=0.05)
    assert detect_period(pts) == 0


def test_logistic_map_chaos_is_aperiodic():
    """r = 3.9: chaotic; the pair (x_k, x_k+1) is its return map."""
    x = np.empty(301)
    x[0] = 0.3
    for k in range(300):
        x[k + 1] = 3.9 * x[k] * (1.0 - x[k])
    pts = np.column_stack([x[100:-1], x[101:]])
    assert detect_period(pts) == 0
    assert period_label(0) == "aperiodic"
    assert distinct_points(pts) > 150


def test_logistic_map_period_doubling():
    """r = 3.5 settles on its 4-cycle, r = 3.2 on its 2-cycle."""
    for r, p in ((3.2, 2), (3.5, 4)):
        x = 0.3
        seq = []
        for k in range(600):
            x = r * x * (1.0 - x)
            if k >= 500:
                seq.append(x)
        assert detect_period(np.array(seq)) == p


def test_short_sequences_need_two_cycles():
    assert detect_period(np.array([1.0, 2.0, 3.0])) == 0  # one cycle of 3 is no evidence
    assert detect_period(np.array([1.0, 2.0, 1.0, 2.0])) == 2


def test_period_helpers():
    assert mesh_period_s(1000.0, 23) == pytest.approx(60.0 / 23000.0)
    assert revolution_period_s(1200.0) == pytest.approx(0.05)
    t = section_times(0.0101, 0.01, 3, phase_s=0.002)
    assert np.allclose(t, [0.012, 0.022, 0.032])
    with pytest.raises(ValueError):
        period_label(-1)


# ---- the gear model ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def quiet_params() -> Params:
    return Params.resolve(overrides=QUIET)


def _orbit_scale(sim: Simulation, tm: float) -> np.ndarray:
    """Peak-to-peak of (dte_loa, dte_loa_rate) over a few mesh cycles (m, m/s)."""
    chunk = sim.run_for(4 * tm)
    return np.ptp(np.column_stack([chunk.channel("dte_loa"), chunk.channel("dte_loa_rate")]),
                  axis=0)


# the section's scatter at the default solver tolerances is ~1 % of the orbit's size in
# dte_loa_rate (integration noise), so the tolerance is set relative to the orbit
GEAR_REL_TOL = 0.03


@pytest.mark.parametrize("cycles", [1, 2])
def test_gear_motion_is_periodic_with_the_mesh(quiet_params, cycles):
    sim = Simulation(quiet_params)
    tm = mesh_period_s(1000.0, quiet_params["gear.teeth_pinion"])
    assert sim.mesh_period == pytest.approx(tm, rel=1e-12)
    pts = poincare_points(sim, cycles * tm, 40, transient_s=0.3)
    assert pts.shape == (40, 2)
    assert np.all(np.isfinite(pts))
    scale = _orbit_scale(sim, tm)
    assert detect_period(pts, rel_tol=GEAR_REL_TOL, scale=scale) == 1
    assert distinct_points(pts, rel_tol=GEAR_REL_TOL, scale=scale) == 1


def test_gear_section_is_exact_not_interpolated(quiet_params):
    """Sampling every 1.5 mesh periods alternates two mesh phases: period 2, with the two
    points an orbit's size apart. An inexact (drifting or rounded) section would smear
    them."""
    sim = Simulation(quiet_params)
    tm = sim.mesh_period
    pts = poincare_points(sim, 1.5 * tm, 40, transient_s=0.3, phase_s=0.2 * tm)
    scale = _orbit_scale(sim, tm)
    assert detect_period(pts, rel_tol=GEAR_REL_TOL, scale=scale) == 2
    split = np.abs(pts[-1] - pts[-2]) / scale
    assert np.max(split) > 0.1


def test_gear_section_is_the_solution_at_the_section_times(quiet_params):
    """The section times are off the run's output grid; a second run whose grid holds
    them (fs = 64 / T_m) gives the same values on its grid: the section is the solver's
    dense output at those times, not an interpolation between grid samples. (Both runs
    take the same steps: the integrator never steps to an output time.)"""
    sim = Simulation(quiet_params)
    tm = sim.mesh_period
    pts = poincare_points(sim, tm, 20, transient_s=0.05)
    t_section = section_times(0.05 + 1.0 / sim.fs, tm, 20)  # skip() resumes a sample on
    off_grid = np.abs(t_section * sim.fs - np.round(t_section * sim.fs)) > 1e-3
    assert np.count_nonzero(off_grid) >= 15  # 23 mesh periods are a revolution, on grid

    fine = Simulation(quiet_params.updated({"output.sample_rate_hz": 64.0 / tm}))
    chunk = fine.run_samples(64 * 41)
    idx = np.array([int(np.argmin(np.abs(chunk.t - t))) for t in t_section])
    assert np.max(np.abs(chunk.t[idx] - t_section)) < 1e-12
    grid = np.column_stack([chunk.channel("dte_loa"), chunk.channel("dte_loa_rate")])
    assert np.allclose(pts, grid[idx], rtol=1e-9, atol=1e-15)
    # the run's own output grid resumes after the section
    assert sim.t_next > t_section[-1]


def test_gear_lle_is_negative_at_a_periodic_point(quiet_params):
    res = gear_lle(quiet_params, transient_s=0.2, duration_s=0.2)
    tm = mesh_period_s(1000.0, quiet_params["gear.teeth_pinion"])
    assert res.mesh_period_s == pytest.approx(tm)
    assert res.interval == pytest.approx(tm)
    assert res.running.size == round(0.2 / tm)
    # the section's transient decays at ~20/s here: clearly negative, far from noise
    assert -200.0 < res.exponent < -5.0
    assert res.per_mesh_cycle == pytest.approx(res.exponent * tm)


def test_gear_lle_does_not_measure_integration_noise(quiet_params):
    """d0 at the solver's atol would measure integration noise (+400/s at the defaults);
    the tightened pair tolerances make the estimate independent of d0."""
    small = gear_lle(quiet_params, transient_s=0.2, duration_s=0.1, d0=1e-9)
    large = gear_lle(quiet_params, transient_s=0.2, duration_s=0.1, d0=1e-7)
    assert small.exponent == pytest.approx(large.exponent, rel=0.05)
    rtol, atol = pair_tolerances(1e-5, 1e-9, 1e-9, 3e-4)
    assert atol == pytest.approx(1e-12)
    assert rtol * 3e-4 == pytest.approx(1e-12)


def test_scaled_norm_units():
    dy = np.zeros(14)
    dy[0] = 3e-9  # m
    dy[7 + 6] = 4e-9 * VELOCITY_SCALE  # m/s, worth 4e-9 m
    assert scaled_norm(dy) == pytest.approx(5e-9)
