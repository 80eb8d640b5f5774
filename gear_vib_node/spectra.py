"""Amplitude spectra over a sliding window of the latest samples.

Scaling: single-sided amplitude. The window's mean is removed, a Hann window applied, and
|X_k| scaled by 2 / sum(w) (by 1 / sum(w) at DC and Nyquist), so that a sinusoid of
amplitude A at a bin frequency shows a peak of height A, in the channel's own unit.
"""

from __future__ import annotations

from functools import cache

import numpy as np


@cache
def _window(n: int) -> tuple[np.ndarray, float]:
    """Hann window without its zero end points, and the amplitude scale 2/sum(w)."""
    w = np.hanning(n + 2)[1:-1]
    w.flags.writeable = False
    return w, 2.0 / w.sum()


def amplitude_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies in Hz, amplitudes) of the columns of ``x`` (samples x channels)."""
    f, amp = channel_spectra(np.ascontiguousarray(np.asarray(x, dtype=float).T), fs)
    return f, amp.T


def channel_spectra(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies in Hz, amplitudes (channels x bins)) of the rows of ``x`` (channels x
    samples, each row one channel's samples: every step reads memory in order)."""
    n = x.shape[1]
    w, scale = _window(n)
    xw = x - x.mean(axis=1, keepdims=True)
    xw *= w  # in place: numpy's elision of the temporary in (x - mean) * w cost 0.3 ms
    amp = np.abs(np.fft.rfft(xw, axis=1))
    amp *= scale
    amp[:, 0] *= 0.5
    if n % 2 == 0:
        amp[:, -1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


class SpectrumBuffer:
    """The last ``length`` samples of some channels, as a ring buffer (channel-major: each
    channel's window is one contiguous row for the FFT)."""

    def __init__(self, length: int, n_channels: int, fs: float):
        self.length = length
        self.fs = fs
        self._buf = np.zeros((n_channels, length))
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
        f, amp = channel_spectra(np.roll(self._buf, -self._head, axis=1), self.fs)
        out = np.empty((f.size, 1 + amp.shape[0]))
        out[:, 0] = f
        out[:, 1:] = amp.T
        return out
