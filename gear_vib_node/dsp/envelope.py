"""Envelope analysis for bearing diagnostics: the kurtogram that finds the band where the
impulses of a defect ring, and the squared-envelope spectrum of that band, whose lines
sit at the defect's passing frequency.

The kurtogram follows Antoni (2007, "Fast computation of the kurtogram for the detection
of transient faults", MSSP 21): the band [0, fs/2] is cut at level k into 2^k bands, and
between two levels into 3 * 2^(k-1) more (the "1/3-binary" tree), and each band's
spectral kurtosis, K = <|c|^4> / <|c|^2>^2 - 2 of its complex envelope c, says how
impulsive the signal is there (0 for Gaussian noise, -1 for a steady tone). Antoni computes
the envelopes with a tree of quasi-analytic filters and decimation; here each band's
envelope comes from the signal's FFT, kept over the band and shifted to 0 Hz (an ideal
band-pass), which gives the same grid of bands. The kurtogram takes each band's envelope
back at four times the band's width, not at the signal's rate (|c|^4 holds frequencies
below twice the width): an inverse FFT of the band's bins only, with the moments of the
full rate within a few per cent in the narrowest bands.

The FFT takes the record as periodic, so a record whose last sample does not meet its
first (a tone that does not fill it with whole periods, the shafts' slow swings) would
carry a jump at its ends: an impulse in every band, far above a healthy bearing's
kurtosis. Both the kurtogram and the squared envelope work on the record tapered at its
ends (``tapered``: its mean removed, then a Tukey window, cosine ramps over TAPER of it),
and the kurtogram takes each band's kurtosis between the ramps only: a ramp spreads a
strong tone next to a band into it, at the record's ends, which would be impulsive too.

The squared-envelope spectrum (Randall & Antoni 2011, "Rolling element bearing
diagnostics: a tutorial", MSSP 25) is the spectrum of |c|^2, its mean removed; its lines
are reported in dB over the spectrum's floor (its median near the line).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_LEVEL = 8  # 2^8 = 256 bands at the finest level: 100 Hz wide at 51.2 kHz
FLOOR_BINS = 50  # bins either side of a line whose median is its floor
TAPER = 0.1  # the share of the record in the Tukey window's ramps (half at each end)


@dataclass(frozen=True)
class Band:
    """A band of the kurtogram: its level (a half for the 1/3 levels), its edges (Hz)
    and its spectral kurtosis."""

    level: float
    lo_hz: float
    hi_hz: float
    kurtosis: float

    @property
    def centre_hz(self) -> float:
        return 0.5 * (self.lo_hz + self.hi_hz)


def _ramp(n: int) -> int:
    """The samples in each of the window's two ramps."""
    return int(0.5 * TAPER * n)


def window(n: int) -> np.ndarray:
    """A Tukey window of ``n`` samples: cosine ramps over TAPER of them, half at each
    end, 1 between."""
    w = np.ones(n)
    ramp = _ramp(n)
    if ramp:
        rise = 0.5 * (1.0 - np.cos(np.pi * (np.arange(ramp) + 0.5) / ramp))
        w[:ramp], w[n - ramp:] = rise, rise[::-1]
    return w


def tapered(x: np.ndarray) -> np.ndarray:
    """``x`` less its mean, under the ``window``: its ends meet at 0 (see the module's
    notes)."""
    x = np.asarray(x, dtype=float)
    return (x - x.mean()) * window(x.size)


def _band_bins(f: np.ndarray, lo_hz: float, hi_hz: float, fs: float) -> np.ndarray:
    """The FFT bins (their indices) of the band [lo, hi) Hz; ValueError when none."""
    keep = np.flatnonzero((f >= lo_hz) & (f < hi_hz))
    if keep.size == 0:
        raise ValueError(f"band [{lo_hz:g}, {hi_hz:g}] Hz holds no bin of {f.size} "
                         f"samples at {fs:g} Hz")
    return keep


def band_envelope(x: np.ndarray, fs: float, lo_hz: float, hi_hz: float) -> np.ndarray:
    """The complex envelope of ``x`` (sampled at ``fs`` Hz) in the band [lo, hi] Hz: the
    positive frequencies of the band, shifted to 0 Hz, back in time."""
    n = x.size
    spec = np.fft.fft(np.asarray(x, dtype=float))
    keep = _band_bins(np.fft.fftfreq(n, 1.0 / fs), lo_hz, hi_hz, fs)
    analytic = np.zeros(n, dtype=complex)
    analytic[keep] = 2.0 * spec[keep]
    t = np.arange(n) / fs
    return np.fft.ifft(analytic) * np.exp(-2j * np.pi * lo_hz * t)


def spectral_kurtosis(c: np.ndarray) -> float:
    """K = <|c|^4> / <|c|^2>^2 - 2 of a complex envelope: 0 for Gaussian noise, larger
    for impulses."""
    p = np.abs(c) ** 2
    mean = p.mean()
    return float((p * p).mean() / (mean * mean) - 2.0) if mean > 0.0 else 0.0


def kurtogram_bands(fs: float, levels: int) -> list[tuple[float, float, float]]:
    """(level, lo Hz, hi Hz) of every band of the 1/3-binary tree down to ``levels``."""
    if not 1 <= levels <= MAX_LEVEL:
        raise ValueError(f"levels: {levels}; allowed 1 .. {MAX_LEVEL}")
    nyquist = 0.5 * fs
    out = []
    for k in range(levels + 1):
        for count, level in ((2**k, float(k)), (3 * 2 ** (k - 1), k + np.log2(3) - 1)):
            if level != k and not 1 <= k < levels:
                continue  # the 1/3 levels lie between 1 and 2, ..., levels - 1 and levels
            width = nyquist / count
            out += [(level, i * width, (i + 1) * width) for i in range(count)]
    return out


def kurtogram(x: np.ndarray, fs: float, levels: int = 6) -> list[Band]:
    """The spectral kurtosis of every band of the 1/3-binary tree, of the record
    ``tapered``, between the window's ramps; each band's envelope at four times the
    band's width (its bins alone, back in time; see the module's notes)."""
    x = np.asarray(x, dtype=float)
    if x.size < 64 or not np.all(np.isfinite(x)):
        raise ValueError(f"{x.size} samples; allowed at least 64 finite samples")
    n = x.size
    spec = np.fft.fft(tapered(x))
    f = np.fft.fftfreq(n, 1.0 / fs)
    ramp = _ramp(n)
    out = []
    for level, lo, hi in kurtogram_bands(fs, levels):
        keep = _band_bins(f, lo, hi, fs)
        m = 4 * keep.size
        c = np.fft.ifft(spec[keep], n=m)
        flat = c[math.ceil(ramp * m / n):math.floor((n - ramp) * m / n)]
        out.append(Band(level, lo, hi, spectral_kurtosis(flat)))
    return out


def best_band(x: np.ndarray, fs: float, levels: int = 6, min_hz: float = 0.0,
              max_hz: float | None = None) -> Band:
    """The band of largest spectral kurtosis (where a defect's impulses ring), of those
    within [min_hz, max_hz] (Hz). ``max_hz``: a sensor's anti-alias passband (above it a
    filtered signal keeps only the leak of its largest impulse, whose kurtosis is the
    largest of all); ``min_hz``: above the shafts' and the load zone's modulation, whose
    once-per-revolution swings are impulsive too (Randall & Antoni 2011 demodulate above
    the gear mesh's dominant harmonics)."""
    top = 0.5 * fs if max_hz is None else max_hz
    bands = [b for b in kurtogram(x, fs, levels) if b.lo_hz >= min_hz and b.hi_hz <= top]
    if not bands:
        raise ValueError(f"the band [{min_hz:g}, {top:g}] Hz holds no band of the "
                         f"kurtogram; allowed a band wider than {0.5 * fs / 2**levels:g} Hz")
    return max(bands, key=lambda b: b.kurtosis)


def squared_envelope_spectrum(x: np.ndarray, fs: float, band: Band
                              ) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies Hz, amplitudes) of the squared envelope of ``x`` (``tapered``) in
    ``band``, its mean removed (amplitudes in the signal's unit squared)."""
    p = np.abs(band_envelope(tapered(x), fs, band.lo_hz, band.hi_hz)) ** 2
    p -= p.mean()
    amp = np.abs(np.fft.rfft(p)) * 2.0 / p.size
    return np.fft.rfftfreq(p.size, 1.0 / fs), amp


def line_db(freq: np.ndarray, amp: np.ndarray, at_hz: float, tolerance: float = 0.015
            ) -> tuple[float, float]:
    """(dB over the floor, frequency Hz) of the largest bin within ``tolerance``
    (relative) of ``at_hz``, or within one bin where the bins are coarser (a short
    signal); the floor is the median of the FLOOR_BINS bins either side."""
    step = float(freq[1] - freq[0]) if freq.size > 1 else 0.0
    near = np.flatnonzero(np.abs(freq - at_hz) <= max(tolerance * at_hz, step))
    if near.size == 0:
        raise ValueError(f"{at_hz:g} Hz: outside the spectrum (0 .. {freq[-1]:g} Hz)")
    peak = near[np.argmax(amp[near])]
    lo, hi = max(1, peak - FLOOR_BINS), min(amp.size, peak + FLOOR_BINS + 1)
    around = np.r_[amp[lo:near[0]], amp[near[-1] + 1:hi]]
    floor = float(np.median(around)) if around.size else float(np.median(amp[1:]))
    return 20.0 * np.log10(amp[peak] / floor) if floor > 0 else np.inf, float(freq[peak])


MIN_BAND_HZ = 2000.0  # the kurtogram's search starts here (best_band's min_hz)
HARMONICS = (1, 2, 3)
ENVELOPE_INDICATORS: dict[str, tuple[str, str]] = {
    "envelope_lo_hz": ("Hz", "lower edge of the demodulated band: the kurtogram's band of "
                             "largest spectral kurtosis above 2 kHz (Antoni 2007)"),
    "envelope_hi_hz": ("Hz", "upper edge of that band"),
    "spectral_kurtosis": ("1", "that band's spectral kurtosis (0 for Gaussian noise)"),
    **{f"bpfo_{h}x_db": ("dB", f"squared-envelope line at {h} x BPFO over the floor")
       for h in HARMONICS},
    **{f"bpfi_{h}x_db": ("dB", f"squared-envelope line at {h} x BPFI over the floor")
       for h in HARMONICS},
    "bpfi_lsb_db": ("dB", "line at BPFI - 1x (the inner race's load-zone sideband)"),
    "bpfi_usb_db": ("dB", "line at BPFI + 1x"),
    **{f"bsf2_{h}x_db": ("dB", f"line at {h} x 2 BSF (a ball defect strikes both races)")
       for h in HARMONICS},
    "bsf2_lsb_db": ("dB", "line at 2 BSF - FTF (the cage carries the defect round)"),
    "bsf2_usb_db": ("dB", "line at 2 BSF + FTF"),
}


def bearing_lines(x: np.ndarray, fs: float, shaft_hz: float, orders: dict[str, float],
                  max_hz: float | None = None) -> dict[str, float]:
    """The envelope indicators (``ENVELOPE_INDICATORS``, in order) of signal ``x`` at
    ``fs`` (Hz) for a bearing on a shaft turning at ``shaft_hz`` (Hz) whose fault
    orders are ``orders`` (ftf, bpfo, bpfi, bsf per revolution): the squared-envelope
    spectrum of the kurtogram's best band in [MIN_BAND_HZ, max_hz] and its lines at BPFO,
    BPFI with its +-1x sidebands and 2 BSF with its +-FTF sidebands, and their
    harmonics, in dB over the spectrum's floor. ValueError when the band or a line is
    beyond the signal."""
    band = best_band(x, fs, min_hz=min(MIN_BAND_HZ, 0.25 * fs), max_hz=max_hz)
    freq, amp = squared_envelope_spectrum(x, fs, band)
    lines = {"bpfo": orders["bpfo"], "bpfi": orders["bpfi"], "bsf2": 2.0 * orders["bsf"]}
    out = {"envelope_lo_hz": band.lo_hz, "envelope_hi_hz": band.hi_hz,
           "spectral_kurtosis": band.kurtosis}
    for name, order in lines.items():
        for h in HARMONICS:
            out[f"{name}_{h}x_db"] = line_db(freq, amp, h * order * shaft_hz)[0]
    for name, side in (("bpfi", 1.0), ("bsf2", orders["ftf"])):
        out[f"{name}_lsb_db"] = line_db(freq, amp, (lines[name] - side) * shaft_hz)[0]
        out[f"{name}_usb_db"] = line_db(freq, amp, (lines[name] + side) * shaft_hz)[0]
    return {k: float(out[k]) for k in ENVELOPE_INDICATORS}


def shaft_hz(t: np.ndarray, angle: np.ndarray) -> float:
    """A shaft's mean speed (Hz, revolutions per second) from its unwrapped angle (rad)
    at times t (s), either turning sense."""
    return abs(float(angle[-1] - angle[0])) / (2.0 * np.pi * float(t[-1] - t[0]))
