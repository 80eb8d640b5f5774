"""Poincare sections of the gear response and the classification of their periodicity.

The section is stroboscopic: the state is taken once per forcing period (the mesh period,
a revolution, or a multiple of either) at a fixed phase. The pinion's rotation is
prescribed, so the mesh phase is a function of time alone and a section at fixed time
intervals is a section at fixed mesh phase. A motion that repeats every p forcing periods
leaves p distinct points; quasi-periodic and chaotic motion leave a cloud or a curve.

The section times are handed to the integrator as output times: each point is the dense
output of the very step that contains it, not an interpolation between points of the
uniform output grid. Numerics only: no ROS, no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.numerics.simulation import Simulation

# the section's two coordinates, looked up by name so that a reordering of OUTPUTS holds
SECTION_CHANNELS = ("dte_loa", "dte_loa_rate")
_SECTION_COLUMNS = [OUTPUTS.index(name) for name in SECTION_CHANNELS]


def mesh_period_s(speed_rpm: float, z1: int) -> float:
    """Mesh period 60 / (n1 Z1) (s) of a pinion at ``speed_rpm`` (rpm) with ``z1`` teeth."""
    if speed_rpm <= 0.0 or z1 <= 0:
        raise ValueError(f"speed_rpm and z1 must be positive, got {speed_rpm!r} and {z1!r}")
    return 60.0 / (speed_rpm * z1)


def revolution_period_s(speed_rpm: float) -> float:
    """Period 60 / n1 (s) of one pinion revolution at ``speed_rpm`` (rpm)."""
    if speed_rpm <= 0.0:
        raise ValueError(f"speed_rpm must be positive, got {speed_rpm!r}")
    return 60.0 / speed_rpm


def section_times(t_from: float, period_s: float, n_points: int,
                  phase_s: float = 0.0) -> np.ndarray:
    """The ``n_points`` section times (s) t_k = phase_s + (k0 + k) period_s, k = 0, 1, ..

    k0 is the smallest integer that puts the first time at or after ``t_from`` (s). The
    times are anchored to t = 0 (where the pinion angle is 0) rather than to ``t_from``,
    so that ``phase_s`` is a mesh phase whatever the length of the transient, and each
    time is computed from its index, so that the section never drifts.
    """
    k0 = math.ceil((t_from - phase_s) / period_s)
    return phase_s + (k0 + np.arange(n_points, dtype=np.float64)) * period_s


def poincare_points(sim: Simulation, period_s: float, n_points: int,
                    transient_s: float = 0.0, phase_s: float = 0.0) -> np.ndarray:
    """``n_points`` section points (dte_loa [m], dte_loa_rate [m/s]), shape (n_points, 2).

    Skips ``transient_s`` (s) first, then samples once per ``period_s`` (s) at the times of
    ``section_times`` from the simulation's next output time, with ``phase_s`` (s) the
    offset of the section from the multiples of ``period_s``. The simulation is advanced
    in place (``Simulation.sample``); its uniform output grid resumes after the last
    section time.
    """
    if period_s <= 0.0:
        raise ValueError(f"period_s must be positive, got {period_s!r}")
    if n_points < 1:
        raise ValueError(f"n_points must be at least 1, got {n_points!r}")
    if transient_s < 0.0:
        raise ValueError(f"transient_s must be non-negative, got {transient_s!r}")
    if transient_s > 0.0:
        sim.skip(transient_s)
    # from the next output time on: it is never before the solver's last step start,
    # which advance_to requires
    t = section_times(sim.t_next, period_s, n_points, phase_s)
    _, values = sim.sample(t)
    return values[:, _SECTION_COLUMNS].copy()


# ---- periodicity ----------------------------------------------------------------------
def _as_columns(points: np.ndarray) -> np.ndarray:
    """Points as a 2-D float array (n, coordinates); a 1-D sequence is one coordinate."""
    x = np.asarray(points, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"points must be a non-empty (n,) or (n, d) array, got {x.shape}")
    return x


def point_tolerance(points: np.ndarray, rel_tol: float,
                    scale: np.ndarray | float | None = None) -> np.ndarray:
    """Per-coordinate tolerance (the points' units) under which two points are the same.

    rel_tol times the reference size of each coordinate: ``scale`` if given (e.g. the
    orbit's peak-to-peak over a period), else the spread max - min of the points. The
    spread of a period-1 sequence is its noise alone, against which no tolerance could
    tell it from chaos; so the spread is not taken below rel_tol times the coordinate's
    magnitude max |x| (the guard also covers a zero spread). Splits of a period-p orbit
    larger than rel_tol^2 max |x| remain visible.
    """
    x = _as_columns(points)
    if scale is None:
        magnitude = np.max(np.abs(x), axis=0)
        ref = np.maximum(np.ptp(x, axis=0), rel_tol * magnitude)
    else:
        ref = np.broadcast_to(np.abs(np.asarray(scale, dtype=np.float64)), (x.shape[1],))
    return rel_tol * ref


def detect_period(points: np.ndarray, rel_tol: float = 1e-3, max_period: int = 32,
                  scale: np.ndarray | float | None = None) -> int:
    """The period (in section samples) of a Poincare sequence; 0 means aperiodic.

    Method: take the last min(n, 2 max_period) points, the window, and return the
    smallest p <= max_period (and <= half the window, so that at least two full cycles
    are compared) for which every point of the window lies within the tolerance of the
    point p samples earlier, in every coordinate (the tolerance of ``point_tolerance``:
    rel_tol times the spread or ``scale``). Only the window's end is tested, so a
    residual transient at the start of ``points`` does no harm. NaNs never repeat.

    Simulated sections carry the solver's noise: pass ``scale`` (the orbit's size) with
    a rel_tol above noise / size, or a period-1 motion may come out as aperiodic.
    """
    if max_period < 1:
        raise ValueError(f"max_period must be at least 1, got {max_period!r}")
    x = _as_columns(points)
    window = x[-min(x.shape[0], 2 * max_period):]
    tol = point_tolerance(window, rel_tol, scale)
    for p in range(1, min(max_period, window.shape[0] // 2) + 1):
        if np.all(np.abs(window[p:] - window[:-p]) <= tol):
            return p
    return 0


def period_label(p: int) -> str:
    """"period-p" for p >= 1 and "aperiodic" for 0, the convention of ``detect_period``."""
    if p < 0:
        raise ValueError(f"period must be >= 0, got {p!r}")
    return "aperiodic" if p == 0 else f"period-{p}"


def distinct_points(points: np.ndarray, rel_tol: float = 1e-3,
                    scale: np.ndarray | float | None = None) -> int:
    """The number of distinct clusters among ``points``: the branches of a bifurcation
    diagram at one parameter value.

    Greedy: each point joins the first cluster whose first point is within the
    ``point_tolerance`` in every coordinate, else it founds a new cluster. A period-p
    sequence gives p; a chaotic one gives a number that grows with the sample count.
    """
    x = _as_columns(points)
    tol = point_tolerance(x, rel_tol, scale)
    centres: list[np.ndarray] = []
    for point in x:
        if not any(np.all(np.abs(point - c) <= tol) for c in centres):
            centres.append(point)
    return len(centres)
