"""Figures of one run's arrays, like the paper's (Mo et al. 2025, Machines 13:262, Figs. 7-10):
time series, channels, phase portrait, Poincaré map and amplitude spectrum of the DTE.
Lengths are drawn in micrometres, rates in mm/s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.style import (
    DTE_LABEL,
    MM_S,
    RATE_LABEL,
    UM,
    UNITS_TEX,
    new_figure,
    save_figure,
    title_of,
)


# ---- single-run figures ----------------------------------------------------------------
def plot_time(t: np.ndarray, dte: np.ndarray, out_png: str | Path,
              title: str | None = None) -> Path:
    """Time series of the DTE (plotted in um) against time (s)."""
    t, dte = np.asarray(t, float), np.asarray(dte, float)
    fig = new_figure(figsize=(8, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t, dte * UM, lw=0.6, color="C0")
    ax.set_xlabel("time $t$ (s)")
    ax.set_ylabel(DTE_LABEL)
    ax.set_title(title_of("Dynamic transmission error (time history)", title), fontsize=10)
    ax.grid(alpha=0.3)
    if t.size:
        ax.set_xlim(t[0], t[-1])
    return save_figure(fig, out_png)


def plot_channels(t: np.ndarray, channels: Mapping[str, np.ndarray], out_png: str | Path,
                  title: str | None = None) -> Path:
    """Time series of several channels, one panel each (shared time axis), in their units
    (lengths in um)."""
    from gear_vib_node.contract.channels import CHANNELS

    t = np.asarray(t, float)
    n = len(channels)
    fig = new_figure(figsize=(8, 1.2 + 1.8 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, x) in zip(axes, channels.items(), strict=True):
        unit = CHANNELS[name].unit if name in CHANNELS else ""
        scale, shown = (UM, r"$\mu$m") if unit == "m" else (1.0, UNITS_TEX.get(unit, unit))
        ax.plot(t, np.asarray(x, float) * scale, lw=0.6, color="C0")
        ax.set_ylabel(f"{name}\n({shown})" if shown else name, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time $t$ (s)")
    if t.size:
        axes[-1].set_xlim(t[0], t[-1])
    axes[0].set_title(title_of("Time history", title), fontsize=10)
    return save_figure(fig, out_png)


def plot_phase(dte: np.ndarray, dte_rate: np.ndarray, out_png: str | Path,
               title: str | None = None, points: np.ndarray | None = None) -> Path:
    """Phase portrait: DTE rate (mm/s) against DTE (um); ``points`` (n x 2: dte, rate, SI)
    are overlaid as the Poincaré section when given."""
    dte, rate = np.asarray(dte, float), np.asarray(dte_rate, float)
    fig = new_figure(figsize=(6, 5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(dte * UM, rate * MM_S, lw=0.4, color="C0", label="trajectory")
    if points is not None and len(points):
        p = _points(points)
        ax.plot(p[:, 0] * UM, p[:, 1] * MM_S, "o", ms=3, color="C3",
                label="Poincaré points (mesh period)")
        fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    ax.set_xlabel(DTE_LABEL)
    ax.set_ylabel(RATE_LABEL)
    ax.set_title(title_of("Phase portrait", title), fontsize=10)
    ax.grid(alpha=0.3)
    return save_figure(fig, out_png)


def _points(points: Any) -> np.ndarray:
    """(n, 2) array of (dte, rate) from an (n, 2) array or a (dte, rate) pair."""
    if isinstance(points, tuple) and len(points) == 2:
        return np.column_stack([np.asarray(points[0], float), np.asarray(points[1], float)])
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"Poincaré points: expected an (n, 2) array of (dte, dte_rate), "
                         f"got shape {p.shape}")
    return p


def plot_poincare(points: Any, out_png: str | Path, title: str | None = None,
                  min_span: tuple[float, float] | None = None) -> Path:
    """Poincaré map: DTE rate (mm/s) against DTE (um) of the section points (n x 2 array of
    (dte, dte_rate) in SI, or a pair of arrays).

    ``min_span`` (dte in m, rate in m/s): the smallest axis spans, so that the nearly
    coincident points of a periodic orbit are drawn as the cluster they are instead of
    being zoomed into their numerical scatter (``plot_file`` passes 5 % of the phase
    portrait's extent). The spread of the points is written in a corner.
    """
    p = _points(points)
    fig = new_figure(figsize=(6, 5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(p[:, 0] * UM, p[:, 1] * MM_S, ".", ms=4, color="k")
    ax.ticklabel_format(useOffset=False)
    if len(p):
        spread = np.ptp(p, axis=0)
        ax.text(0.02, 0.02, rf"spread: {spread[0] * UM:.3g} $\mu$m, {spread[1] * MM_S:.3g} mm/s",
                transform=ax.transAxes, fontsize=8, color="0.3")
        if min_span is not None:
            for lim, centre, span, scale in ((ax.set_xlim, p[:, 0], min_span[0], UM),
                                             (ax.set_ylim, p[:, 1], min_span[1], MM_S)):
                mid = 0.5 * (centre.min() + centre.max())
                half = 0.5 * max(float(np.ptp(centre)) * 1.1, span)
                if half > 0:
                    lim((mid - half) * scale, (mid + half) * scale)
    ax.set_xlabel(DTE_LABEL)
    ax.set_ylabel(RATE_LABEL)
    ax.set_title(title_of(f"Poincaré map ({len(p)} points, one per mesh period)", title),
                 fontsize=10)
    ax.grid(alpha=0.3)
    return save_figure(fig, out_png)


def plot_fft(t: np.ndarray, x: np.ndarray, out_png: str | Path, title: str | None = None,
             f_mesh: float | None = None, log: bool = False, fmax: float | None = None,
             quantity: str = r"DTE $\delta_L$", unit: str = "m") -> Path:
    """Single-sided amplitude spectrum of ``x`` sampled at times ``t`` (uniform).

    Hann window, mean removed, scaled so that a sinusoid of amplitude A shows a peak A
    (``spectra.amplitude_spectrum``). Lengths (``unit="m"``) are drawn in um. With
    ``f_mesh`` (Hz) a top axis counts mesh orders f / f_mesh and dotted lines mark them;
    ``log`` draws the amplitude on a log axis; ``fmax`` (Hz) limits the frequency axis
    (default: 25 mesh orders when f_mesh is given, else Nyquist).
    """
    from gear_vib_node.dsp.spectra import amplitude_spectrum

    t, x = np.asarray(t, float), np.asarray(x, float)
    if t.size < 4 or t.size != x.size:
        raise ValueError(f"plot_fft: need >= 4 samples of t and x of equal length, got "
                         f"{t.size} and {x.size}")
    fs = 1.0 / float(np.median(np.diff(t)))
    freq, amp = amplitude_spectrum(x[:, None], fs)
    amp = amp[:, 0]
    scale, shown = (UM, r"$\mu$m") if unit == "m" else (1.0, UNITS_TEX.get(unit, unit))
    amp = amp * scale
    nyquist = fs / 2.0
    if fmax is None:
        fmax = min(nyquist, 25.0 * f_mesh) if f_mesh else nyquist
    keep = freq <= fmax
    fig = new_figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(freq[keep], amp[keep], lw=0.7, color="C0")
    ax.set_xlim(0.0, fmax)
    if log:
        top = amp[keep][1:].max() if keep.sum() > 1 else 1.0
        ax.set_yscale("log")
        ax.set_ylim(max(top, 1e-300) * 1e-6, max(top, 1e-300) * 3.0)
    else:
        ax.set_ylim(bottom=0.0)
    k = 1 + int(np.argmax(amp[keep][1:])) if keep.sum() > 1 else 0
    peak = f"peak {freq[k]:.1f} Hz"
    if f_mesh:
        peak += f" = {freq[k] / f_mesh:.2f} $f_m$"
        fm = float(f_mesh)
        sec = ax.secondary_xaxis("top", functions=(lambda f: f / fm, lambda m: m * fm))
        sec.set_xlabel(f"mesh order $f/f_m$ ($f_m$ = {fm:.1f} Hz)")
        step = max(1, int(math.ceil(fmax / fm / 25.0)))
        for order in range(step, int(fmax / fm) + 1, step):
            ax.axvline(order * fm, color="0.6", lw=0.5, ls=":", zorder=0)
    ax.annotate(peak, xy=(freq[k], amp[k]), xytext=(8, -4), textcoords="offset points",
                fontsize=8, va="top")
    ax.set_xlabel("frequency $f$ (Hz)")
    ax.set_ylabel(f"amplitude of {quantity} ({shown})" if shown else f"amplitude of {quantity}")
    ax.set_title(title_of(f"Amplitude spectrum of {quantity} ({x.size} samples, "
                        f"{fs / x.size:.2f} Hz resolution)", title), fontsize=10)
    ax.grid(alpha=0.3, which="both" if log else "major")
    return save_figure(fig, out_png)
