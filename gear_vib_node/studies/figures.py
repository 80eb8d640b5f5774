"""The figures of the fault studies that only those studies draw (docs/FAULTS.md,
docs/DIAGNOSTICS.md): a crack's severity trend, the indicators against crack depth, and
how far each indicator sets each class apart from the healthy one."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.style import (
    colour_cycle,
    new_figure,
    save_figure,
)


def plot_severity_trend(rows: Sequence[Mapping[str, Any]], out_png: str | Path) -> Path:
    """Largest stiffness drop (%) and sideband RMS against crack depth (mm)."""
    q = [r["crack_mm"] for r in rows]
    fig = new_figure(figsize=(7, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(q, [r["stiffness_drop_pct"] for r in rows], "o-", color="C3")
    ax.set_xlabel("crack depth q (mm, pinion tooth 0, 45 deg)")
    ax.set_ylabel("largest mesh stiffness drop (%)", color="C3")
    right = ax.twinx()
    right.plot(q, [r["sideband_rms"] for r in rows], "s--", color="C0")
    right.set_ylabel("sideband RMS z1 +- 1..3 of acc_y1 (m/s$^2$)", color="C0")
    ax.grid(alpha=0.3)
    ax.set_title("Severity trend of a root crack at 1000 rpm, 50 N*m", fontsize=10)
    return save_figure(fig, out_png)


def plot_indicator_trends(trends: Mapping[str, Any], indicators: Sequence[str],
                          out_png: str | Path, title: str) -> Path:
    """Indicators against crack depth: one panel per indicator, one line per operating
    point (``trends[point] = {"depth_mm": [...], "<indicator>": (means, stds)}``), the
    mean over the seeds with their standard deviation as error bars; log scale where
    every value is positive."""
    n = len(indicators)
    cols = 3
    rows = (n + cols - 1) // cols
    fig = new_figure(figsize=(4.0 * cols, 3.0 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    colours = colour_cycle(len(trends), "plasma")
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
    return save_figure(fig, out_png)


def plot_separation(separation: Mapping[str, Any], features: Sequence[str],
                    classes: Sequence[str], out_png: str | Path, title: str,
                    cap: float = 10.0) -> Path:
    """One panel per speed (``separation[speed][feature]["classes"][class]["d"]``): |d|
    of each feature (rows) and class (columns), written in each cell, the colour capped
    at ``cap``."""
    speeds = list(separation)
    fig = new_figure(figsize=(1.3 * len(classes) * len(speeds) + 2.5,
                              0.32 * len(features) + 1.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(speeds), sharey=True))
    image = None
    for ax, speed in zip(axes, speeds, strict=True):
        d = np.array([[abs(separation[speed][f]["classes"][c]["d"]) for c in classes]
                      for f in features])
        image = ax.imshow(np.minimum(d, cap), cmap="Blues", vmin=0.0, vmax=cap,
                          aspect="auto")
        for i in range(d.shape[0]):
            for j in range(d.shape[1]):
                ax.text(j, i, f"{d[i, j]:.1f}" if np.isfinite(d[i, j]) else "inf",
                        ha="center", va="center", fontsize=7,
                        color="white" if d[i, j] > cap / 2 else "black")
        ax.set_xticks(range(len(classes)), [c.removeprefix("bearing_") for c in classes],
                      rotation=30, fontsize=8)
        ax.set_title(f"{speed} rpm", fontsize=10)
    axes[0].set_yticks(range(len(features)), features, fontsize=8)
    fig.colorbar(image, ax=list(axes), shrink=0.6, label=f"|d| (capped at {cap:g})")
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, out_png)
