"""Amplitude spectra over a sliding window of the latest samples.

Scaling: single-sided amplitude. The window's mean is removed, a Hann window applied, and
|X_k| scaled by 2 / sum(w) (by 1 / sum(w) at DC and Nyquist), so that a sinusoid of
amplitude A at a bin frequency shows a peak of height A, in the channel's own unit.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from gear_vib_node.jit import kernel


@cache
def _window(n: int) -> tuple[np.ndarray, float]:
    """Hann window without its zero end points, and the amplitude scale 2/sum(w)."""
    w = np.hanning(n + 2)[1:-1]
    w.flags.writeable = False
    return w, 2.0 / w.sum()


def amplitude_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies in Hz, amplitudes (bins x channels)) of the columns of ``x`` (samples x
    channels), sampled at ``fs`` (Hz); amplitudes in the channels' units."""
    rows = spectrum_rows(np.ascontiguousarray(np.asarray(x, dtype=float).T), 0, fs)
    return rows[:, 0].copy(), rows[:, 1:]


def spectrum_rows(ring: np.ndarray, head: int, fs: float,
                  work: np.ndarray | None = None) -> np.ndarray:
    """Rows ``[frequency (Hz), amp_1, ..., amp_n]`` of the rows of ``ring`` (channels x
    samples, each row a window of one channel that starts at column ``head`` and wraps
    around: a ring buffer, read in time order without a copy). ``work``, of the ring's
    shape, is scratch: a buffer that keeps one saves its page faults at every window.

    The windowing and the amplitudes are compiled loops around numpy's FFT: through
    numpy (a rolled copy, a mean, a windowed temporary, complex magnitudes, a transposed
    copy) the default stream's 8 x 8192 window took 1.8-2.7 ms, where this takes
    0.6-0.7 ms.
    """
    n = ring.shape[1]
    w, scale = _window(n)
    work = np.empty_like(ring) if work is None else work
    _windowed(ring, head, w, work)
    spec = np.fft.rfft(work, axis=1)
    out = np.empty((spec.shape[1], 1 + ring.shape[0]))
    _amplitude_rows(spec, np.fft.rfftfreq(n, 1.0 / fs), scale, n % 2 == 0, out)
    return out


@kernel
def _windowed(ring, head, w, out):
    """out[j] = (the ring's row j in time order, from column ``head``, less its mean)
    times the window ``w``."""
    c, n = ring.shape
    for j in range(c):
        total = 0.0
        for i in range(head, n):
            total += ring[j, i]
        for i in range(head):
            total += ring[j, i]
        # a second pass takes the first one's rounding out of the mean: a channel whose
        # mean dwarfs its fluctuation (the centre distance) would leak it into its lowest
        # bins (numpy's pairwise mean left 1.5e-9 of the peak there, this 3e-16)
        rough = total / n
        rest = 0.0
        for i in range(n):
            rest += ring[j, i] - rough
        mean = rough + rest / n
        for i in range(n - head):
            out[j, i] = (ring[j, head + i] - mean) * w[i]
        for i in range(head):
            out[j, n - head + i] = (ring[j, i] - mean) * w[n - head + i]


@kernel
def _amplitude_rows(spec, freq, scale, nyquist, out):
    """out[k] = [freq[k], |spec[0, k]| scale, |spec[1, k]| scale, ...], halved at DC and,
    if ``nyquist`` (an even window), at the last bin: single-sided amplitudes."""
    c, bins = spec.shape
    for k in range(bins):
        out[k, 0] = freq[k]
        for j in range(c):
            z = spec[j, k]
            out[k, 1 + j] = np.sqrt(z.real * z.real + z.imag * z.imag) * scale
    for j in range(c):
        out[0, 1 + j] *= 0.5
        if nyquist:
            out[bins - 1, 1 + j] *= 0.5


class SpectrumBuffer:
    """The last ``length`` samples of some channels, as a ring buffer (channel-major: each
    channel's window is one contiguous row for the FFT)."""

    def __init__(self, length: int, n_channels: int, fs: float):
        self.length = length
        self.fs = fs
        self._buf = np.zeros((n_channels, length))
        self._work = np.empty_like(self._buf)  # spectrum_rows' scratch
        self._filled = 0
        self._head = 0  # next sample to write

    @property
    def ready(self) -> bool:
        """True once a whole window has been seen."""
        return self._filled >= self.length

    def push(self, rows: np.ndarray) -> None:
        """Append samples (rows x channels), keeping only the newest ``length``."""
        rows = rows[-self.length:]
        n = rows.shape[0]
        end = self._head + n
        if end <= self.length:
            self._buf[:, self._head:end] = rows.T
        else:
            split = self.length - self._head
            self._buf[:, self._head:] = rows[:split].T
            self._buf[:, : n - split] = rows[split:].T
        self._head = end % self.length
        self._filled = min(self.length, self._filled + n)

    def window(self) -> np.ndarray:
        """The buffered samples in time order (samples x channels)."""
        return np.roll(self._buf, -self._head, axis=1).T

    def spectrum(self) -> np.ndarray:
        """Rows ``[frequency, amp_1, ..., amp_n]`` for the current window."""
        return spectrum_rows(self._buf, self._head, self.fs, self._work)
