"""Operating profiles over simulated time: the pinion's speed, the gear's load and the
random load (numerics only; the kernels read them as arrays, model/equations.py).

- ``SpeedProfile``: piecewise-linear pinion speed, segments (start s, speed rad/s,
  acceleration rad/s^2, angle rad at the start), the angle its exact integral; the last
  segment holds its speed.
- ``LoadProfile``: piecewise-linear load torque on the gear, segments (start s, torque
  N*m, rate N*m/s); the last holds.
- ``RandomLoad``: an Ornstein-Uhlenbeck torque on the pinion side, sampled every ``dt``
  and interpolated linearly. Its samples are drawn in blocks of fixed length, block b from
  a counter-based generator keyed by (seed, b) and continuing from the last value of
  block b - 1, so the value at any time is the same however the run is cut into chunks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gear_vib_node.model.randomness import RANDOM_LOAD, generator

NOISE_BLOCK = 4096  # samples per block of the random load
NOISE_DT_RANGE = (1e-5, 1e-3)  # s: a tenth of the correlation time, within these


@dataclass(frozen=True)
class SpeedProfile:
    """The pinion's base speed over time (no segment: not used, the constant OMEGA1)."""

    starts: tuple[float, ...] = ()
    speeds: tuple[float, ...] = ()
    accels: tuple[float, ...] = ()
    angles: tuple[float, ...] = ()

    def array(self) -> np.ndarray:
        """4 x S for the kernel (Packed.motion)."""
        return np.array([self.starts, self.speeds, self.accels, self.angles],
                        dtype=np.float64).reshape(4, len(self.starts))

    @classmethod
    def ramp(cls, t0: float, theta0: float, omega0: float, omega1: float,
             duration: float) -> SpeedProfile:
        """From speed omega0 at t0 (angle theta0) linearly to omega1 over ``duration`` s,
        then held; duration 0 is a step."""
        if duration <= 0.0 or omega1 == omega0:
            return cls((t0,), (omega1,), (0.0,), (theta0,))
        acc = (omega1 - omega0) / duration
        theta1 = theta0 + omega0 * duration + 0.5 * acc * duration * duration
        return cls((t0, t0 + duration), (omega0, omega1), (acc, 0.0), (theta0, theta1))


def speed_at(motion: np.ndarray, omega1: float, t: float) -> float:
    """The base speed (rad/s) at t of a Packed.motion array (empty: omega1)."""
    if motion.shape[1] == 0:
        return omega1
    k = int(np.searchsorted(motion[0], t, side="right")) - 1
    k = max(k, 0)
    ts = t - motion[0, k]
    return float(motion[1, k] + (motion[2, k] * ts if ts > 0.0 else 0.0))


@dataclass(frozen=True)
class LoadProfile:
    """The gear's load torque over time (no segment: the constant T2)."""

    starts: tuple[float, ...] = ()
    torques: tuple[float, ...] = ()
    rates: tuple[float, ...] = ()

    def array(self) -> np.ndarray:
        """3 x S for the kernel (Packed.load)."""
        return np.array([self.starts, self.torques, self.rates],
                        dtype=np.float64).reshape(3, len(self.starts))

    @classmethod
    def ramp(cls, t0: float, torque0: float, torque1: float, duration: float
             ) -> LoadProfile:
        """From torque0 at t0 linearly to torque1 over ``duration`` s, then held."""
        if duration <= 0.0 or torque1 == torque0:
            return cls((t0,), (torque1,), (0.0,))
        return cls((t0, t0 + duration), (torque0, torque1),
                   ((torque1 - torque0) / duration, 0.0))


def load_at(load: np.ndarray, t2: float, t: float) -> float:
    """The profiled load torque (N*m) at t of a Packed.load array (empty: t2)."""
    if load.shape[1] == 0:
        return t2
    k = max(int(np.searchsorted(load[0], t, side="right")) - 1, 0)
    ts = t - load[0, k]
    return float(load[1, k] + (load[2, k] * ts if ts > 0.0 else 0.0))


def held(profile: np.ndarray, t: float) -> bool:
    """Whether a speed or load profile (Packed.motion, Packed.load) holds its last value
    at t (s): it has no segment, or t is past the start of its last one, whose rate is 0.
    Its value is then the parameter's own, not the rate or torque it was converted to."""
    return profile.shape[1] == 0 or (t >= profile[0, -1] and profile[2, -1] == 0.0)


@dataclass
class RandomLoad:
    """Ornstein-Uhlenbeck torque (N*m on the pinion side): standard deviation ``sigma``,
    correlation time ``tau`` (s), from ``seed``; stationary from t = 0."""

    sigma: float
    tau: float
    seed: int
    _blocks: dict[int, np.ndarray] = field(default_factory=dict)
    _ends: dict[int, float] = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """Sample spacing (s): a tenth of the correlation time, within NOISE_DT_RANGE."""
        lo, hi = NOISE_DT_RANGE
        return min(max(0.1 * self.tau, lo), hi)

    def _block(self, b: int) -> np.ndarray:
        """Block b's samples (N*m), made from block b - 1's last one."""
        if b in self._blocks:
            return self._blocks[b]
        start = max((k for k in self._ends if k < b), default=-1)
        x_prev = self._ends.get(start, 0.0)
        phi = math.exp(-self.dt / self.tau)
        kick = self.sigma * math.sqrt(1.0 - phi * phi)
        for k in range(start + 1, b + 1):
            rng = generator(self.seed, RANDOM_LOAD, k)
            xi = rng.standard_normal(NOISE_BLOCK)
            out = np.empty(NOISE_BLOCK)
            x = self.sigma * xi[0] if k == 0 else phi * x_prev + kick * xi[0]
            out[0] = x
            for i in range(1, NOISE_BLOCK):
                x = phi * x + kick * xi[i]
                out[i] = x
            self._ends[k] = x_prev = float(out[-1])
            if k >= b - 1:
                self._blocks[k] = out
        for k in [k for k in self._blocks if k < b - 2]:
            del self._blocks[k]
        return self._blocks[b]

    @classmethod
    def of(cls, params) -> RandomLoad | None:
        """The random load of a parameter set (None: operating.torque_noise_nm is 0)."""
        sigma = float(params["operating.torque_noise_nm"])
        if sigma <= 0.0:
            return None
        return cls(sigma, float(params["operating.torque_noise_time_s"]),
                   int(params["operating.torque_noise_seed"]))

    def window(self, t_lo: float, t_hi: float) -> tuple[int, np.ndarray]:
        """(i0, samples) covering [t_lo, t_hi] (s) in whole blocks: sample j of the window
        is the process at (i0 + j) dt."""
        b_lo = max(int(math.floor(max(t_lo, 0.0) / self.dt)) // NOISE_BLOCK, 0)
        b_hi = max(int(math.floor(max(t_hi, 0.0) / self.dt)) // NOISE_BLOCK + 1, b_lo)
        parts = [self._block(b) for b in range(b_lo, b_hi + 1)]
        return b_lo * NOISE_BLOCK, np.concatenate(parts)

    def at(self, t: np.ndarray) -> np.ndarray:
        """The torque (N*m) at times t (s), as the kernel interpolates it."""
        t = np.asarray(t, dtype=np.float64)
        i0, values = self.window(float(t.min()), float(t.max()))
        return np.interp(t / self.dt - i0, np.arange(values.size), values)
