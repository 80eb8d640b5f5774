"""The squared-envelope spectrum of a signal with a bearing's fault frequencies marked,
as Randall & Antoni (2011, "Rolling element bearing diagnostics: a tutorial", MSSP 25)
draw it: the band the kurtogram chose, the lines at BPFO, BPFI with its +-1x sidebands
and 2 BSF with its +-FTF sidebands, and their harmonics."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gear_vib_node.dsp.envelope import HARMONICS, best_band, squared_envelope_spectrum
from gear_vib_node.plots.style import UNITS_TEX, new_figure, save_figure, title_of

MARKS = (("BPFO", "bpfo", 1.0, "C1"), ("BPFI", "bpfi", 1.0, "C2"),
         ("2 BSF", "bsf", 2.0, "C3"))  # label, order key, multiple, colour


def plot_envelope(x: np.ndarray, fs: float, shaft_hz: float, orders: dict[str, float],
                  out_png: str | Path, title: str | None = None, quantity: str = "x",
                  unit: str = "", max_hz: float | None = None) -> Path:
    """Draw the squared-envelope spectrum of ``x`` (sampled at ``fs`` Hz) up to 4 x BPFI,
    the bearing's lines (``orders`` per revolution of a shaft at ``shaft_hz`` Hz)
    marked: solid at the line and its harmonics, dotted at the sidebands."""
    from gear_vib_node.dsp.envelope import MIN_BAND_HZ

    band = best_band(x, fs, min_hz=min(MIN_BAND_HZ, 0.25 * fs), max_hz=max_hz)
    freq, amp = squared_envelope_spectrum(x, fs, band)
    fmax = 4.0 * orders["bpfi"] * shaft_hz
    keep = (freq > 0.0) & (freq <= fmax)
    fig = new_figure(figsize=(9, 4.8), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(freq[keep], amp[keep], lw=0.7, color="C0")
    for label, key, mult, colour in MARKS:
        f0 = mult * orders[key] * shaft_hz
        side = {"bpfi": shaft_hz, "bsf": orders["ftf"] * shaft_hz}.get(key)
        for h in HARMONICS:
            ax.axvline(h * f0, color=colour, lw=0.8, alpha=0.7,
                       label=f"{label} {f0:.2f} Hz" if h == 1 else None)
            if side is not None:
                for s in (-side, side):
                    ax.axvline(h * f0 + s, color=colour, lw=0.6, ls=":", alpha=0.7)
    shown = UNITS_TEX.get(unit, unit)
    ax.set_xlim(0.0, fmax)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("frequency $f$ (Hz)")
    ax.set_ylabel(f"squared envelope of {quantity} (({shown})$^2$)" if shown
                  else f"squared envelope of {quantity}")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title_of(
        f"Squared-envelope spectrum of {quantity}, band {band.lo_hz:.0f}-{band.hi_hz:.0f} Hz "
        f"(spectral kurtosis {band.kurtosis:.2f})\nshaft {shaft_hz:.2f} Hz; harmonics "
        "solid, sidebands dotted", title), fontsize=9)
    ax.grid(alpha=0.3)
    return save_figure(fig, out_png)
