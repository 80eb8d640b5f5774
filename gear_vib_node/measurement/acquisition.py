"""The DAQ: an anti-alias filter and decimation from the chain's internal rate to the
sensor rate, then an ADC that clips and quantises the voltage.

- Anti-alias: a linear-phase Kaiser FIR (scipy.signal.firwin), flat to 0.4 x the sensor
  rate (ripple below 0.001 dB) and 90 dB down from the sensor's Nyquist frequency (0.5 x
  its rate) on, its delay removed (filters.FirDecimator): sample j of the sensor is the
  filtered voltage at t = j D / fs_internal, aligned with the model's channels and the
  tachometer. So the sensor stream runs L = (taps - 1) / 2 internal samples behind the
  model (about 1.1 ms at the defaults); an offline run is simulated L samples past its
  end for its last sensor samples (runtime/offline.py).
- ADC: ``daq.bits`` bits over ``daq.full_scale_range_v`` (from -FSR/2 to +FSR/2): one
  code is FSR / 2^bits; codes beyond the range clip (counted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_vib_node.measurement.filters import FirDecimator, anti_alias_taps

PASSBAND = 0.4  # x the sensor rate: flat up to here
STOPBAND = 0.5  # x the sensor rate: attenuated from here on
ATTENUATION_DB = 90.0


@dataclass(frozen=True)
class Adc:
    """Quantisation and clipping of a voltage."""

    bits: int
    full_scale_range_v: float

    @property
    def lsb(self) -> float:
        """One code (V)."""
        return self.full_scale_range_v / 2.0**self.bits

    def convert(self, v: np.ndarray) -> tuple[np.ndarray, int]:
        """(quantised volts, clipped samples): codes round to nearest, within
        [-2^(bits-1), 2^(bits-1) - 1]."""
        codes = np.rint(v / self.lsb)
        top = 2.0 ** (self.bits - 1)
        clipped = int(np.count_nonzero((codes < -top) | (codes > top - 1)))
        if clipped:
            np.clip(codes, -top, top - 1, out=codes)
        return codes * self.lsb, clipped


class Daq:
    """One channel of the DAQ's anti-alias decimation, with its state (the ADC that
    follows is stateless and shared: ``Adc``)."""

    def __init__(self, step: int):
        self.taps = anti_alias_taps(step, PASSBAND, STOPBAND, ATTENUATION_DB)
        self.decimator = FirDecimator(self.taps, step)

    @property
    def delay_samples(self) -> int:
        """Internal samples the output runs behind its input."""
        return self.decimator.half

    def decimate(self, first_index: int, volts: np.ndarray) -> tuple[int, np.ndarray]:
        """(index of the first sensor sample, its volts and those after it) for the
        voltages at internal samples first_index ...: the samples now complete."""
        return self.decimator.push(first_index, volts)
