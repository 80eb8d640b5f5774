"""Probability of detection of a features table (``gear-vib pod``, docs/DIAGNOSTICS.md).

The rows of ``gear-vib indicators`` (one per member and signal), their flaw size in the
column ``size`` (e.g. ``crack_depth_mm``; 0 = healthy), and for each indicator:

1. optionally a baseline per group of ``baseline`` columns (e.g. speed and load, what a
   monitoring system knows from its tacho and its load): each value over the median of
   the healthy rows of its group, or, for an indicator that is not positive everywhere,
   less that median;
2. the threshold at the false-alarm rate on every healthy row, pooled over the baseline
   groups (``analysis.pod.threshold``): more healthy rows set it than any one group has;
3. a hit is a flawed row above the threshold; per group of ``by`` (e.g. the crack
   model), the hit/miss fit against ln size (``analysis.pod.summary``). The healthy rows
   are shared by every ``by`` group: a healthy gear has no crack model.

Every refusal is a UserError of one line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gear_vib_node.analysis.pod import fit_of, summary, threshold
from gear_vib_node.errors import UserError


def _column(rows: list[dict[str, str]], name: str, what: str) -> None:
    if rows and name not in rows[0]:
        raise UserError(f"{what} {name!r} is not a column of the table; allowed "
                        f"{', '.join(rows[0])}")


def select_signal(rows: list[dict[str, str]], signal: str | None) -> list[dict[str, str]]:
    """The rows of one signal: ``signal``, or the only one the table has (a member's
    rows of two sensors are not two inspections)."""
    if not rows:
        raise UserError("the features table has no rows")
    found = list(dict.fromkeys(r.get("signal", "") for r in rows))
    if signal is None:
        if len(found) > 1:
            raise UserError(f"the table has {len(found)} signals ({', '.join(found)}); "
                            "choose one with --signal")
        return rows
    if signal not in found:
        raise UserError(f"--signal {signal!r} is not in the table; allowed {', '.join(found)}")
    return [r for r in rows if r.get("signal") == signal]


def _floats(rows: list[dict[str, str]], name: str) -> np.ndarray:
    try:
        return np.array([float(r[name]) for r in rows])
    except ValueError as exc:
        raise UserError(f"column {name!r}: {exc}; allowed numbers") from exc


def check_request(rows: list[dict[str, str]], size: str, indicators: Sequence[str],
                  by: str | None, baseline: Sequence[str]) -> np.ndarray:
    """Refuse what cannot be analysed (a missing column, no healthy or no flawed row, a
    negative size); returns the sizes."""
    _column(rows, size, "--size")
    if not indicators:
        raise UserError("--indicators: none given; allowed a comma-separated list of "
                        "the table's indicator columns, e.g. fm4,na4")
    for name in indicators:
        _column(rows, name, "indicator")
    if by:
        _column(rows, by, "--by")
    for name in baseline:
        _column(rows, name, "--baseline")
    a = _floats(rows, size)
    if not np.all(np.isfinite(a)) or np.any(a < 0.0):
        raise UserError(f"--size {size}: sizes must be finite and >= 0 (0 = healthy)")
    if not np.any(a == 0.0):
        raise UserError(f"--size {size}: no healthy rows (size 0) to set the thresholds on")
    if not np.any(a > 0.0):
        raise UserError(f"--size {size}: no flawed rows (size > 0) to fit")
    return a


def normalised(values: np.ndarray, healthy: np.ndarray, groups: list[tuple]) -> np.ndarray:
    """``values`` against the median of the ``healthy`` rows of their group: the ratio
    when every value is positive (a level that scales with the load scales away), else
    the difference. A group without healthy rows cannot be normalised: refused."""
    positive = bool(np.all(values > 0.0))
    out = np.empty_like(values)
    for g in dict.fromkeys(groups):
        mine = np.array([k == g for k in groups])
        ref = values[mine & healthy]
        if ref.size == 0:
            raise UserError(f"--baseline group {g} has no healthy rows; allowed groups "
                            "each with healthy members")
        med = float(np.median(ref))
        out[mine] = values[mine] / med if positive and med > 0.0 else values[mine] - med
    return out


def pod_of(rows: list[dict[str, str]], size: str, indicators: Sequence[str],
           by: str | None = None, baseline: Sequence[str] = (),
           false_alarm: float = 0.05) -> dict[str, Any]:
    """Per indicator: the threshold, the false alarms on the healthy rows, and per ``by``
    group (one group "all" without) the hit/miss summary; the hits of every row too (for
    the plots)."""
    a = check_request(rows, size, indicators, by, baseline)
    healthy = a == 0.0
    groups = [tuple(r[k] for k in baseline) for r in rows]
    labels = np.array([r[by] for r in rows] if by else ["all"] * len(rows), dtype=object)
    flawed_groups = list(dict.fromkeys(labels[~healthy].tolist()))
    out: dict[str, Any] = {"size": size, "by": by, "baseline": list(baseline),
                           "false_alarm": false_alarm, "healthy_rows": int(healthy.sum()),
                           "indicators": {}}
    for name in indicators:
        v = _floats(rows, name)
        if not np.all(np.isfinite(v)):
            raise UserError(f"indicator {name}: {int(np.sum(~np.isfinite(v)))} values are "
                            "not finite (NaN or inf); allowed finite indicator values")
        z = normalised(v, healthy, groups) if baseline else v
        t = threshold(z[healthy], false_alarm)
        hit = z > t
        entry: dict[str, Any] = {"threshold": t, "false_alarms": int(hit[healthy].sum()),
                                 "groups": {}, "values": z.tolist(), "hit": hit.tolist()}
        for g in flawed_groups:
            mine = (labels == g) & ~healthy
            entry["groups"][str(g)] = summary(a[mine], hit[mine].astype(float))
        entry["curves"] = {g: curve(s, a[~healthy]) for g, s in entry["groups"].items()}
        out["indicators"][name] = entry
    out["sizes"] = a.tolist()
    out["labels"] = labels.tolist()
    return out


def curve(result: dict[str, Any], sizes: np.ndarray, points: int = 200
          ) -> dict[str, list[float]] | None:
    """The fitted POD and its 95 % lower bound on a log grid from the smallest size / 1.5
    to the largest x 1.5 (for a plot); None for a group without a fit."""
    fit = fit_of(result)
    if fit is None:
        return None
    grid = np.exp(np.linspace(math.log(sizes.min() / 1.5), math.log(sizes.max() * 1.5),
                              points))
    return {"a": grid.tolist(), "pod": fit.pod(grid).tolist(),
            "lower": fit.pod_lower(grid).tolist()}


def hit_counts(result: dict[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """Per indicator, per value of ``keys`` (one per row: e.g. its group or operating
    point) and per flaw size: [hits, rows] of the flawed rows; what a fitted curve
    smooths over (a ceiling at one operating point shows here)."""
    a = np.array(result["sizes"])
    k = np.array(list(keys), dtype=object)
    sizes = sorted(set(a[a > 0].tolist()))
    out: dict[str, Any] = {}
    for name, e in result["indicators"].items():
        hit = np.array(e["hit"])
        out[name] = {str(g): {f"{d:g}": [int(hit[(k == g) & (a == d)].sum()),
                                         int(np.sum((k == g) & (a == d)))] for d in sizes}
                     for g in dict.fromkeys(k[a > 0].tolist())}
    return out


def table_lines(result: dict[str, Any], unit: str = "") -> list[str]:
    """The markdown table of ``pod_of``'s result: one line per indicator and group."""
    u = f" ({unit})" if unit else ""
    lines = [f"| indicator | {result['by'] or 'group'} | threshold | false alarms | hits / "
             f"flawed | a50{u} | a90{u} | a90/95{u} |", "|---|---|---|---|---|---|---|---|"]
    n_h = result["healthy_rows"]
    for name, e in result["indicators"].items():
        for g, s in e["groups"].items():
            t = s["text"]
            lines.append(f"| {name} | {g} | {_num(e['threshold'])} | {e['false_alarms']}/"
                         f"{n_h} | {s['hits']}/{s['n']} | {t['a50']} | {t['a90']} | "
                         f"{t['a90_95']} |")
    return lines


def _num(v: float) -> str:
    return f"{v:.4g}" if math.isfinite(v) else str(v)


def compact(result: dict[str, Any]) -> dict[str, Any]:
    """``result`` without the per-row values and hits (for a JSON table)."""
    out = {k: v for k, v in result.items() if k not in ("sizes", "labels")}
    out["indicators"] = {n: {k: v for k, v in e.items()
                             if k not in ("values", "hit", "curves")}
                         for n, e in result["indicators"].items()}
    return out
