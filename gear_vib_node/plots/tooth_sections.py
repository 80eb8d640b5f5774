"""Figures of a tooth's sections under a fault's models (docs/FAULTS.md): what each model
counts of one tooth, and a figure of merit against severity, one line per model."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from gear_vib_node.plots.style import new_figure, save_figure


def plot_tooth_sections(y: np.ndarray, h: np.ndarray, kept: Mapping[str, np.ndarray],
                        title: str, out_png: str | Path) -> Path:
    """The tooth's half profile (heights ``y`` from the gear centre, half thicknesses
    ``h``, m) on the loaded side, mirrored on the far side, and per model (``kept``: its
    label, h' per profile point, m) what it leaves on the loaded side, in mm."""
    fig = new_figure(figsize=(9, 5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(kept), sharey=True))
    for ax, (label, h_kept) in zip(axes, kept.items(), strict=True):
        ax.plot(h * 1e3, y * 1e3, color="0.3", lw=1.2)
        ax.plot(-h * 1e3, y * 1e3, color="0.3", lw=1.2)
        cut = h_kept < h
        ax.fill_betweenx(y * 1e3, h_kept * 1e3, h * 1e3, where=cut, color="C3", alpha=0.35,
                         label="not counted")
        ax.plot(np.where(cut, h_kept, np.nan) * 1e3, y * 1e3, color="C3", lw=1.0)
        ax.axvline(0.0, color="0.6", lw=0.6, ls=":")
        ax.set_title(label)
        ax.set_xlabel("from the centreline (mm)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("height from the gear centre (mm)")
    axes[-1].legend(loc="lower left", fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, out_png)


def plot_model_curves(x: Sequence[float], curves: Mapping[str, tuple[Sequence[float], int, str]],
                      labels: tuple[str, str, str], out_png: str | Path) -> Path:
    """One line per model: ``curves`` maps a label to (values, colour index, line style);
    ``labels``: the x label, the y label and the title."""
    fig = new_figure(figsize=(8, 4.8), layout="constrained")
    ax = fig.add_subplot()
    for label, (values, colour, style) in curves.items():
        ax.plot(x, values, marker="o", ms=3, color=f"C{colour}", ls=style, label=label)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_xlim(0.0, max(x))
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(labels[2])
    return save_figure(fig, out_png)
