"""Figures of the mesh stiffness: one report of ``gear-vib stiffness`` and the faults'
stiffness against the healthy pair's (docs/FAULTS.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.style import main_and_lower, new_figure, save_figure, title_of


def plot_stiffness(report: Any, out_png: str | Path, title: str | None = None) -> Path:
    """Time-varying mesh stiffness (N/m, drawn in 1e8 N/m) against the mesh phase: both
    models in total and the potential-energy model's tooth pairs (dashed), as papers draw
    TVMS; with a tooth fault, ``plot_fault_stiffness``. ``report``:
    analysis.stiffness.StiffnessReport."""
    if report.healthy is not None:
        return plot_fault_stiffness(report, out_png, title)
    fig = new_figure(figsize=(8, 4.5), layout="constrained")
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
    ax.set_title(title_of(f"Time-varying mesh stiffness (contact ratio {f['contact_ratio']:.3f}, "
                        f"overlap {f['overlap_ratio']:.3f})", title), fontsize=10)
    fig.legend(loc="outside lower center", ncols=3, fontsize=8)
    return save_figure(fig, out_png)


def plot_fault_stiffness(report: Any, out_png: str | Path, title: str | None = None) -> Path:
    """The potential-energy mesh stiffness (drawn in 1e8 N/m) over one revolution of the
    faulty gear, healthy and faulty, and below it the drop (% of healthy).
    ``report``: analysis.stiffness.StiffnessReport with ``healthy``."""
    f = report.figures["fault"]
    z = report.figures["teeth_" + report.over]
    angle = 360.0 * report.phase / z
    fig, ax, below = main_and_lower(True)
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
    ax.set_title(title_of(
        f"Mesh stiffness over one {report.over} revolution: {', '.join(f['faults'])}\n"
        f"({load}largest drop {100 * f['largest_drop_share']:.1f} % at "
        f"{at:.1f} deg)", title), fontsize=10)
    return save_figure(fig, out_png)


# ---- fault figures (docs/FAULTS.md) ----------------------------------------------------
def plot_fault_stiffness_grid(reports: Mapping[str, Any], out_png: str | Path,
                              title: str | None = None) -> Path:
    """One panel per fault: the mesh stiffness (1e8 N/m) over one pinion revolution,
    healthy (grey) and faulty. ``reports``: name -> StiffnessReport with ``healthy``."""
    n = len(reports)
    fig = new_figure(figsize=(8, 1.7 * n + 0.8), layout="constrained")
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
    fig.suptitle(title_of("Mesh stiffness over one pinion revolution, fault on tooth 0", title),
                 fontsize=10)
    return save_figure(fig, out_png)
