"""The accelerometer: its mounted resonance, the IEPE coupling high-pass, its noise floor
and its range, from the acceleration at its base to the voltage it gives (a DAQ digitises
that: acquisition.py).

- Mounted resonance f_r: a second-order low-pass w_r^2 / (s^2 + 2 zeta_r w_r s + w_r^2),
  zeta_r = 0.03 (Q about 17, a stud or adhesive mount); 0 Hz: an ideal sensor.
- IEPE coupling: a first-order high-pass s / (s + w_h); 0 Hz: DC coupled.
- Noise: white, density n (ug/sqrt(Hz), one-sided, referred to acceleration), added to
  each sensor sample as the DAQ digitises it: sigma = n 1e-6 g sqrt(rate / 2) at the
  sensor rate, so that the band up to the sensor's Nyquist frequency holds density n
  (the same in the flat band as noise added before the anti-alias filter, at half the
  draws). Drawn from a counter-based generator (randomness.py) keyed by the seed, the
  sensor's place and the block of samples: the same samples however the run is cut,
  and a stream per place.
- Range: beyond +-range the output saturates (the samples are counted).
- Sensitivity: V = a / g x mV/g / 1000.

The resonance and the high-pass are discretised by the bilinear transform prewarped at
their corner, or at the top of the pass band for a resonance above it (its tail is what
the band sees; above the internal Nyquist frequency it has no peak to keep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from gear_vib_node.contract.channels import SENSOR_PLACES
from gear_vib_node.jit import kernel
from gear_vib_node.measurement.filters import Sos, pad_sections
from gear_vib_node.measurement.housing import bilinear_prewarped
from gear_vib_node.model.randomness import SENSOR_NOISE, generator

G = 9.80665  # m/s^2 per g
RESONANCE_DAMPING = 0.03
NOISE_BLOCK = 65536  # samples per counter-based draw (single precision: half the time, and
# a noise sample needs no more than 24 bits)


@dataclass
class Accelerometer:
    """One sensor: where it sits, its dynamics and noise, at the internal rate fs (Hz)."""

    place: str  # location.direction, e.g. pinion_bearing.y
    sensitivity_v: float  # V per m/s^2
    range_ms2: float  # m/s^2
    resonance_hz: float
    highpass_hz: float
    noise_ug: float  # ug/sqrt(Hz)
    seed: int
    fs: float  # the internal rate (Hz)
    rate_hz: float  # the sensor rate (Hz)
    edge_hz: float  # top of the pass band
    dynamics: Sos = field(init=False)
    _block: tuple[int, np.ndarray] | None = field(default=None, init=False)

    def __post_init__(self):
        # two sections always (pass-through where a part is ideal): one compiled shape
        self.dynamics = Sos(pad_sections(self.sections(), 2, identity=True))

    @property
    def name(self) -> str:
        """Its channel name: the place with an underscore (pinion_bearing_y)."""
        return self.place.replace(".", "_")

    def sections(self) -> np.ndarray:
        """The resonance and the high-pass as second-order sections (none if ideal)."""
        out = []
        if self.resonance_hz > 0.0:
            w = 2.0 * math.pi * self.resonance_hz
            b, a = bilinear_prewarped([w * w], [1.0, 2 * RESONANCE_DAMPING * w, w * w],
                                      self.fs, min(self.resonance_hz, self.edge_hz))
            out.append(signal.tf2sos(b, a))
        if self.highpass_hz > 0.0:
            w = 2.0 * math.pi * self.highpass_hz
            b, a = bilinear_prewarped([1.0, 0.0], [1.0, w], self.fs,
                                      min(self.highpass_hz, self.edge_hz))
            out.append(signal.tf2sos(b, a))
        return np.vstack(out) if out else np.empty((0, 6))

    def response(self, f: np.ndarray) -> np.ndarray:
        """The continuous response (V per m/s^2 over sensitivity: 1 in the flat band)
        at frequencies f (Hz)."""
        s = 2j * math.pi * np.asarray(f, dtype=float)
        h = np.ones_like(s)
        if self.resonance_hz > 0.0:
            w = 2.0 * math.pi * self.resonance_hz
            h = h * w * w / (s * s + 2 * RESONANCE_DAMPING * w * s + w * w)
        if self.highpass_hz > 0.0:
            h = h * s / (s + 2.0 * math.pi * self.highpass_hz)
        return h

    def sense(self, a: np.ndarray) -> tuple[np.ndarray, int]:
        """(volts, clipped samples) for the next accelerations a (m/s^2) at its base, at
        the internal rate: its dynamics, its range, its sensitivity."""
        out = np.empty(a.size)
        if a.size == 0:
            return out, 0
        clipped = _sense(a, self.dynamics.sos, self.dynamics.state(a[0]), self.range_ms2,
                         self.sensitivity_v, out)
        return out, int(clipped)

    def sense_args(self, first_input: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The arguments of ``sensor_sections`` (its dynamics at rest at ``first_input``
        if it has not started)."""
        return (self.dynamics.sos, self.dynamics.state(first_input), self.range_ms2,
                self.sensitivity_v)

    def noise_volts(self, first: int, n: int) -> np.ndarray:
        """Its noise (V) on sensor samples first .. first + n - 1."""
        if self.noise_ug <= 0.0 or n == 0:
            return np.zeros(n)
        sigma = self.noise_ug * 1e-6 * G * math.sqrt(self.rate_hz / 2.0)
        return (sigma * self.sensitivity_v) * self.noise(first, n)

    def noise(self, first_index: int, n: int) -> np.ndarray:
        """Standard normal draws for sensor samples first_index .. + n - 1."""
        out = np.empty(n)
        code = SENSOR_PLACES.index(self.place)
        done = 0
        while done < n:
            k = first_index + done
            block, offset = divmod(k, NOISE_BLOCK)
            if self._block is None or self._block[0] != block:
                rng = generator(self.seed, SENSOR_NOISE, (code << 40) | block)
                self._block = (block, rng.standard_normal(NOISE_BLOCK, dtype=np.float32))
            take = min(n - done, NOISE_BLOCK - offset)
            out[done:done + take] = self._block[1][offset:offset + take]
            done += take
        return out


@kernel(inline=True)
def sensor_sections(sos: np.ndarray, zi: np.ndarray, range_ms2: float, volts_per_ms2: float,
                    x: np.ndarray) -> int:
    """The sensor in place on x (m/s^2 in, volts out): its two sections (``sos`` padded
    to two with pass-through ones) in one pass with their states in registers, its
    range, its sensitivity; the count of samples beyond its range (clipped) returned."""
    s0, s1 = sos[0], sos[1]
    p0, q0, p1, q1 = zi[0, 0], zi[0, 1], zi[1, 0], zi[1, 1]
    clipped = 0
    for r in range(x.size):
        v = x[r]
        y0 = s0[0] * v + p0
        p0, q0 = s0[1] * v - s0[4] * y0 + q0, s0[2] * v - s0[5] * y0
        y = s1[0] * y0 + p1
        p1, q1 = s1[1] * y0 - s1[4] * y + q1, s1[2] * y0 - s1[5] * y
        if y > range_ms2:
            y = range_ms2
            clipped += 1
        elif y < -range_ms2:
            y = -range_ms2
            clipped += 1
        x[r] = y * volts_per_ms2
    zi[0, 0], zi[0, 1], zi[1, 0], zi[1, 1] = p0, q0, p1, q1
    return clipped


@kernel
def _sense(a: np.ndarray, sos: np.ndarray, zi: np.ndarray, range_ms2: float,
           volts_per_ms2: float, out: np.ndarray) -> int:
    for r in range(a.size):
        out[r] = a[r]
    return sensor_sections(sos, zi, range_ms2, volts_per_ms2, out)
