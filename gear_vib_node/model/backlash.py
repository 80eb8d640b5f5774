"""Backlash: b_t = b0 + Delta_b cos(beta) + Delta_b_f (docs/MODEL.md section 4).

- b0: half the nominal normal backlash (per flank).
- Delta_b = (R1b + R2b)(inv a_n - inv alpha_t): the change with the working pressure angle,
  i.e. with the centre distance (present model only).
- Delta_b_f: Weierstrass-Mandelbrot fractal backlash from roughness,
  Ra * S(phi) / R_D with S(phi) = sum_k gamma^((D-2)k) sin(2 pi n_k phi), phi the mesh phase
  in cycles.

Choice (documented in docs/MODEL.md): the wave counts n_k = round(N_s gamma^k) are whole numbers,
so Delta_b_f is smooth and exactly periodic over a mesh cycle. The paper's non-integer
N_s gamma^k with mod(theta1, theta_m) jumps at every cycle boundary, which is a step in
the mesh force that no physical surface has and that costs the solver a rejected step per
cycle. Dividing by R_D = mean |S| over a cycle makes the mean |Delta_b_f| equal Ra.

Since S is periodic in the mesh phase, the right-hand side reads it from a table over one
cycle (``fractal_table``, cubic Hermite in S and in dS/dphi, 3e-10 of their peaks at the
defaults) instead of summing the waves at every evaluation: the sum was a chain of
complex rotations, one per harmonic up to the top wave, whose latency cost a fifth of
the right-hand side. The schema bounds the top wave count (200), and with it the table
(65536 points, 1.5 MB).
"""

from __future__ import annotations

import math

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model import libm


def fractal_waves(
    dimension: float, gamma: float, ns: float, n_low: int, n_high: int
) -> tuple[np.ndarray, np.ndarray]:
    """Wave counts per mesh cycle and amplitudes (normalised: mean |S| = 1).

    Returns (counts, amplitudes), both float64 arrays; amplitudes already divided by R_D.
    Waves that round to the same count are merged, since they are the same sine.
    """
    counts: dict[int, float] = {}
    for k in range(n_low, n_high + 1):
        n = max(1, math.floor(ns * gamma**k + 0.5))
        counts[n] = counts.get(n, 0.0) + gamma ** ((dimension - 2.0) * k)
    n_arr = np.array(sorted(counts), dtype=np.float64)
    a_arr = np.array([counts[int(n)] for n in n_arr], dtype=np.float64)
    return n_arr, a_arr / mean_abs_sum(n_arr, a_arr)


def mean_abs_sum(counts: np.ndarray, amps: np.ndarray, samples: int = 0) -> float:
    """R_D = mean over one cycle of |sum_k a_k sin(2 pi n_k phi)| (midpoint rule).

    The sum is a trigonometric polynomial of degree max(n_k); 64 samples per top wave
    resolve its absolute value to better than 1e-4 relative.
    """
    samples = samples or int(64 * counts.max()) + 1024
    phi = (np.arange(samples) + 0.5) / samples
    s = libm.sin(2.0 * np.pi * np.outer(phi, counts)) @ amps
    return float(np.mean(np.abs(s)))


# table points per cycle: at least TABLE_PER_WAVE per period of the top wave (Hermite's
# error falls as the 4th power: 178 points give 3e-10 of the peak), a power of two
TABLE_PER_WAVE = 178


def fractal_table(counts: np.ndarray, amps: np.ndarray) -> np.ndarray:
    """S, dS/dphase and d2S/dphase2 of the W-M sum at phase i/N, i = 0..N (3 x N+1),
    summed exactly."""
    n = 1 << max(4, math.ceil(math.log2(TABLE_PER_WAVE * max(float(counts.max()), 1.0))))
    w = 2.0 * np.pi * counts
    arg = np.outer(np.arange(n + 1) / n, w)
    sin, cos = libm.sin(arg), libm.cos(arg)
    return np.ascontiguousarray(np.vstack([sin @ amps, cos @ (amps * w),
                                           -(sin @ (amps * w * w))]))


@kernel(inline=True)
def fractal_lookup(phase, table):
    """(S, dS/dphase) at ``phase`` (cycles) from ``fractal_table``: cubic Hermite of S on
    (S, S') and of S' on (S', S'') between the two table points around the phase."""
    n = table.shape[1] - 1
    x = (phase - np.floor(phase)) * n
    i = int(x)
    if i >= n:  # phase a hair below a whole number rounds up to the cycle's end
        i = n - 1
    u = x - i
    h = 1.0 / n
    u2 = u * u
    u3 = u2 * u
    h00 = 2.0 * u3 - 3.0 * u2 + 1.0
    h10 = (u3 - 2.0 * u2 + u) * h
    h01 = 3.0 * u2 - 2.0 * u3
    h11 = (u3 - u2) * h
    s = h00 * table[0, i] + h10 * table[1, i] + h01 * table[0, i + 1] + h11 * table[1, i + 1]
    ds = h00 * table[1, i] + h10 * table[2, i] + h01 * table[1, i + 1] + h11 * table[2, i + 1]
    return s, ds


@kernel(inline=True)
def centre_backlash(cos_a, sin_a, cos_a0, sin_a0, alpha_t, rb_sum, inv_alpha_t):
    """Delta_b (m), d(Delta_b)/d(a_n) (m/rad) and a_n (rad) at working pressure angle a_n.

    a_n - alpha_t is a few milliradians, so its arcsine is taken by series (exact to
    rounding below 0.02 rad), which keeps the inverse trigonometry out of the hot path.
    """
    x = sin_a * cos_a0 - cos_a * sin_a0  # sin(a_n - alpha_t)
    if abs(x) < 0.02:
        x2 = x * x
        da = x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0))))
    else:
        da = np.arcsin(x)
    a = alpha_t + da
    tan_a = sin_a / cos_a
    return rb_sum * (tan_a - a - inv_alpha_t), rb_sum * tan_a * tan_a, a
