"""The figures' common style: a matplotlib Figure on the Agg canvas (never pyplot), axis labels
with units, and titles that name the operating point.

matplotlib is imported only when a figure is drawn, so the package works without it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.host.extras import install_command

MISSING_MATPLOTLIB = f"matplotlib is not installed: {install_command('plot')}"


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


UNITS_TEX = {"um": r"$\mu$m", "N*m": "N·m", "kg*mm^2": "kg·mm²", "m/s^2": "m/s²",
          "rad/s^2": "rad/s²", "-": "", "1": "", "": ""}


# ---- matplotlib, lazily ----------------------------------------------------------------
def new_figure(**kw: Any):
    """A new Agg-backed Figure; a clear ImportError if matplotlib is missing."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ModuleNotFoundError(MISSING_MATPLOTLIB, name="matplotlib") from exc
    return Figure(**kw)


def save_figure(fig, out_png: str | Path) -> Path:
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    return out


def main_and_lower(lower: bool):
    """A figure with a main axis and, when ``lower``, a shorter panel below sharing x."""
    fig = new_figure(figsize=(8, 6.5 if lower else 4.8), layout="constrained")
    if lower:
        ax, below = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
        return fig, ax, below
    return fig, fig.add_subplot(), None


def colour_cycle(n: int, name: str = "viridis"):
    from matplotlib import colormaps

    cmap = colormaps[name]
    return [cmap(x) for x in (np.linspace(0.0, 0.9, n) if n > 1 else [0.0])]


# ---- labels and operating points -------------------------------------------------------
def values_of(params: Any) -> dict[str, Any]:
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
    return UNITS_TEX.get(spec.unit, spec.unit) if spec is not None else ""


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
    v = values_of(params)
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
    v = values_of(params)
    try:
        f = float(v["operating.speed_rpm"]) * int(v["gear.teeth_pinion"]) / 60.0
    except (KeyError, TypeError, ValueError):
        return None
    return f if f > 0 else None


def title_of(what: str, title: str | None) -> str:
    return f"{what}\n{title}" if title else what
