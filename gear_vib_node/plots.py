"""Figures like the paper's (Mo et al. 2025, Machines 13:262) from the project's files.

Inputs: an npz of ``gear-vib simulate``, an MCAP recording (file, split set or rosbag2-style
directory) and a sweep results CSV with its companions (``<stem>_poincare.csv``,
``<stem>_spectra.npz``, written by ``gear_vib_node.batch.sweep``).

- time series, phase portrait, Poincaré map and amplitude spectrum of the DTE (Figs. 7-10);
- waterfall of the DTE spectrum against a swept value, 3-D and top view (Figs. 11, 19);
- bifurcation diagram with the largest Lyapunov exponent below it (Fig. 12);
- DTE extremes and RMS against the swept value.

``plot_file(path, what, out_dir)`` picks the figures for a file; the ``plot_*`` functions
draw one figure each from arrays. Lengths are drawn in micrometres, rates in mm/s, and
every title names the operating point (speed, torque, Ra, D) when the file records it.

matplotlib is imported only when a figure is drawn, so the package works without it. The
figures are drawn on ``matplotlib.figure.Figure`` objects (the Agg canvas), never through
pyplot: no display, no global backend state, safe in threads.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CSV_WHATS",
    "POINCARE_METHODS",
    "SERIES_WHATS",
    "Series",
    "Sweep",
    "load_series",
    "load_sweep",
    "mesh_frequency",
    "operating_point",
    "param_label",
    "plot_bifurcation",
    "plot_fft",
    "plot_file",
    "plot_phase",
    "plot_poincare",
    "plot_sweep",
    "plot_sweep_stats",
    "plot_time",
    "plot_waterfall",
    "poincare_indices",
    "poincare_points",
]

MISSING_MATPLOTLIB = "matplotlib is not installed: pip install -e '.[plot]'"

SERIES_WHATS = ("time", "phase", "poincare", "fft", "orders", "all")  # .npz and .mcap
CSV_WHATS = ("bifurcation", "waterfall", "dte_max", "all")  # sweep results .csv

UM = 1e6  # m -> um
MM_S = 1e3  # m/s -> mm/s
DPI = 150

DTE_LABEL = r"DTE $\delta_L$ ($\mu$m)"
RATE_LABEL = r"DTE rate $\dot\delta_L$ (mm/s)"

# friendly names of keys that are commonly swept; any other key is shown as itself
_KEY_NAMES = {
    "operating.speed_rpm": "input speed $n_1$",
    "operating.pinion_torque": "input torque $T_1$",
    "surface.ra_um": "roughness $R_a$",
    "surface.fractal_dimension": "fractal dimension $D$",
    "gear.backlash_um": r"backlash $b_0$",
    "mesh.damping_ratio": r"mesh damping ratio $\xi_m$",
    "supports.damping_ratio": r"support damping ratio $\xi_s$",
    "friction.viscosity_cp": r"oil viscosity $\eta$",
}
_UNITS = {"um": r"$\mu$m", "N*m": "N·m", "kg*mm^2": "kg·mm²", "m/s^2": "m/s²",
          "rad/s^2": "rad/s²", "-": "", "1": "", "": ""}


# ---- matplotlib, lazily ----------------------------------------------------------------
def _figure(**kw: Any):
    """A new Agg-backed Figure; a clear ImportError if matplotlib is missing."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError(MISSING_MATPLOTLIB) from exc
    return Figure(**kw)


def _save(fig, out_png: str | Path) -> Path:
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    return out


def _main_and_lower(lower: bool):
    """A figure with a main axis and, when ``lower``, a shorter panel below sharing x."""
    fig = _figure(figsize=(8, 6.5 if lower else 4.8), layout="constrained")
    if lower:
        ax, below = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
        return fig, ax, below
    return fig, fig.add_subplot(), None


def _colours(n: int, name: str = "viridis"):
    from matplotlib import colormaps

    cmap = colormaps[name]
    return [cmap(x) for x in (np.linspace(0.0, 0.9, n) if n > 1 else [0.0])]


# ---- labels and operating points -------------------------------------------------------
def _values(params: Any) -> dict[str, Any]:
    """Dotted key -> value from a Params, a mapping, a JSON string or None."""
    if params is None:
        return {}
    if hasattr(params, "values") and isinstance(params.values, Mapping):
        return dict(params.values)
    if isinstance(params, Mapping):
        return dict(params)
    if isinstance(params, (str, bytes)):
        try:
            out = json.loads(params)
        except json.JSONDecodeError:
            return {}
        return out if isinstance(out, dict) else {}
    return {}


def _unit(key: str) -> str:
    from gear_vib_node.config.keys import SCHEMA

    spec = SCHEMA.get(key)
    return _UNITS.get(spec.unit, spec.unit) if spec is not None else ""


def param_label(key: str | None) -> str:
    """Axis label of a parameter key, with its unit, e.g. ``input speed n1 (rpm)``."""
    if not key:
        return "swept value"
    unit = _unit(key)
    name = _KEY_NAMES.get(key, key)
    return f"{name} ({unit})" if unit else name


def operating_point(params: Any) -> str:
    """``n1 = 1000 rpm, T1 = 50 N·m, Ra = 0.1 um, D = 1.1`` from the parameters (what is
    known of it; empty when nothing is)."""
    v = _values(params)
    parts = []
    if "operating.speed_rpm" in v:
        parts.append(f"$n_1$ = {float(v['operating.speed_rpm']):g} rpm")
    if "operating.pinion_torque" in v:
        parts.append(f"$T_1$ = {float(v['operating.pinion_torque']):g} N·m")
    if v.get("model.fractal", True):
        if "surface.ra_um" in v:
            parts.append(rf"$R_a$ = {float(v['surface.ra_um']):g} $\mu$m")
        if "surface.fractal_dimension" in v:
            parts.append(f"$D$ = {float(v['surface.fractal_dimension']):g}")
    else:
        parts.append("no fractal backlash")
    if v.get("model.friction") is False:
        parts.append("no friction")
    if v.get("model.kind", "present") != "present":
        parts.append(f"{v['model.kind']} model")
    return ", ".join(parts)


def mesh_frequency(params: Any) -> float | None:
    """Nominal mesh frequency Z1 n1 / 60 (Hz), or None when the parameters lack it."""
    v = _values(params)
    try:
        f = float(v["operating.speed_rpm"]) * int(v["gear.teeth_pinion"]) / 60.0
    except (KeyError, TypeError, ValueError):
        return None
    return f if f > 0 else None


def _title(what: str, title: str | None) -> str:
    return f"{what}\n{title}" if title else what


# ---- single-run figures ----------------------------------------------------------------
def plot_time(t: np.ndarray, dte: np.ndarray, out_png: str | Path,
              title: str | None = None) -> Path:
    """Time series of the DTE (plotted in um) against time (s)."""
    t, dte = np.asarray(t, float), np.asarray(dte, float)
    fig = _figure(figsize=(8, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t, dte * UM, lw=0.6, color="C0")
    ax.set_xlabel("time $t$ (s)")
    ax.set_ylabel(DTE_LABEL)
    ax.set_title(_title("Dynamic transmission error (time history)", title), fontsize=10)
    ax.grid(alpha=0.3)
    if t.size:
        ax.set_xlim(t[0], t[-1])
    return _save(fig, out_png)


def plot_channels(t: np.ndarray, channels: Mapping[str, np.ndarray], out_png: str | Path,
                  title: str | None = None) -> Path:
    """Time series of several channels, one panel each (shared time axis), in their units
    (lengths in um)."""
    from gear_vib_node.contract.channels import CHANNELS

    t = np.asarray(t, float)
    n = len(channels)
    fig = _figure(figsize=(8, 1.2 + 1.8 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, x) in zip(axes, channels.items(), strict=True):
        unit = CHANNELS[name].unit if name in CHANNELS else ""
        scale, shown = (UM, r"$\mu$m") if unit == "m" else (1.0, _UNITS.get(unit, unit))
        ax.plot(t, np.asarray(x, float) * scale, lw=0.6, color="C0")
        ax.set_ylabel(f"{name}\n({shown})" if shown else name, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time $t$ (s)")
    if t.size:
        axes[-1].set_xlim(t[0], t[-1])
    axes[0].set_title(_title("Time history", title), fontsize=10)
    return _save(fig, out_png)


def plot_phase(dte: np.ndarray, dte_rate: np.ndarray, out_png: str | Path,
               title: str | None = None, points: np.ndarray | None = None) -> Path:
    """Phase portrait: DTE rate (mm/s) against DTE (um); ``points`` (n x 2: dte, rate, SI)
    are overlaid as the Poincaré section when given."""
    dte, rate = np.asarray(dte, float), np.asarray(dte_rate, float)
    fig = _figure(figsize=(6, 5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(dte * UM, rate * MM_S, lw=0.4, color="C0", label="trajectory")
    if points is not None and len(points):
        p = _points(points)
        ax.plot(p[:, 0] * UM, p[:, 1] * MM_S, "o", ms=3, color="C3",
                label="Poincaré points (mesh period)")
        fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    ax.set_xlabel(DTE_LABEL)
    ax.set_ylabel(RATE_LABEL)
    ax.set_title(_title("Phase portrait", title), fontsize=10)
    ax.grid(alpha=0.3)
    return _save(fig, out_png)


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
    fig = _figure(figsize=(6, 5), layout="constrained")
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
    ax.set_title(_title(f"Poincaré map ({len(p)} points, one per mesh period)", title),
                 fontsize=10)
    ax.grid(alpha=0.3)
    return _save(fig, out_png)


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
    scale, shown = (UM, r"$\mu$m") if unit == "m" else (1.0, _UNITS.get(unit, unit))
    amp = amp * scale
    nyquist = fs / 2.0
    if fmax is None:
        fmax = min(nyquist, 25.0 * f_mesh) if f_mesh else nyquist
    keep = freq <= fmax
    fig = _figure(figsize=(8, 4.5), layout="constrained")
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
    ax.set_title(_title(f"Amplitude spectrum of {quantity} ({x.size} samples, "
                        f"{fs / x.size:.2f} Hz resolution)", title), fontsize=10)
    ax.grid(alpha=0.3, which="both" if log else "major")
    return _save(fig, out_png)


# ---- sweep figures ----------------------------------------------------------------------
def plot_waterfall(values: np.ndarray, frequency: np.ndarray, amplitude: np.ndarray,
                   out_png: str | Path, title: str | None = None, param: str | None = None,
                   mesh_hz: float | np.ndarray | None = None, log: bool = False,
                   fmax: float | None = None) -> Path:
    """Spectrum of the DTE against the swept value: a 3-D waterfall (left) and its top view
    (right, colour = amplitude in um).

    ``values`` (n), ``frequency`` (m, Hz), ``amplitude`` (n x m, m). ``param`` is the swept
    key (for the axis label); ``mesh_hz`` (scalar or one per value) draws the mesh orders
    on the top view; ``log`` uses log10 amplitude (3-D) and a log colour scale (top).
    """
    from matplotlib.colors import LogNorm, Normalize

    values = np.asarray(values, float).ravel()
    frequency = np.asarray(frequency, float).ravel()
    amp = np.asarray(amplitude, float).reshape(values.size, frequency.size) * UM
    ok = np.isfinite(values)
    order = np.argsort(values[ok], kind="stable")
    values, amp = values[ok][order], amp[ok][order]
    if values.size == 0:
        raise ValueError("plot_waterfall: no spectra with a finite swept value")
    if fmax is not None:
        keep = frequency <= fmax
        frequency, amp = frequency[keep], amp[:, keep]
    amp = np.nan_to_num(amp, nan=0.0)
    top = float(amp.max()) if amp.size and amp.max() > 0 else 1.0
    floor = top * 1e-4
    fig = _figure(figsize=(14, 5.8), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    z = np.log10(np.maximum(amp, floor)) if log else amp
    for v, zz, c in zip(values, z, _colours(values.size), strict=True):
        ax3.plot(frequency, np.full_like(frequency, v), zz, lw=0.7, color=c)
    ax3.set_xlabel("frequency $f$ (Hz)")
    ax3.set_ylabel(param_label(param))
    ax3.set_zlabel(r"log$_{10}$ amplitude ($\mu$m)" if log else r"amplitude ($\mu$m)")
    ax3.view_init(elev=28, azim=-60)
    ax3.set_title("3-D spectrum", fontsize=10)
    ax = fig.add_subplot(1, 2, 2)
    norm = LogNorm(vmin=floor, vmax=top) if log else Normalize(vmin=0.0, vmax=top)
    mesh = ax.pcolormesh(frequency, values, np.maximum(amp, floor) if log else amp,
                         shading="nearest", norm=norm, cmap="viridis", rasterized=True)
    fig.colorbar(mesh, ax=ax, label=r"amplitude of DTE $\delta_L$ ($\mu$m)")
    if mesh_hz is not None:
        fm = np.broadcast_to(np.asarray(mesh_hz, float), values.shape)
        if np.isfinite(fm).any():
            fhi = frequency.max() if frequency.size else 0.0
            for k in range(1, 11):
                fk = k * fm
                if np.nanmin(fk) > fhi:
                    break
                ax.plot(fk, values, color="w", lw=0.6, ls="--", alpha=0.7)
                j = int(np.nanargmax(values))
                if fk[j] <= fhi:
                    ax.annotate(f"{k}$f_m$", xy=(fk[j], values[j]), xytext=(2, -10),
                                textcoords="offset points", color="w", fontsize=7)
    ax.set_xlim(frequency.min(), frequency.max())
    ax.set_xlabel("frequency $f$ (Hz)")
    ax.set_ylabel(param_label(param))
    ax.set_title("top view", fontsize=10)
    fig.suptitle(_title(f"Spectrum of DTE $\\delta_L$ against {param_label(param)}", title),
                 fontsize=11)
    return _save(fig, out_png)


def _columns(data: Any, names: Sequence[str], what: str) -> dict[str, np.ndarray]:
    """Float columns ``names`` (missing optional ones as NaN) from rows (dicts from
    csv.DictReader), a mapping of arrays, or a tuple of arrays in the order of ``names``."""
    if isinstance(data, Mapping):
        cols = {n: _floats(data[n]) for n in names if n in data}
    elif isinstance(data, tuple):
        cols = {n: _floats(a) for n, a in zip(names, data, strict=False)}
    else:
        rows = list(data)
        if not rows:
            cols = {n: np.empty(0) for n in names[:2]}
        else:
            cols = {n: _floats([r.get(n) for r in rows]) for n in names if n in rows[0]}
    for n in names[:2]:
        if n not in cols:
            raise ValueError(f"{what}: no {n!r} column/array")
    size = cols[names[0]].size
    for n in names:
        if n not in cols:
            cols[n] = np.full(size, np.nan)
        if cols[n].size != size:
            raise ValueError(f"{what}: {n!r} has {cols[n].size} entries, {names[0]!r} {size}")
    return cols


def _floats(seq: Any) -> np.ndarray:
    """Floats from numbers or CSV strings; empty strings and None become NaN."""
    if isinstance(seq, np.ndarray) and seq.dtype.kind in "fiub":
        return seq.astype(float).ravel()
    out = []
    for s in seq:
        try:
            out.append(float(s) if s not in (None, "") else math.nan)
        except (TypeError, ValueError):
            out.append(math.nan)
    return np.array(out, dtype=float)


def _groups(value2: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """(value2, mask) per distinct value2; one group (nan, all) for a 1-D sweep."""
    finite = np.isfinite(value2)
    if not finite.any():
        return [(math.nan, np.ones(value2.size, bool))]
    return [(float(v), value2 == v) for v in np.unique(value2[finite])]


def _group_legend(fig, ax, groups, param2: str | None) -> None:
    """A legend for few groups, a colour bar for many."""
    if len(groups) <= 1:
        return
    if len(groups) <= 8:
        fig.legend(loc="outside right upper", fontsize=7, title=param_label(param2),
                   title_fontsize=7, markerscale=3)
        return
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    lo, hi = groups[0][0], groups[-1][0]
    sm = ScalarMappable(norm=Normalize(lo, lo + (hi - lo) / 0.9), cmap=colormaps["viridis"])
    fig.colorbar(sm, ax=ax, label=param_label(param2))


def plot_bifurcation(points: Any, out_png: str | Path, lle: Any = None,
                     param: str | None = None, param2: str | None = None,
                     title: str | None = None) -> Path:
    """Bifurcation diagram: the Poincaré DTE (um) at each swept value, and the largest
    Lyapunov exponent (1/s) on a panel below when ``lle`` has any finite value (Fig. 12).

    ``points``: the rows of a ``<stem>_poincare.csv`` (dicts with ``value``, ``dte``,
    optionally ``value2``), a mapping of such arrays, or a tuple ``(value, dte[, value2])``.
    ``lle``: rows/mapping with ``value``, ``lle`` (optionally ``value2``), or a tuple
    ``(value, lle[, value2])``. A 2-D sweep is drawn one colour per ``value2``.
    """
    pts = _columns(points, ("value", "dte", "value2"), "Poincaré points")
    lyap = _columns(lle, ("value", "lle", "value2"), "LLE") if lle is not None else None
    has_lle = lyap is not None and bool(np.isfinite(lyap["lle"]).any())
    fig, ax, axl = _main_and_lower(has_lle)
    groups = _groups(pts["value2"])
    colours = ["k"] if len(groups) == 1 else _colours(len(groups))
    ms = 1.5 if pts["value"].size > 2000 else 2.5
    for (v2, mask), c in zip(groups, colours, strict=True):
        label = None if math.isnan(v2) else f"{v2:g}"
        ax.plot(pts["value"][mask], pts["dte"][mask] * UM, ".", ms=ms, color=c, label=label)
    ax.set_ylabel(r"Poincaré DTE $\delta_L$ ($\mu$m)")
    ax.grid(alpha=0.3)
    _group_legend(fig, ax, groups, param2)
    ax.set_title(_title(f"Bifurcation diagram against {param_label(param)}", title),
                 fontsize=10)
    last = ax
    if axl is not None:
        lgroups = _groups(lyap["value2"])
        lcol = ["C0"] if len(lgroups) == 1 else _colours(len(lgroups))
        for (_, mask), c in zip(lgroups, lcol, strict=True):
            v, y = lyap["value"][mask], lyap["lle"][mask]
            o = np.argsort(v)
            v, y = v[o], y[o]
            ok = np.isfinite(y)
            axl.plot(v[ok], y[ok], "-", lw=0.8, color=c)
            axl.plot(v[ok & (y <= 0)], y[ok & (y <= 0)], "o", ms=3, color=c)
            axl.plot(v[ok & (y > 0)], y[ok & (y > 0)], "o", ms=4, color="C3")
        axl.axhline(0.0, color="0.3", lw=0.7, ls="--")
        axl.set_ylabel(r"LLE $\lambda$ (1/s)")
        axl.grid(alpha=0.3)
        axl.text(0.01, 0.95, "red: LLE > 0 (chaotic)", transform=axl.transAxes, fontsize=7,
                 va="top", color="C3")
        last = axl
    last.set_xlabel(param_label(param))
    return _save(fig, out_png)


def plot_sweep_stats(rows: Any, out_png: str | Path, param: str | None = None,
                     param2: str | None = None, title: str | None = None) -> Path:
    """DTE max, min and RMS (um) against the swept value (one line per value2 in a 2-D
    sweep), with the period of the motion (mesh periods, 0 = aperiodic) below when known.

    ``rows``: the rows of a sweep results CSV (dicts) or a mapping of arrays.
    """
    names = ("value", "dte_max", "value2", "dte_min", "dte_rms", "dte_oloa_max", "period")
    cols = _columns(rows, names, "sweep results")
    o = np.lexsort((np.nan_to_num(cols["value2"]), cols["value"]))
    cols = {k: a[o] for k, a in cols.items()}
    has_period = bool(np.isfinite(cols["period"]).any())
    fig, ax, axp = _main_and_lower(has_period)
    groups = _groups(cols["value2"])
    v = cols["value"]
    if len(groups) == 1:
        ax.plot(v, cols["dte_max"] * UM, "-o", ms=3, color="C3", label="max")
        if np.isfinite(cols["dte_min"]).any():
            ax.plot(v, cols["dte_min"] * UM, "-o", ms=3, color="C0", label="min")
            ax.fill_between(v, cols["dte_min"] * UM, cols["dte_max"] * UM, color="0.85")
        ax.set_ylabel(DTE_LABEL)
        if np.isfinite(cols["dte_rms"]).any():
            ar = ax.twinx()
            ar.plot(v, cols["dte_rms"] * UM, "--s", ms=3, color="C2", label="RMS (right)")
            ar.set_ylabel(r"RMS of DTE fluctuation ($\mu$m)", color="C2")
            ar.tick_params(axis="y", colors="C2")
        fig.legend(loc="outside lower center", ncols=3, fontsize=8)
        colours = ["C0"]
    else:
        colours = _colours(len(groups))
        for (v2, mask), c in zip(groups, colours, strict=True):
            ax.plot(v[mask], cols["dte_max"][mask] * UM, "-o", ms=2.5, color=c,
                    label=f"{v2:g}")
        ax.set_ylabel(r"DTE max $\delta_{L,max}$ ($\mu$m)")
        _group_legend(fig, ax, groups, param2)
    ax.grid(alpha=0.3)
    ax.set_title(_title(f"DTE against {param_label(param)}", title), fontsize=10)
    last = ax
    if axp is not None:
        for (_, mask), c in zip(groups, colours, strict=True):
            axp.plot(v[mask], cols["period"][mask], "o", ms=3, color=c)
        axp.set_ylabel("period (mesh periods)\n0 = aperiodic", fontsize=9)
        axp.set_ylim(bottom=-0.5)
        axp.yaxis.get_major_locator().set_params(integer=True)
        axp.grid(alpha=0.3)
        last = axp
    last.set_xlabel(param_label(param))
    return _save(fig, out_png)


# ---- reading files ----------------------------------------------------------------------
@dataclass
class Series:
    """One run's uniform samples: the DTE and its rate, every other channel the file
    holds (``channels``), and the parameters it was made with."""

    source: Path
    t: np.ndarray
    dte: np.ndarray
    dte_rate: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, np.ndarray] = field(default_factory=dict)

    def window(self, start: float | None, end: float | None) -> Series:
        """The samples with start <= t <= end (s); ValueError if none are left."""
        if start is None and end is None:
            return self
        keep = np.ones(self.t.size, dtype=bool)
        if start is not None:
            keep &= self.t >= start
        if end is not None:
            keep &= self.t <= end
        if keep.sum() < 2:
            raise ValueError(f"{self.source}: fewer than 2 samples in t = [{start}, {end}] s "
                             f"(the file spans {self.t[0]:.6g} .. {self.t[-1]:.6g} s)")
        return Series(self.source, self.t[keep], self.dte[keep], self.dte_rate[keep],
                      self.params, {k: v[keep] for k, v in self.channels.items()})

    @property
    def mesh_period(self) -> float | None:
        """Nominal mesh period 60 / (n1 Z1) (s), or None when unknown."""
        f = mesh_frequency(self.params)
        return 1.0 / f if f else None


def load_series(path: str | Path) -> Series:
    """The DTE of an npz (``gear-vib simulate``) or an MCAP recording."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
        try:
            with np.load(path, allow_pickle=False) as d:
                arrays = {k: d[k] for k in d.files}
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: cannot read as npz ({exc})") from exc
        missing = [k for k in ("t", "dte_loa", "dte_loa_rate") if k not in arrays]
        if missing:
            hint = ("; for a sweep's spectra pass the sweep CSV" if "amplitude" in arrays
                    else "")
            raise ValueError(f"{path}: not a `gear-vib simulate` npz (no "
                             f"{', '.join(missing)} array){hint}")
        params = _values(str(arrays["params_json"])) if "params_json" in arrays else {}
        channels = {k: v for k, v in arrays.items() if v.ndim == 1 and v.size == arrays["t"]
                    .size and v.dtype.kind == "f"}
        return Series(path, arrays["t"], arrays["dte_loa"], arrays["dte_loa_rate"], params,
                      channels)
    from gear_vib_node.recording.reader import load

    rec = load(path)
    topics = sorted((name for name, cols in rec.topics.items() if "dte_loa" in cols),
                    key=lambda name: (not name.endswith("/dte"), name))
    if not topics:
        raise ValueError(f"{path}: the recording has no topic with a dte_loa channel "
                         f"(topics: {', '.join(rec.topics) or 'none'})")
    cols = rec.topics[topics[0]]
    if "dte_loa_rate" not in cols:
        raise ValueError(f"{path}: topic {topics[0]} has no dte_loa_rate channel")
    params = _values(rec.params) or _values(rec.meta.get("params_json"))
    channels = {}
    for topic_cols in rec.topics.values():
        if topic_cols["t"].size == cols["t"].size:
            channels.update(topic_cols)
    return Series(path, cols["t"], cols["dte_loa"], cols["dte_loa_rate"], params, channels)


TRANSIENT_TIME_CONSTANTS = 5.0  # e^-5: a free vibration has decayed to 0.7 %


def transient_warning(s: Series) -> str | None:
    """A warning when the file starts before the slowest mode of the linearised model has
    decayed (TRANSIENT_TIME_CONSTANTS time constants 1/(xi_s omega_min) after t = 0):
    its Poincaré map then mixes the transient from the static equilibrium in."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.errors import UserError
    from gear_vib_node.model.modes import natural_frequencies

    if not s.params:
        return None
    try:
        params = Params.from_json(json.dumps(s.params))
    except (UserError, TypeError, ValueError):
        return None
    f = natural_frequencies(params)
    f_min = float(f[f > 1e-3].min()) if (f > 1e-3).any() else 0.0
    xi = min(params["supports.damping_ratio"], params["mesh.damping_ratio"])
    if f_min <= 0 or xi <= 0:
        return None
    settle = TRANSIENT_TIME_CONSTANTS / (xi * 2 * math.pi * f_min)
    if s.t[0] >= settle:
        return None
    return (f"{s.source.name} starts at t = {s.t[0]:.4g} s, in the transient from the static "
            f"equilibrium (it decays over about {settle:.3g} s); its Poincaré map mixes the "
            f"transient in: simulate with --transient {settle:.2g} or plot with --start")


def poincare_indices(t: np.ndarray, period: float) -> np.ndarray:
    """Indices of the samples nearest each multiple of ``period`` (s) inside ``t``.

    The mesh-period section of uniformly sampled output: t = 0 is the start of the
    simulation, so the boundaries are k * period. The error is at most half a sample
    (0.4 % of a mesh period at the defaults). Speed fluctuation is ignored (nominal period).
    """
    t = np.asarray(t, float)
    if t.size < 2 or not period > 0:
        return np.empty(0, dtype=np.int64)
    half = 0.5 * float(np.median(np.diff(t)))
    k = np.arange(math.ceil((t[0] - half) / period), math.floor((t[-1] + half) / period) + 1)
    targets = k * period
    idx = np.searchsorted(t, targets).clip(1, t.size - 1)
    idx = np.where(targets - t[idx - 1] <= t[idx] - targets, idx - 1, idx)
    return np.unique(idx)


POINCARE_METHODS = ("nearest", "interp")


def poincare_points(t: np.ndarray, dte: np.ndarray, dte_rate: np.ndarray, period: float,
                    method: str = "nearest") -> np.ndarray:
    """The mesh-period Poincaré section, (n, 2) of (dte, dte_rate) in SI.

    ``nearest``: the sample nearest each boundary k * period (``poincare_indices``); its
    phase error of up to half a sample spreads a periodic orbit's single point along the
    trajectory. ``interp``: linear interpolation of both to the exact boundary times.
    """
    t = np.asarray(t, float)
    dte, rate = np.asarray(dte, float), np.asarray(dte_rate, float)
    if method == "nearest":
        idx = poincare_indices(t, period)
        return np.column_stack([dte[idx], rate[idx]])
    if method != "interp":
        raise ValueError(f"Poincaré method {method!r}; allowed: {', '.join(POINCARE_METHODS)}")
    if t.size < 2 or not period > 0:
        return np.empty((0, 2))
    tk = np.arange(math.ceil(t[0] / period), math.floor(t[-1] / period) + 1) * period
    return np.column_stack([np.interp(tk, t, dte), np.interp(tk, t, rate)])


@dataclass
class Sweep:
    """A sweep results CSV and whichever companions exist."""

    path: Path
    rows: list[dict[str, str]]
    param: str | None
    param2: str | None
    poincare: list[dict[str, str]] | None  # rows of <stem>_poincare.csv
    spectra: dict[str, np.ndarray] | None  # arrays of <stem>_spectra.npz
    poincare_path: Path = field(default=Path())
    spectra_path: Path = field(default=Path())


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return [{k.strip(): (v or "").strip() for k, v in r.items() if k is not None}
                for r in csv.DictReader(fh)]


def load_sweep(path: str | Path) -> Sweep:
    """A sweep results CSV with ``<stem>_poincare.csv`` and ``<stem>_spectra.npz`` when
    present (None when absent or unreadable, with a warning for the unreadable)."""
    path = Path(path)
    rows = _read_csv(path)
    if not rows or "value" not in rows[0]:
        hint = ""
        if path.stem.endswith(("_poincare", "_spectra")):
            base = path.stem.rsplit("_", 1)[0]
            hint = f"; pass the sweep results file {path.with_name(base + '.csv')}"
        raise ValueError(f"{path}: not a sweep results CSV (no rows with a 'value' "
                         f"column){hint}")
    stem = path.with_suffix("")
    p_path, s_path = Path(f"{stem}_poincare.csv"), Path(f"{stem}_spectra.npz")
    poincare = spectra = None
    if p_path.exists():
        poincare = _read_csv(p_path)
        if poincare and not {"value", "dte"} <= set(poincare[0]):
            warnings.warn(f"{p_path}: no 'value' and 'dte' columns; ignored", stacklevel=2)
            poincare = None
    if s_path.exists():
        try:
            with np.load(s_path, allow_pickle=False) as d:
                spectra = {k: d[k] for k in d.files}
        except (OSError, ValueError) as exc:
            warnings.warn(f"{s_path}: unreadable ({exc}); ignored", stacklevel=2)
        if spectra is not None and not {"value", "frequency", "amplitude"} <= set(spectra):
            warnings.warn(f"{s_path}: needs arrays value, frequency, amplitude; ignored",
                          stacklevel=2)
            spectra = None
    first = rows[0]
    return Sweep(path, rows, first.get("param") or None, first.get("param2") or None,
                 poincare, spectra, p_path, s_path)


def _sweep_title(sw: Sweep) -> str:
    kind = f"2-D sweep with {param_label(sw.param2)}" if sw.param2 else "sweep"
    return f"{sw.path.name}: {kind}, {len(sw.rows)} points"


def _mesh_hz_for(sw: Sweep, values: np.ndarray, value2: np.ndarray) -> np.ndarray | None:
    """The results' mesh_hz for each (value, value2), NaN where no row matches."""
    cols = _columns(sw.rows, ("value", "mesh_hz", "value2"), str(sw.path)) \
        if "mesh_hz" in sw.rows[0] else None
    if cols is None:
        return None
    out = np.full(values.size, np.nan)
    for i, (v, w) in enumerate(zip(values, value2, strict=True)):
        same2 = np.isnan(cols["value2"]) if np.isnan(w) else np.isclose(cols["value2"], w)
        j = np.flatnonzero(np.isclose(cols["value"], v) & same2)
        if j.size:
            out[i] = cols["mesh_hz"][j[0]]
    return out


def plot_sweep(path: str | Path, out_png: str | Path) -> Path:
    """The bifurcation diagram of a sweep results CSV (from ``<stem>_poincare.csv``), with
    the LLE below when the results have it. Raises FileNotFoundError without the
    companion file."""
    sw = load_sweep(path)
    if not sw.poincare:
        raise FileNotFoundError(f"{sw.poincare_path}: no Poincaré points (the companion of "
                                f"{sw.path}); cannot draw the bifurcation diagram")
    lle = sw.rows if "lle" in sw.rows[0] else None
    return plot_bifurcation(sw.poincare, out_png, lle=lle, param=sw.param, param2=sw.param2,
                            title=_sweep_title(sw))


# ---- dispatch ---------------------------------------------------------------------------
def _kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".npz", ".mcap") or path.is_dir():
        return "series"
    if suffix == ".csv":
        return "csv"
    raise ValueError(f"{path}: cannot plot a {suffix or '(no extension)'!r} file; allowed: "
                     ".npz (gear-vib simulate), .mcap (recording), .csv (sweep results)")


def plot_file(path: str | Path, what: str = "all", out_dir: str | Path | None = None,
              *, poincare: str = "interp", channels: Sequence[str] | None = None,
              start: float | None = None, end: float | None = None) -> list[Path]:
    """Draw ``what`` for the file at ``path`` into ``out_dir`` (default: beside the file)
    and return the PNG paths, named ``<stem>_<what>.png``.

    .npz / .mcap: time, phase, poincare, fft (or all: these four), orders (the order map
    of the first of ``channels`` against the pinion's speed: a run-up's). .csv (sweep
    results): bifurcation (needs ``<stem>_poincare.csv``), waterfall (needs
    ``<stem>_spectra.npz``; one figure per value2 of a 2-D sweep), dte_max (DTE extremes
    and RMS against the value), or all, which skips a figure whose companion file is
    missing, with a warning. A ``what`` that
    does not apply to the file type raises ValueError naming the allowed ones.

    ``poincare`` (.npz/.mcap): how the mesh-period section is taken from the uniform
    samples, ``nearest`` sample or ``interp``olated to the boundary (``poincare_points``).
    ``channels`` (.npz/.mcap): what the time and fft figures draw (default ``dte_loa``):
    the time figure stacks them, the fft draws one figure per channel; ``start``/``end``
    (s) limit every figure to that time window. A file that starts in the transient from
    the static equilibrium gets a warning before its Poincaré map.
    """
    path = Path(path)
    kind = _kind(path)
    allowed = SERIES_WHATS if kind == "series" else CSV_WHATS
    if what not in allowed:
        label = ".npz/.mcap" if kind == "series" else "sweep .csv"
        raise ValueError(f"--what {what}: not available for a {label} file ({path.name}); "
                         f"allowed: {', '.join(allowed)}")
    if kind == "series" and poincare not in POINCARE_METHODS:
        raise ValueError(f"poincare={poincare!r}; allowed: {', '.join(POINCARE_METHODS)}")
    if not path.exists() and kind == "csv":
        raise FileNotFoundError(f"{path}: no such file")
    out_dir = Path(out_dir) if out_dir is not None else path.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    name = path.stem if path.suffix else path.name
    if kind == "series":
        series = load_series(path).window(start, end)
        return _plot_series(series, what, out_dir, name, poincare,
                            tuple(channels) if channels else ("dte_loa",))
    return _plot_sweep_files(load_sweep(path), what, out_dir, name)


def _plot_series(s: Series, what: str, out_dir: Path, name: str, method: str,
                 channels: tuple[str, ...] = ("dte_loa",)) -> list[Path]:
    todo = ("time", "phase", "poincare", "fft") if what == "all" else (what,)
    if s.t.size < 2:
        raise ValueError(f"{s.source}: only {s.t.size} samples; nothing to plot")
    unknown = [c for c in channels if c not in s.channels]
    if unknown:
        raise ValueError(f"--channels {unknown[0]}: not in {s.source.name}; allowed: "
                         f"{', '.join(c for c in s.channels if c != 't')}")
    op = operating_point(s.params)
    title = f"{s.source.name}: {op}" if op else s.source.name
    period = s.mesh_period
    points = (poincare_points(s.t, s.dte, s.dte_rate, period, method) if period
              else np.empty((0, 2)))
    out: list[Path] = []
    for w in todo:
        png = out_dir / f"{name}_{w}.png"
        if w == "time" and channels == ("dte_loa",):
            out.append(plot_time(s.t, s.dte, png, title))
        elif w == "time":
            out.append(plot_channels(s.t, {c: s.channels[c] for c in channels}, png, title))
        elif w == "fft" and channels != ("dte_loa",):
            from gear_vib_node.contract.channels import CHANNELS

            for c in channels:
                out.append(plot_fft(s.t, s.channels[c], out_dir / f"{name}_fft_{c}.png",
                                    title, f_mesh=mesh_frequency(s.params), log=True,
                                    quantity=c, unit=CHANNELS[c].unit))
        elif w == "orders":
            out.append(plot_order_map(s, channels[0], png, title))
        elif w == "phase":
            out.append(plot_phase(s.dte, s.dte_rate, png, title, points=points))
        elif w == "fft":
            out.append(plot_fft(s.t, s.dte, png, title, f_mesh=mesh_frequency(s.params),
                                log=True))
        elif w == "poincare":
            if period is None:
                msg = (f"{s.source}: the parameters (operating.speed_rpm, gear.teeth_pinion) "
                       "are not recorded, so the mesh period is unknown; no Poincaré map")
                if what != "all":
                    raise ValueError(msg)
                warnings.warn(msg, stacklevel=3)
                continue
            hint = transient_warning(s)
            if hint:
                warnings.warn(hint, stacklevel=3)
            how = ("sample nearest each mesh period boundary" if method == "nearest"
                   else "interpolated to each mesh period boundary")
            span = (0.05 * float(np.ptp(s.dte)), 0.05 * float(np.ptp(s.dte_rate)))
            out.append(plot_poincare(points, png, f"{title}\n({how})", min_span=span))
    return out


def _plot_sweep_files(sw: Sweep, what: str, out_dir: Path, name: str) -> list[Path]:
    todo = ("bifurcation", "waterfall", "dte_max") if what == "all" else (what,)
    title = _sweep_title(sw)
    out: list[Path] = []

    def missing(file: Path, figure: str) -> None:
        msg = f"{file}: not found (companion of {sw.path.name}); no {figure}"
        if what != "all":
            raise FileNotFoundError(msg)
        warnings.warn(msg + " drawn", stacklevel=4)

    for w in todo:
        if w == "bifurcation":
            if not sw.poincare:
                missing(sw.poincare_path, "bifurcation diagram")
                continue
            lle = sw.rows if "lle" in sw.rows[0] else None
            out.append(plot_bifurcation(sw.poincare, out_dir / f"{name}_bifurcation.png",
                                        lle=lle, param=sw.param, param2=sw.param2,
                                        title=title))
        elif w == "waterfall":
            if sw.spectra is None:
                missing(sw.spectra_path, "waterfall")
                continue
            out.extend(_waterfalls(sw, out_dir, name, title))
        elif w == "dte_max":
            out.append(plot_sweep_stats(sw.rows, out_dir / f"{name}_dte_max.png",
                                        param=sw.param, param2=sw.param2, title=title))
    return out


def _waterfalls(sw: Sweep, out_dir: Path, name: str, title: str) -> list[Path]:
    sp = sw.spectra
    values = np.asarray(sp["value"], float).ravel()
    value2 = (np.asarray(sp["value2"], float).ravel() if "value2" in sp
              else np.full(values.size, np.nan))
    amplitude = np.asarray(sp["amplitude"], float).reshape(values.size, -1)
    mesh_hz = _mesh_hz_for(sw, values, value2)
    groups = _groups(value2)
    out = []
    for v2, mask in groups:
        if len(groups) == 1:
            png, t = out_dir / f"{name}_waterfall.png", title
        else:
            png = out_dir / f"{name}_waterfall_{v2:g}.png"
            t = f"{title}; {sw.param2} = {v2:g}"
        out.append(plot_waterfall(values[mask], sp["frequency"], amplitude[mask], png, t,
                                  param=sw.param,
                                  mesh_hz=None if mesh_hz is None else mesh_hz[mask]))
    return out


def plot_stiffness(report: Any, out_png: str | Path, title: str | None = None) -> Path:
    """Time-varying mesh stiffness (N/m, drawn in 1e8 N/m) against the mesh phase: both
    models in total and the potential-energy model's tooth pairs (dashed), as papers draw
    TVMS; with a tooth fault, ``plot_fault_stiffness``. ``report``:
    analysis.stiffness.StiffnessReport."""
    if report.healthy is not None:
        return plot_fault_stiffness(report, out_png, title)
    fig = _figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    x = report.phase
    scale = 1e-8
    ax.plot(x, report.contact_lines * scale, color="C0", lw=1.4,
            label="contact lines (ISO 6336-1 scaled)")
    ax.plot(x, report.potential_energy * scale, color="C3", lw=1.4,
            label="potential energy, total")
    for j in range(report.pairs.shape[1]):
        k = np.where(report.pairs[:, j] > 0, report.pairs[:, j], np.nan)
        ax.plot(x, k * scale, color="C3", lw=0.7, ls="--",
                label="potential energy, one pair" if j == 0 else None)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("mesh phase (mesh cycles from the entry of pinion tooth 0)")
    ax.set_ylabel(r"mesh stiffness ($10^8$ N/m)")
    ax.grid(alpha=0.3)
    f = report.figures
    ax.set_title(_title(f"Time-varying mesh stiffness (contact ratio {f['contact_ratio']:.3f}, "
                        f"overlap {f['overlap_ratio']:.3f})", title), fontsize=10)
    fig.legend(loc="outside lower center", ncols=3, fontsize=8)
    return _save(fig, out_png)


def plot_fault_stiffness(report: Any, out_png: str | Path, title: str | None = None) -> Path:
    """The potential-energy mesh stiffness (drawn in 1e8 N/m) over one revolution of the
    faulty gear, healthy and faulty, and below it the drop (% of healthy).
    ``report``: analysis.stiffness.StiffnessReport with ``healthy``."""
    f = report.figures["fault"]
    z = report.figures["teeth_" + report.over]
    angle = 360.0 * report.phase / z
    fig, ax, below = _main_and_lower(True)
    scale = 1e-8
    ax.plot(angle, report.healthy * scale, color="0.45", lw=1.0, label="healthy")
    ax.plot(angle, report.potential_energy * scale, color="C3", lw=1.0, label="faulty")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel(r"mesh stiffness ($10^8$ N/m)")
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize=8)
    drop = 100.0 * (report.healthy - report.potential_energy) / report.healthy
    below.plot(angle, drop, color="C3", lw=1.0)
    at = f["pinion_angle_deg"] if report.over == "pinion" else f["gear_angle_deg"]
    below.axvline(at, color="k", lw=0.6, ls=":")
    below.set_ylabel("drop (% of healthy)")
    below.set_xlabel(f"{report.over} angle (deg from the entry of its tooth 0)")
    below.set_xlim(angle[0], angle[-1])
    below.grid(alpha=0.3)
    load = f"secant at {f['nominal_mesh_force_n']:.0f} N, " if f.get("secant") else ""
    ax.set_title(_title(
        f"Mesh stiffness over one {report.over} revolution: {', '.join(f['faults'])}\n"
        f"({load}largest drop {100 * f['largest_drop_share']:.1f} % at "
        f"{at:.1f} deg)", title), fontsize=10)
    return _save(fig, out_png)


# ---- fault figures (docs/FAULTS.md) ----------------------------------------------------
def plot_fault_stiffness_grid(reports: Mapping[str, Any], out_png: str | Path,
                              title: str | None = None) -> Path:
    """One panel per fault: the mesh stiffness (1e8 N/m) over one pinion revolution,
    healthy (grey) and faulty. ``reports``: name -> StiffnessReport with ``healthy``."""
    n = len(reports)
    fig = _figure(figsize=(8, 1.7 * n + 0.8), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, r) in zip(axes, reports.items(), strict=True):
        angle = 360.0 * r.phase / r.figures["teeth_pinion"]
        ax.plot(angle, r.healthy * 1e-8, color="0.55", lw=0.8, label="healthy")
        ax.plot(angle, r.potential_energy * 1e-8, color="C3", lw=0.8, label="faulty")
        ax.set_ylim(bottom=0.0)
        ax.text(0.01, 0.06, name, transform=ax.transAxes, fontsize=8)
        ax.grid(alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize=8)
    axes[n // 2].set_ylabel(r"mesh stiffness ($10^8$ N/m)")
    axes[-1].set_xlabel("pinion angle (deg from the entry of its tooth 0)")
    axes[-1].set_xlim(0.0, 360.0)
    fig.suptitle(_title("Mesh stiffness over one pinion revolution, fault on tooth 0", title),
                 fontsize=10)
    return _save(fig, out_png)


def plot_order_comparison(spectra: Mapping[str, tuple[np.ndarray, np.ndarray]],
                          mesh_order: int, out_png: str | Path, y_label: str,
                          half_width: int = 8) -> Path:
    """Order spectra (``name -> (orders, amplitude)``) around the mesh order, log scale,
    the sidebands mesh_order +- k marked."""
    fig = _figure(figsize=(8, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for i, (name, (orders, amp)) in enumerate(spectra.items()):
        keep = np.abs(orders - mesh_order) <= half_width
        ax.semilogy(orders[keep], np.maximum(amp[keep], 1e-12), lw=1.0, color=f"C{i}",
                    label=name)
    for k in range(-3, 4):
        ax.axvline(mesh_order + k, color="k", lw=0.4, ls=":" if k else "-")
    ax.set_xlabel(f"pinion order (cycles per revolution; the mesh at {mesh_order})")
    ax.set_ylabel(f"amplitude of {y_label}")
    ax.grid(alpha=0.3, which="both")
    fig.legend(loc="outside lower center", ncols=len(spectra), fontsize=8)
    ax.set_title("Order spectrum around the mesh: sidebands z1 +- k of a cracked tooth",
                 fontsize=10)
    return _save(fig, out_png)


def plot_revolution_comparison(averages: Mapping[str, np.ndarray], mesh_order: int,
                               out_png: str | Path, y_label: str) -> Path:
    """Time-synchronous averages over one revolution (top) and their residuals without
    the mesh harmonics (below), against the pinion angle."""
    from gear_vib_node.dsp.indicators import residual

    fig, ax, below = _main_and_lower(True)
    for i, (name, tsa) in enumerate(averages.items()):
        deg = np.arange(tsa.size) * 360.0 / tsa.size
        ax.plot(deg, tsa, lw=0.6, color=f"C{i}", label=name)
        below.plot(deg, residual(tsa, mesh_order), lw=0.8, color=f"C{i}", label=name)
    ax.set_ylabel(f"synchronous average, {y_label}")
    below.set_ylabel(f"residual, {y_label}")
    below.set_xlabel("pinion angle (deg from the entry of its tooth 0)")
    below.set_xlim(0.0, 360.0)
    for a in (ax, below):
        a.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center",
               ncols=len(averages), fontsize=8)
    ax.set_title("One pinion revolution, resampled on its angle and averaged: the cracked "
                 "tooth's event", fontsize=10)
    return _save(fig, out_png)


def plot_severity_trend(rows: Sequence[Mapping[str, Any]], out_png: str | Path) -> Path:
    """Largest stiffness drop (%) and sideband RMS against crack depth (mm)."""
    q = [r["crack_mm"] for r in rows]
    fig = _figure(figsize=(7, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(q, [r["stiffness_drop_pct"] for r in rows], "o-", color="C3")
    ax.set_xlabel("crack depth q (mm, pinion tooth 0, 45 deg)")
    ax.set_ylabel("largest mesh stiffness drop (%)", color="C3")
    right = ax.twinx()
    right.plot(q, [r["sideband_rms"] for r in rows], "s--", color="C0")
    right.set_ylabel("sideband RMS z1 +- 1..3 of acc_y1 (m/s$^2$)", color="C0")
    ax.grid(alpha=0.3)
    ax.set_title("Severity trend of a root crack at 1000 rpm, 50 N*m", fontsize=10)
    return _save(fig, out_png)


def plot_order_map(s: Series, channel: str, out_png: str | Path, title: str | None = None,
                   revs: int = 8) -> Path:
    """The order map of ``channel``: order spectra of windows of ``revs`` pinion
    revolutions (resampled on its angle) against the pinion's speed, in dB re the
    largest; with the plain spectrum's frequency of order z1 marked."""
    from gear_vib_node.dsp.indicators import order_map

    for need in ("angle_pinion", "speed_pinion"):
        if need not in s.channels:
            raise ValueError(f"{s.source}: no {need} channel; an order map needs the "
                             "rotation topic (angle_pinion, speed_pinion)")
    rpm, orders, amp = order_map(s.channels[channel], s.channels["angle_pinion"],
                                 s.channels["speed_pinion"], revs)
    db = 20.0 * np.log10(np.maximum(amp, 1e-30) / amp.max())
    fig = _figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(orders, rpm, db, shading="nearest", vmin=-80.0, vmax=0.0,
                         cmap="magma")
    z1 = s.params.get("gear.teeth_pinion") if s.params else None
    if z1:
        ax.axvline(z1, color="w", lw=0.5, ls=":")
    ax.set_xlabel("pinion order (cycles per revolution)")
    ax.set_ylabel("pinion speed (rpm)")
    fig.colorbar(mesh, ax=ax, label=f"{channel} (dB re max)")
    ax.set_title(_title(f"Order map of {channel} ({revs} revolutions per spectrum)", title),
                 fontsize=10)
    return _save(fig, out_png)


def plot_indicator_trends(trends: Mapping[str, Any], indicators: Sequence[str],
                          out_png: str | Path, title: str) -> Path:
    """Indicators against crack depth: one panel per indicator, one line per operating
    point (``trends[point] = {"depth_mm": [...], "<indicator>": (means, stds)}``), the
    mean over the seeds with their standard deviation as error bars; log scale where
    every value is positive."""
    n = len(indicators)
    cols = 3
    rows = (n + cols - 1) // cols
    fig = _figure(figsize=(4.0 * cols, 3.0 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    colours = _colours(len(trends), "plasma")
    for ax, name in zip(axes, indicators, strict=False):
        positive = True
        for colour, (point, tr) in zip(colours, trends.items(), strict=True):
            mean, std = (np.asarray(v, float) for v in tr[name])
            positive &= bool(np.all(mean > 0))
            ax.errorbar(tr["depth_mm"], mean, yerr=std, marker="o", ms=3, capsize=2,
                        color=colour, label=point)
        if positive:
            ax.set_yscale("log")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("crack depth (mm)")
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 6),
               fontsize=8)
    fig.suptitle(title, fontsize=11)
    return _save(fig, out_png)


def plot_confusion(matrix: np.ndarray, classes: Sequence[str], out_png: str | Path,
                   title: str) -> Path:
    """A confusion matrix: rows the true class, columns the predicted, counts written."""
    fig = _figure(figsize=(1.2 * len(classes) + 2.5, 1.0 * len(classes) + 1.8),
                  layout="constrained")
    ax = fig.add_subplot()
    m = np.asarray(matrix)
    ax.imshow(m, cmap="Blues")
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, str(m[i, j]), ha="center", va="center",
                    color="white" if m[i, j] > m.max() / 2 else "black")
    ax.set_xticks(range(len(classes)), classes)
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title, fontsize=10)
    return _save(fig, out_png)
