"""Figures of a sweep's results CSV and its companions (``<stem>_poincare.csv``,
``<stem>_spectra.npz``, written by ``batch.sweep``): the waterfall of the DTE spectrum
against a swept value (Figs. 11, 19), the bifurcation diagram with the largest Lyapunov
exponent below it (Fig. 12) and the DTE extremes and RMS against the swept value.
"""

from __future__ import annotations

import csv
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.style import (
    DTE_LABEL,
    UM,
    colour_cycle,
    main_and_lower,
    new_figure,
    param_label,
    save_figure,
    title_of,
)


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
    fig = new_figure(figsize=(14, 5.8), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    z = np.log10(np.maximum(amp, floor)) if log else amp
    for v, zz, c in zip(values, z, colour_cycle(values.size), strict=True):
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
    fig.suptitle(title_of(f"Spectrum of DTE $\\delta_L$ against {param_label(param)}", title),
                 fontsize=11)
    return save_figure(fig, out_png)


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
    fig, ax, axl = main_and_lower(has_lle)
    groups = _groups(pts["value2"])
    colours = ["k"] if len(groups) == 1 else colour_cycle(len(groups))
    ms = 1.5 if pts["value"].size > 2000 else 2.5
    for (v2, mask), c in zip(groups, colours, strict=True):
        label = None if math.isnan(v2) else f"{v2:g}"
        ax.plot(pts["value"][mask], pts["dte"][mask] * UM, ".", ms=ms, color=c, label=label)
    ax.set_ylabel(r"Poincaré DTE $\delta_L$ ($\mu$m)")
    ax.grid(alpha=0.3)
    _group_legend(fig, ax, groups, param2)
    ax.set_title(title_of(f"Bifurcation diagram against {param_label(param)}", title),
                 fontsize=10)
    last = ax
    if axl is not None:
        lgroups = _groups(lyap["value2"])
        lcol = ["C0"] if len(lgroups) == 1 else colour_cycle(len(lgroups))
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
    return save_figure(fig, out_png)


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
    fig, ax, axp = main_and_lower(has_period)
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
        colours = colour_cycle(len(groups))
        for (v2, mask), c in zip(groups, colours, strict=True):
            ax.plot(v[mask], cols["dte_max"][mask] * UM, "-o", ms=2.5, color=c,
                    label=f"{v2:g}")
        ax.set_ylabel(r"DTE max $\delta_{L,max}$ ($\mu$m)")
        _group_legend(fig, ax, groups, param2)
    ax.grid(alpha=0.3)
    ax.set_title(title_of(f"DTE against {param_label(param)}", title), fontsize=10)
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
    return save_figure(fig, out_png)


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
    """The rows of a CSV whose every row has every column of its header."""
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            raw = list(reader)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a CSV file ({exc})") from exc
    width = len(reader.fieldnames or ())
    for line, r in enumerate(raw, 2):
        have = sum(v is not None for k, v in r.items() if k is not None)
        if have != width or None in r:
            raise ValueError(f"{path}: line {line} has {have + len(r.get(None) or ())} of "
                             f"the header's {width} columns; allowed rows of the header's "
                             "width (a sweep results file as gear-vib sweep writes it)")
    return [{k.strip(): (v or "").strip() for k, v in r.items() if k is not None}
            for r in raw]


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
