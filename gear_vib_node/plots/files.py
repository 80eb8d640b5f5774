"""Figures for a file: ``plot_file(path, what, out_dir)`` picks them for an npz of
``gear-vib simulate``, an MCAP recording (file, split set or rosbag2-style directory) or a
sweep results CSV. Every title names the operating point (speed, torque, Ra, D) when the
file records it.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.series import plot_channels, plot_fft, plot_phase, plot_poincare, plot_time
from gear_vib_node.plots.style import (
    mesh_frequency,
    new_figure,
    operating_point,
    save_figure,
    title_of,
    values_of,
)
from gear_vib_node.plots.sweeps import _plot_sweep_files, load_sweep
from gear_vib_node.recording.npz import read_npz, same_length

SERIES_WHATS = ("time", "phase", "poincare", "fft", "orders", "envelope", "all")  # .npz and .mcap


CSV_WHATS = ("bifurcation", "waterfall", "dte_max", "all")  # sweep results .csv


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
        arrays = read_npz(path)
        missing = [k for k in ("t", "dte_loa", "dte_loa_rate") if k not in arrays]
        if missing:
            hint = ("; for a sweep's spectra pass the sweep CSV" if "amplitude" in arrays
                    else "")
            raise ValueError(f"{path}: not a `gear-vib simulate` npz (no "
                             f"{', '.join(missing)} array){hint}")
        same_length(arrays, ["t", "dte_loa", "dte_loa_rate"], path)
        params = values_of(str(arrays["params_json"])) if "params_json" in arrays else {}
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
    params = values_of(rec.params) or values_of(rec.meta.get("params_json"))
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
    of the first of ``channels`` against the pinion's speed: a run-up's), envelope (the
    squared-envelope spectrum of each of ``channels``, default acc_y1, with its body's
    bearing's fault frequencies marked). .csv (sweep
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
    name = path.stem if path.suffix else path.name
    # the input is read before the folder is made: a broken input leaves nothing behind
    if kind == "series":
        series = load_series(path).window(start, end)
        out_dir.mkdir(parents=True, exist_ok=True)
        return _plot_series(series, what, out_dir, name, poincare,
                            tuple(channels) if channels else ("dte_loa",))
    sweep = load_sweep(path)
    out_dir.mkdir(parents=True, exist_ok=True)
    return _plot_sweep_files(sweep, what, out_dir, name)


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
        elif w == "envelope":
            out += _plot_envelopes(s, channels, out_dir, name, title)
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


ENVELOPE_DEFAULT = ("acc_y1",)  # the pinion's bearing, as the diagnostics take it
BODY_OF_CHANNEL = {"1": "pinion", "2": "gear"}  # acc_y1: the pinion's


def _plot_envelopes(s: Series, channels: tuple[str, ...], out_dir: Path, name: str,
                    title: str) -> list[Path]:
    """One squared-envelope spectrum per channel (default acc_y1), the lines of the
    bearing of the channel's body (acc_*1 the pinion's, acc_*2 the gear's)."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.contract.channels import CHANNELS
    from gear_vib_node.dsp.envelope import shaft_hz
    from gear_vib_node.model.bearing_table import bearing_of
    from gear_vib_node.plots.envelope import plot_envelope

    if channels == ("dte_loa",):
        channels = ENVELOPE_DEFAULT
    params = Params.resolve(overrides=s.params) if s.params else Params.resolve()
    fs = 1.0 / float(np.median(np.diff(s.t)))
    out = []
    for c in channels:
        body = BODY_OF_CHANNEL.get(c[-1], "pinion")
        angle = s.channels.get(f"angle_{body}")
        if angle is None:
            raise ValueError(f"{s.source}: no angle_{body} channel: the shaft's speed is "
                             "unknown; allowed a file with the rotation channels")
        out.append(plot_envelope(s.channels[c], fs, shaft_hz(s.t, angle),
                                 bearing_of(params, body).frequencies(),
                                 out_dir / f"{name}_envelope_{c}.png", title, c,
                                 CHANNELS[c].unit if c in CHANNELS else ""))
    return out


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
    fig = new_figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(orders, rpm, db, shading="nearest", vmin=-80.0, vmax=0.0,
                         cmap="magma")
    z1 = s.params.get("gear.teeth_pinion") if s.params else None
    if z1:
        ax.axvline(z1, color="w", lw=0.5, ls=":")
    ax.set_xlabel("pinion order (cycles per revolution)")
    ax.set_ylabel("pinion speed (rpm)")
    fig.colorbar(mesh, ax=ax, label=f"{channel} (dB re max)")
    ax.set_title(title_of(f"Order map of {channel} ({revs} revolutions per spectrum)", title),
                 fontsize=10)
    return save_figure(fig, out_png)
