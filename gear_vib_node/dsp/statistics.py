"""The summary topic's statistics of one chunk, compiled (viewing.py publishes them).

It runs in the publishing thread once per chunk, beside the compute thread and the
recorder's compression, so every fraction of a millisecond is taken from the stream's
rate: one compiled kernel reads the chunk's row-major table twice, without copies. The
central moments are taken about the mean (a raw-moment formula would lose a channel
whose mean dwarfs its fluctuation, as the centre distance's does).
"""

from __future__ import annotations

import numpy as np

from gear_vib_node.jit import kernel

N_STATISTICS = 5  # viewing.STATISTICS: rms, peak, peak_to_peak, crest_factor, kurtosis


@kernel(allocates=True)
def _statistics(x, cols, out):
    """Fill ``out`` (N_STATISTICS, len(cols)) from the columns ``cols`` of ``x``."""
    n, c = x.shape[0], cols.size
    for j in range(c):
        for k in range(N_STATISTICS):
            out[k, j] = np.nan
    if n == 0:
        return
    mean = np.zeros(c)
    sq = np.zeros(c)
    lo = np.full(c, np.inf)
    hi = np.full(c, -np.inf)
    for i in range(n):
        for j in range(c):
            v = x[i, cols[j]]
            mean[j] += v
            sq[j] += v * v
            lo[j] = min(lo[j], v)
            hi[j] = max(hi[j], v)
    m2 = np.zeros(c)
    m4 = np.zeros(c)
    for j in range(c):
        mean[j] /= n
    for i in range(n):
        for j in range(c):
            d = x[i, cols[j]] - mean[j]
            d2 = d * d
            m2[j] += d2
            m4[j] += d2 * d2
    for j in range(c):
        rms = np.sqrt(sq[j] / n)
        peak = max(abs(lo[j]), abs(hi[j]))
        out[0, j] = rms
        out[1, j] = peak
        out[2, j] = hi[j] - lo[j]
        if rms > 0.0:
            out[3, j] = peak / rms
        var = m2[j] / n
        if var > 0.0 and hi[j] > lo[j]:  # a constant: the mean's rounding is no spread
            out[4, j] = (m4[j] / n) / (var * var)



def summary_rows(x: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
    """(N_STATISTICS, channels) statistics of the columns ``cols`` of ``x`` (samples,
    columns; all of them by default): RMS sqrt(mean x^2), peak max |x|, peak-to-peak,
    crest factor peak / RMS, kurtosis mean(d^4) / mean(d^2)^2 of d = x - mean. NaN where
    undefined (no samples; zero RMS; a constant column's kurtosis)."""
    x = np.ascontiguousarray(x, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"need a (samples, channels) table; got shape {x.shape}")
    cols = np.arange(x.shape[1]) if cols is None else np.asarray(cols, dtype=np.intp)
    out = np.empty((N_STATISTICS, cols.size))
    _statistics(x, cols, out)
    return out
