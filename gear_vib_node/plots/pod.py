"""Figures of the probability of detection (docs/DIAGNOSTICS.md): each indicator's POD
curves against flaw size, one per group (e.g. crack model), with their 95 % lower
bounds and the observed hit fraction at each size."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.plots.style import new_figure, save_figure


def _panel(ax, result: dict[str, Any], name: str, size_label: str) -> None:
    """One indicator: per group, the fit (solid), its lower bound (dashed) and the hit
    fraction at each size (markers); a degenerate group has its markers only."""
    entry = result["indicators"][name]
    a = np.array(result["sizes"])
    labels = np.array(result["labels"], dtype=object)
    hit = np.array(entry["hit"])
    for i, (g, s) in enumerate(entry["groups"].items()):
        colour = f"C{i}"
        mine = (labels == g) & (a > 0)
        sizes = sorted(set(a[mine].tolist()))
        frac = [float(hit[mine & (a == d)].mean()) for d in sizes]
        ax.plot(sizes, frac, "o", color=colour, ms=4, alpha=0.7)
        c = entry["curves"][g]
        if c is None:  # degenerate: the markers and what the data shows instead
            ax.plot([], [], color=colour, label=f"{g}: {s['text']['a90']}")
            continue
        ax.plot(c["a"], c["pod"], color=colour, lw=1.4, label=f"{g}: a90 {s['text']['a90']}")
        ax.plot(c["a"], c["lower"], color=colour, lw=0.9, ls="--")
    ax.axhline(0.9, color="k", lw=0.5, ls=":")
    ax.set_xscale("log")
    # the depths themselves as ticks: the log axis's own labels crowd on a short range
    flawed = sorted(set(a[a > 0].tolist()))
    ax.set_xticks(flawed, [f"{d:g}" for d in flawed])
    ax.minorticks_off()
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel(size_label)
    ax.set_ylabel("probability of detection")
    ax.set_title(f"{name} (threshold {entry['threshold']:.4g}, {entry['false_alarms']}/"
                 f"{result['healthy_rows']} healthy above)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")


def plot_pod(result: dict[str, Any], out_png: str | Path, size_label: str,
             indicators: list[str] | None = None, title: str | None = None) -> Path:
    """The POD curves of ``indicators`` (default all) of a ``pod_table.pod_of`` result,
    two panels a row; solid the fit, dashed its one-sided 95 % lower bound, dots the
    hit fraction at each size."""
    names = indicators or list(result["indicators"])
    cols = min(2, len(names))
    rows = math.ceil(len(names) / cols)
    fig = new_figure(figsize=(5.2 * cols, 3.8 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, name in zip(axes.ravel(), names, strict=False):
        _panel(ax, result, name, size_label)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, out_png)
