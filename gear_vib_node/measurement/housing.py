"""The transmission path: from the forces the supports pass to the housing, to the
acceleration of the housing at a sensor's location.

Each body's support (bearing and shaft in series) is a spring k and a damper c per
direction (equations.support_constants); it passes F = k q + c q' to the housing (N), q
and q' the body's displacement and velocity (the state). The housing at a location is a
sum of modes, each an accelerance (acceleration per force)

    A_i(s) = g_i s^2 / (s^2 + 2 zeta_i w_i s + w_i^2),   g_i = 2 zeta_i G_i,

so that the mode alone has |A_i(j w_i)| = G_i, ``housing.mode_gain``, at its frequency
w_i = 2 pi ``housing.mode_hz`` ((m/s^2)/N), rises as w^2 below it (a stiff housing moves
little at low frequency: no response to a static load) and tends to its mass line g_i
above. A sensor on a bearing reads the modes driven by that bearing's force in its
direction plus ``housing.coupling`` times the other bearing's (the casing joins them).

Discretised at the chain's internal rate fs by the matched z-transform: the poles mapped
exactly, the double zero at s = 0 kept at z = 1, the gain matched at the mode's
frequency. Peaks keep their frequency and gain, and the band between them follows the
continuous sum (within 1 % at the defaults). A mode above 0.45 fs (beyond any pass band)
is discretised by the bilinear transform exact at the pass band's top instead, where its
tail is what the band sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from gear_vib_node.jit import kernel
from gear_vib_node.model.packing import support_constants

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Mode:
    """One housing mode: frequency (Hz), damping ratio, gain at resonance ((m/s^2)/N)."""

    hz: float
    damping: float
    gain: float

    def sos(self, fs: float, edge_hz: float) -> np.ndarray:
        """Its accelerance as one second-order section at the sample rate fs (Hz), by the
        matched z-transform below 0.45 fs (``_matched``); above, where no peak fits, by
        the bilinear transform exact at ``edge_hz``, the top of the pass band, where its
        tail is what the band sees."""
        w = 2.0 * math.pi * self.hz
        g = 2.0 * self.damping * self.gain
        if self.hz < 0.45 * fs:
            b, a = self._matched(fs)
        else:
            b, a = bilinear_prewarped([g, 0.0, 0.0], [1.0, 2.0 * self.damping * w, w * w],
                                      fs, edge_hz)
        return signal.tf2sos(b, a)

    def _matched(self, fs: float) -> tuple[np.ndarray, np.ndarray]:
        """Poles mapped exactly (z = exp(p / fs)), the double zero at s = 0 to z = 1 (no
        response to a static force), the gain matched at the mode's frequency: within
        1 % of the continuous accelerance up to 0.4 x the sensor rate at the defaults."""
        w = 2.0 * math.pi * self.hz
        pole = complex(-self.damping * w, w * math.sqrt(1.0 - self.damping**2))
        z = np.exp(pole / fs)
        den = np.array([1.0, -2.0 * z.real, abs(z) ** 2])
        num = np.array([1.0, -2.0, 1.0])
        at = np.exp(-2j * math.pi * self.hz / fs)  # z^-1 at the mode's frequency
        digital = np.polyval(num[::-1], at) / np.polyval(den[::-1], at)
        return num * abs(self.response(np.array([self.hz]))[0]) / abs(digital), den

    def response(self, f: np.ndarray) -> np.ndarray:
        """The continuous accelerance at frequencies f (Hz), complex ((m/s^2)/N)."""
        s = 2j * math.pi * np.asarray(f, dtype=float)
        w = 2.0 * math.pi * self.hz
        return 2.0 * self.damping * self.gain * s**2 / (s**2 + 2 * self.damping * w * s
                                                        + w * w)


def bilinear_prewarped(b: list[float], a: list[float], fs: float, f0: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The bilinear transform of b(s)/a(s) at fs (Hz) that is exact at f0 (Hz), below
    fs / 2."""
    w0 = 2.0 * math.pi * f0
    k = w0 / math.tan(w0 / (2.0 * fs))  # s = k (z - 1) / (z + 1)
    return signal.bilinear(b, a, fs=k / 2.0)


class Housing:
    """The modes of the housing, as filters at one sample rate, with their state."""

    def __init__(self, modes: list[Mode], coupling: float, fs: float, edge_hz: float,
                 k: np.ndarray, c: np.ndarray):
        self.modes = modes
        self.coupling = coupling
        self.k, self.c = k, c
        self.fs = fs
        self._sos = np.vstack([m.sos(fs, edge_hz) for m in modes])

    @classmethod
    def of(cls, params, fs: float, edge_hz: float) -> Housing:
        """The housing of a parameter set, at the chain's internal rate fs (Hz), exact up
        to ``edge_hz``."""
        modes = [Mode(f, z, g) for f, z, g in zip(params["housing.mode_hz"],
                                                  params["housing.mode_damping"],
                                                  params["housing.mode_gain"], strict=True)]
        k, c = support_constants(params)
        return cls(modes, float(params["housing.coupling"]), fs, edge_hz, k, c)

    def drive_args(self, body: int, axis: int) -> tuple[int, int, float, float, float,
                                                        float]:
        """The arguments of ``drive_at`` for a sensor on ``body``'s bearing (0 pinion,
        1 gear) along ``axis`` (0 x, 1 y, 2 z)."""
        other = 1 - body
        return (3 * body + axis, 3 * other + axis, float(self.k[axis]),
                float(self.c[body, axis]), float(self.c[other, axis]), self.coupling)

    def sections(self) -> np.ndarray:
        """One second-order section per mode, rows in mode order (in parallel: their
        outputs add)."""
        return self._sos

    def response(self, f: np.ndarray) -> np.ndarray:
        """The continuous accelerance of all modes at f (Hz) ((m/s^2)/N)."""
        return sum((m.response(f) for m in self.modes), np.zeros(np.shape(f), complex))


@kernel(inline=True)
def drive_at(row: np.ndarray, own: int, other: int, k: float, c_own: float,
             c_other: float, coupling: float) -> float:
    """The force (N) that drives a sensor on a bearing, from one state row (displacements
    0..5, velocities 7..12): k q_own + c_own v_own + coupling (k q_other + c_other
    v_other), ``own`` and ``other`` the state indices of the two bodies' displacement
    along the sensor's direction."""
    return (k * row[own] + c_own * row[7 + own]
            + coupling * (k * row[other] + c_other * row[7 + other]))

