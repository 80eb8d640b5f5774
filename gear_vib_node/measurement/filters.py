"""Stateful filters for signals that arrive in chunks: each sample's output is the same
bits however the stream is cut, because every output is computed by the same operations
in the same order from the same inputs.

- ``Sos``: second-order sections in cascade or in parallel and their state, carried
  from chunk to chunk and started at rest at the first input value (no start-up
  transient from a static load); the compiled passes that step them are the chain's
  (chain.py, sensor.py), which read ``sos`` and ``state``.
- ``FirDecimator``: a linear-phase low-pass FIR that keeps every D-th sample, centred
  (its delay compensated, as a DAQ's filter-delay removal does): output sample j is the
  filtered input at internal sample j D, so it needs L = (N - 1) / 2 samples after it and
  comes out that much later. Before the first input the signal is taken as its first
  value.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from gear_vib_node.jit import kernel


class Sos:
    """Second-order sections with their state, in cascade (each feeds the next) or in
    parallel (each filters the input; the outputs add)."""

    def __init__(self, sos: np.ndarray, parallel: bool = False):
        self.sos = np.ascontiguousarray(np.atleast_2d(sos), dtype=np.float64)
        self.parallel = parallel
        self._zi: np.ndarray | None = None

    def state(self, x0: float) -> np.ndarray:
        """The state, for the compiled pass that steps the sections; at rest at x0 (the
        first input) if it has not started."""
        if self._zi is None:
            self._zi = self._at_rest(x0)
        return self._zi

    def _at_rest(self, x0: float) -> np.ndarray:
        """The state that a constant input x0 leaves (scipy's steady state per section)."""
        if self.sos.shape[0] == 0:
            return np.zeros((0, 2))
        if not self.parallel:
            return np.ascontiguousarray(signal.sosfilt_zi(self.sos) * x0)
        return np.vstack([signal.sosfilt_zi(row[None, :]) * x0 for row in self.sos])


def pad_sections(sos: np.ndarray, multiple: int, identity: bool = False) -> np.ndarray:
    """Sections padded to a multiple of ``multiple`` rows (at least one group) with
    silent ones (output 0: for sections in parallel) or, with ``identity``, ones that
    pass their input unchanged (for a cascade); either changes no bit of the result."""
    rows = max(multiple, -(-sos.shape[0] // multiple) * multiple)
    pad = np.zeros((rows - sos.shape[0], 6))
    pad[:, 3] = 1.0  # a0
    if identity:
        pad[:, 0] = 1.0  # b0: y = v
    return np.vstack([sos, pad]) if pad.size else sos


@kernel
def _fir_decimate(phases: np.ndarray, h: np.ndarray, first: int, n: int,
                  out: np.ndarray) -> None:
    """out[r] = sum_i h[i] x[first + r D + i] for a symmetric h of odd length N, where
    x[j] = phases[j % D, j // D] (the input split into its D phases, so that the inner
    loop reads contiguously), folded: h[i] (x[a + i] + x[a + N - 1 - i]) for i < L, then
    h[L] x[a + L]. Taps outside, outputs inside: each output sums in the same order
    wherever it falls, while the inner loop runs over independent outputs (row slices
    first, so that the loop's indices are plainly non-negative and it vectorises)."""
    step = phases.shape[0]
    last = h.size - 1
    half = last // 2
    for r in range(n):
        out[r] = 0.0
    for i in range(half):
        hi = h[i]
        a = first + i
        b = first + last - i
        lo = phases[a % step, a // step:a // step + n]
        up = phases[b % step, b // step:b // step + n]
        for r in range(n):
            out[r] += hi * (lo[r] + up[r])
    m = first + half
    mid = phases[m % step, m // step:m // step + n]
    hm = h[half]
    for r in range(n):
        out[r] += hm * mid[r]


class FirDecimator:
    """Centred FIR decimation by ``step`` of a stream indexed by a global sample number."""

    def __init__(self, taps: np.ndarray, step: int):
        self.h = np.ascontiguousarray(taps, dtype=np.float64)
        if self.h.size % 2 == 0 or not np.array_equal(self.h, self.h[::-1]):
            raise ValueError("a centred FIR needs symmetric taps of odd number")
        self.half = (self.h.size - 1) // 2
        self.step = int(step)
        self._buf = np.empty(0)
        self._buf0 = 0  # global index of _buf[0]
        self._next = 0  # the next output's index (output j sits at input j * step)
        self._started = False

    def push(self, first_index: int, x: np.ndarray) -> tuple[int, np.ndarray]:
        """Take the inputs x, whose first is global sample ``first_index`` (right after the
        previous push); return (index of the first output, outputs) of every output whose
        window is now complete."""
        if x.size == 0:
            return self._next, np.empty(0)
        if not self._started:
            self._started = True
            self._next = -(-first_index // self.step)  # the first output at or after
            self._buf0 = first_index - self.half
            x = np.concatenate([np.full(self.half, x[0]), x])  # the first value before
        buf = np.concatenate([self._buf, x]) if self._buf.size else x
        end = self._buf0 + buf.size  # one past the last input
        last = (end - 1 - self.half) // self.step  # the last output with a full window
        n = max(0, last - self._next + 1)
        out = np.empty(n)
        if n:
            width = -(-buf.size // self.step)
            phases = np.zeros((self.step, width))
            for p in range(self.step):
                part = buf[p::self.step]
                phases[p, :part.size] = part
            _fir_decimate(phases, self.h, self._next * self.step - self.half - self._buf0,
                          n, out)
        first = self._next
        self._next += n
        keep_from = self._next * self.step - self.half - self._buf0
        self._buf = buf[keep_from:].copy()
        self._buf0 += keep_from
        return first, out


def anti_alias_taps(step: int, passband: float = 0.4, stopband: float = 0.5,
                    attenuation_db: float = 96.0) -> np.ndarray:
    """A Kaiser-window low-pass for decimation by ``step``: flat to ``passband`` x the
    output rate, ``attenuation_db`` down from ``stopband`` x the output rate (the output
    Nyquist frequency) on. Odd length, unit gain at DC."""
    nyq_in = 0.5 * step  # the input Nyquist frequency, in units of the output rate
    width = (stopband - passband) / nyq_in
    numtaps, beta = signal.kaiserord(attenuation_db, width)
    numtaps += 1 - numtaps % 2
    cutoff = 0.5 * (passband + stopband) / nyq_in
    taps = signal.firwin(numtaps, cutoff, window=("kaiser", beta))
    taps = taps / taps.sum()
    return 0.5 * (taps + taps[::-1])  # symmetric to the last bit: the kernel folds it
