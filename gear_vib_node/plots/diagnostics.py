"""Figures of the diagnostics (docs/DIAGNOSTICS.md, docs/FAULTS.md): order spectra and
revolution averages side by side, the order map of a run,
and a classifier's confusion matrix.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from gear_vib_node.plots.style import main_and_lower, new_figure, save_figure


def plot_order_comparison(spectra: Mapping[str, tuple[np.ndarray, np.ndarray]],
                          mesh_order: int, out_png: str | Path, y_label: str,
                          half_width: int = 8) -> Path:
    """Order spectra (``name -> (orders, amplitude)``) around the mesh order, log scale,
    the sidebands mesh_order +- k marked."""
    fig = new_figure(figsize=(8, 4.2), layout="constrained")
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
    return save_figure(fig, out_png)


def plot_revolution_comparison(averages: Mapping[str, np.ndarray], mesh_order: int,
                               out_png: str | Path, y_label: str) -> Path:
    """Time-synchronous averages over one revolution (top) and their residuals without
    the mesh harmonics (below), against the pinion angle."""
    from gear_vib_node.dsp.indicators import residual

    fig, ax, below = main_and_lower(True)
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
    return save_figure(fig, out_png)


def plot_confusion(matrix: np.ndarray, classes: Sequence[str], out_png: str | Path,
                   title: str) -> Path:
    """A confusion matrix: rows the true class, columns the predicted, counts written."""
    fig = new_figure(figsize=(1.2 * len(classes) + 2.5, 1.0 * len(classes) + 1.8),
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
    return save_figure(fig, out_png)
