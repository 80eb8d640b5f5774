"""Parameter sweeps: one independent simulation per value (or value pair), in parallel on
Dask distributed, written row by row so an interrupted sweep resumes.

Each point runs ``transient_cycles`` mesh cycles from the static equilibrium, then
records ``record_cycles`` mesh cycles sampled ``POINTS_PER_CYCLE`` times per cycle
(exactly at cycle fractions, so the last sample of each cycle is its Poincaré point).
From those it reports the columns of ``COLUMNS``. A point depends only on its parameters,
never on which worker ran it or in what order, so results do not depend on the number of
workers; rows are sorted by value when the sweep completes.

Files, for ``--out results.csv``:
- ``results.csv``: one row per point (schema: COLUMNS, documented in docs/SWEEP.md); its
  ``settings`` column holds the hash of everything that determines a row;
- ``results_settings.json``: those settings in full (``SweepSettings``): the resolved
  parameters less the swept keys, the cycles, the Lyapunov switch, the version. A rerun
  with other settings is refused, so a file never mixes rows of different settings;
- ``results_poincare.csv``: ``value, value2, dte, dte_rate``, one row per Poincaré point
  (mesh-period section), for bifurcation diagrams;
- ``results_spectra.csv`` (rows as computed) and ``results_spectra.npz`` (``value``,
  ``value2``, ``frequency`` in Hz, ``amplitude`` of dte_loa in m, points x bins), for
  waterfalls; the frequency grid is common to all points.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

POINTS_PER_CYCLE = 32
# Poincare sections compare cycles: the solver's cycle-to-cycle noise must sit well below
# PERIOD_TOL. The least damped case sets the bar: without friction (fractal off), the
# period-1 orbit at 570 rpm scatters on its section by 4.2e-3 of its dte rate range at
# rtol 1e-7, 1.0e-3 at 1e-8 and 2.3e-4 at 1e-9 (1.6e-3, 4.4e-4 and 7e-5 at 1160 rpm),
# so 1e-7 made solver noise look like period 5 or chaos (with friction: ~4e-5 at 1e-7)
SWEEP_RTOL = 1e-9
SWEEP_ATOL = 1e-13
PERIOD_TOL = 1e-3  # Poincare points closer than this fraction of the orbit's size coincide
SPECTRUM_BINS = 400

# column -> (unit, meaning); the order is the CSV's
COLUMNS: dict[str, tuple[str, str]] = {
    "param": ("-", "the swept key"),
    "value": ("key's unit", "its value at this point"),
    "param2": ("-", "the second swept key (2-D sweeps; empty otherwise)"),
    "value2": ("key's unit", "its value (empty for 1-D sweeps)"),
    "dte_max": ("m", "largest dte_loa over the recorded cycles"),
    "dte_min": ("m", "smallest dte_loa over the recorded cycles"),
    "dte_rms": ("m", "RMS of dte_loa about its mean (the fluctuation)"),
    "dte_mean": ("m", "mean of dte_loa"),
    "dte_oloa_max": ("m", "largest |dte_oloa| over the recorded cycles"),
    "period": ("mesh periods", "period of the motion from the mesh-period Poincare section "
               "(points within 1e-3 of the orbit size coincide); 0 = aperiodic (none up to "
               "32)"),
    "distinct_points": ("-", "distinct Poincare points (tolerance 1e-3 of the orbit size)"),
    "dominant_hz": ("Hz", "frequency of the largest spectral peak of dte_loa (DC excluded)"),
    "dominant_order": ("-", "dominant_hz / mesh frequency"),
    "mesh_hz": ("Hz", "mesh frequency Z1 n1 / 60"),
    "lle": ("1/s", "largest Lyapunov exponent (empty unless --lyapunov)"),
    "contact_loss": ("-", "fraction of samples with the teeth apart (|dte_loa| <= backlash)"),
    "settings": ("-", "hash of the settings the row was computed with "
                 "(<stem>_settings.json holds them in full)"),
}

# namespaces of keys that cannot change a sweep row: pacing, the node, recording, QoS
_NOT_IN_A_ROW = ("realtime.", "node.", "diagnostics.", "record.", "qos.")


@dataclass(frozen=True)
class SweepSettings:
    """Everything that determines a row but the swept values: the resolved parameters
    less the swept keys (the solver tolerances among them), the transient and recorded
    cycles, the Lyapunov switch and the package version."""

    values: dict

    @classmethod
    def of(cls, params, axes: Sequence[Axis], transient_cycles: int, record_cycles: int,
           lyapunov: bool) -> SweepSettings:
        from gear_vib_node import __version__
        from gear_vib_node.config.scenario import scenario_of

        swept = {a.key for a in axes}
        kept = {k: v for k, v in sorted(params.values.items())
                if k not in swept and not k.startswith(_NOT_IN_A_ROW)}
        values = {"parameters": kept, "swept": [a.key for a in axes],
                  "transient_cycles": transient_cycles, "record_cycles": record_cycles,
                  "lyapunov": bool(lyapunov), "version": __version__}
        scenario = scenario_of(params)
        if scenario is not None:  # its content, not only its path, makes the rows
            values["scenario"] = scenario.text
        return cls(values)

    @property
    def digest(self) -> str:
        """A short hash of the settings (16 hex digits)."""
        import hashlib
        import json

        text = json.dumps(self.values, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def differences(self, other: dict) -> list[str]:
        """What differs from ``other`` (settings read back), as ``key: old -> new``."""
        out = []
        mine, theirs = _flat(self.values), _flat(other)
        for k in sorted(mine.keys() | theirs.keys()):
            if mine.get(k) != theirs.get(k):
                out.append(f"{k}: {theirs.get(k, '(absent)')} -> {mine.get(k, '(absent)')}")
        return out


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


MAX_POINTS = 100_000  # points of a sweep, as the dataset spec bounds its members


@dataclass(frozen=True)
class Axis:
    """One swept parameter: key and values (inclusive of stop, within rounding)."""

    key: str
    values: tuple[float, ...]

    @classmethod
    def of(cls, key: str, start: float, stop: float, step: float) -> Axis:
        """start, start+step, ... up to stop; raises ValueError on an empty or endless axis."""
        if not all(math.isfinite(v) for v in (start, stop, step)):
            raise ValueError(f"--start, --stop, --step for {key}: {start:g}, {stop:g}, "
                             f"{step:g}; allowed finite numbers")
        if not step > 0 and start != stop:
            raise ValueError(f"--step for {key}: {step:g} must be > 0")
        span = (stop - start) / step if start != stop else 0.0
        if span + 1 > MAX_POINTS:
            raise ValueError(f"--step for {key}: {step:g} gives {span + 1:.3g} points from "
                             f"{start:g} to {stop:g}; allowed at most {MAX_POINTS} "
                             "points")
        n = 1 if start == stop else int(math.floor(span + 1e-9)) + 1
        if n < 1:
            raise ValueError(f"--start {start:g} .. --stop {stop:g} for {key}: empty range")
        return cls(key, tuple(round(start + i * step, 12) for i in range(n)))


@dataclass(frozen=True)
class Point:
    """One point of the sweep."""

    value: float
    value2: float | None = None

    def key(self) -> tuple[float, float | None]:
        return (self.value, self.value2)


def with_sweep_tolerances(params, rtol: float = SWEEP_RTOL, atol: float = SWEEP_ATOL):
    """The parameters with the solver tolerances sweeps need (see SWEEP_RTOL)."""
    return params.updated({"solver.rtol": rtol, "solver.atol": atol})


def points_of(axes: Sequence[Axis]) -> list[Point]:
    """Every point of a 1-D or 2-D sweep, in order."""
    if len(axes) == 1:
        return [Point(v) for v in axes[0].values]
    return [Point(v, w) for v in axes[0].values for w in axes[1].values]


def spectrum_grid(params_json: str, axes: Sequence[Axis]) -> np.ndarray:
    """The common frequency grid (Hz): up to 4 mesh orders at the highest speed swept."""
    from gear_vib_node.config.params import Params

    p = Params.from_json(params_json)
    speeds = [p["operating.speed_rpm"]]
    for a in axes:
        if a.key == "operating.speed_rpm":
            speeds = list(a.values)
    f_max = 4.0 * max(speeds) * p["gear.teeth_pinion"] / 60.0
    return np.linspace(0.0, f_max, SPECTRUM_BINS)


def evaluate_point(params_json: str, axes_keys: Sequence[str], point: Point,
                   transient_cycles: int, record_cycles: int, lyapunov: bool,
                   grid_hz: np.ndarray) -> dict[str, Any]:
    """Run one point and return its row, Poincaré points and spectrum.

    Pure: the result depends on the arguments only (it runs in Dask workers).
    """
    from gear_vib_node.analysis.poincare import detect_period, distinct_points
    from gear_vib_node.config.params import Params
    from gear_vib_node.model.outputs import OUTPUTS
    from gear_vib_node.numerics.simulation import Simulation

    overrides = {axes_keys[0]: point.value}
    if point.value2 is not None:
        overrides[axes_keys[1]] = point.value2
    params = Params.from_json(params_json).updated(overrides)
    sim = Simulation(params)
    tm = sim.mesh_period
    sim.skip(transient_cycles * tm)
    t0 = sim.solver_time
    n = record_cycles * POINTS_PER_CYCLE
    t = t0 + (np.arange(n) + 1) * (tm / POINTS_PER_CYCLE)
    _, values = sim.sample(t)
    dte = values[:, OUTPUTS.index("dte_loa")]
    rate = values[:, OUTPUTS.index("dte_loa_rate")]
    oloa = values[:, OUTPUTS.index("dte_oloa")]
    backlash = values[:, OUTPUTS.index("backlash")]
    section = np.column_stack([dte, rate])[POINTS_PER_CYCLE - 1::POINTS_PER_CYCLE]
    # tolerances relative to the orbit's size, not the section's spread: a period-1
    # section's spread is solver noise
    orbit = np.array([np.ptp(dte), np.ptp(rate)])
    f_mesh = 1.0 / tm
    freq, amp = _spectrum(dte, POINTS_PER_CYCLE * f_mesh)
    k = 1 + int(np.argmax(amp[1:]))
    row = {
        "param": axes_keys[0], "value": point.value,
        "param2": axes_keys[1] if len(axes_keys) > 1 else "",
        "value2": "" if point.value2 is None else point.value2,
        "dte_max": float(dte.max()), "dte_min": float(dte.min()),
        "dte_rms": float(np.std(dte)), "dte_mean": float(dte.mean()),
        "dte_oloa_max": float(np.abs(oloa).max()),
        "period": detect_period(section, PERIOD_TOL, scale=orbit),
        "distinct_points": distinct_points(section, PERIOD_TOL, scale=orbit),
        "dominant_hz": float(freq[k]), "dominant_order": float(freq[k] / f_mesh),
        "mesh_hz": f_mesh, "lle": "",
        "contact_loss": float(np.mean(np.abs(dte) <= backlash)),
        "settings": "",
    }
    if lyapunov:
        from gear_vib_node.analysis.lyapunov import gear_lle

        res = gear_lle(params, transient_s=transient_cycles * tm,
                       duration_s=record_cycles * tm)
        row["lle"] = float(res.exponent)
    return {"row": row, "section": section,
            "spectrum": np.interp(grid_hz, freq, amp, right=0.0)}


def _spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    from gear_vib_node.dsp.spectra import amplitude_spectrum

    f, amp = amplitude_spectrum(x[:, None], fs)
    return f, amp[:, 0]


# ---- files ------------------------------------------------------------------------------
class SweepFiles:
    """The CSV and its companions; appends as points finish, sorts at the end."""

    def __init__(self, out: Path, settings: SweepSettings):
        self.out = out
        self.settings = settings
        stem = out.with_suffix("")
        self.poincare = Path(f"{stem}_poincare.csv")
        self.spectra_csv = Path(f"{stem}_spectra.csv")
        self.spectra_npz = Path(f"{stem}_spectra.npz")
        self.settings_json = Path(f"{stem}_settings.json")

    def open(self) -> set[tuple[float, float | None]]:
        """Check the files against the settings and return the points already done.

        A new sweep writes the settings file first; a rerun must have the same settings,
        or it is refused with what differs (a file never mixes settings)."""
        from gear_vib_node.errors import UserError

        if self.out.is_dir():
            raise UserError(f"--out {self.out}: is a directory; allowed: a .csv file name")
        if not self.out.exists():
            self.out.parent.mkdir(parents=True, exist_ok=True)
            for f in (self.poincare, self.spectra_csv, self.spectra_npz):
                f.unlink(missing_ok=True)  # a companion without results is stale
            self._write_settings()
            return set()
        with open(self.out, newline="") as fh:
            rows = list(csv.DictReader(fh))
        if rows and list(rows[0]) != list(COLUMNS):
            raise UserError(f"{self.out}: not a sweep results file of this version "
                            f"(columns {list(rows[0])}); choose another --out")
        self._check_settings(rows)
        return {(float(r["value"]), float(r["value2"]) if r["value2"] else None)
                for r in rows}

    def _write_settings(self) -> None:
        import json

        body = {"digest": self.settings.digest, **self.settings.values}
        self.settings_json.write_text(json.dumps(body, indent=1, sort_keys=True) + "\n")

    def _check_settings(self, rows: list[dict[str, str]]) -> None:
        import json

        from gear_vib_node.errors import UserError

        digest = self.settings.digest
        if all(r["settings"] == digest for r in rows) and self.settings_json.exists():
            return
        try:
            old = json.loads(self.settings_json.read_text())
        except (OSError, ValueError):
            old = {}
        diff = self.settings.differences({k: v for k, v in old.items() if k != "digest"})
        what = "; ".join(diff[:4]) + (f"; and {len(diff) - 4} more" if len(diff) > 4 else "")
        raise UserError(f"{self.out}: holds points computed with other settings "
                        f"({what or 'its settings file is missing'}); a rerun must use the "
                        "same settings: choose another --out, or remove the old results")

    def append(self, result: dict[str, Any]) -> None:
        """Write one finished point to all three files (flushed at once)."""
        row = dict(result["row"], settings=self.settings.digest)
        v2 = row["value2"]
        self._append(self.out, list(COLUMNS), [row[c] for c in COLUMNS])
        for dte, rate in result["section"]:
            self._append(self.poincare, ["value", "value2", "dte", "dte_rate"],
                         [row["value"], v2, repr(float(dte)), repr(float(rate))])
        self._append(self.spectra_csv, None,
                     [row["value"], v2, *(repr(float(a)) for a in result["spectrum"])])

    @staticmethod
    def _append(path: Path, header: list[str] | None, values: list) -> None:
        new = not path.exists()
        with open(path, "a", newline="") as fh:
            w = csv.writer(fh)
            if new and header is not None:
                w.writerow(header)
            w.writerow(values)

    def finish(self, grid_hz: np.ndarray) -> None:
        """Sort the results by value and write the spectra npz."""
        with open(self.out, newline="") as fh:
            rows = list(csv.DictReader(fh))
        rows.sort(key=lambda r: (float(r["value"]), float(r["value2"] or 0)))
        tmp = self.out.with_suffix(".csv.part")
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(COLUMNS))
            w.writeheader()
            w.writerows(rows)
        tmp.replace(self.out)
        spec = np.loadtxt(self.spectra_csv, delimiter=",", ndmin=2,
                          converters={1: lambda s: float(s) if s else np.nan})
        order = np.lexsort((np.nan_to_num(spec[:, 1]), spec[:, 0]))
        spec = spec[order]
        np.savez(self.spectra_npz, value=spec[:, 0], value2=spec[:, 1], frequency=grid_hz,
                 amplitude=spec[:, 2:])


# ---- running ---------------------------------------------------------------------------
Progress = Callable[[int, int, float], None]


def run_sweep(params_json: str, axes: Sequence[Axis], out: Path, transient_cycles: int,
              record_cycles: int, lyapunov: bool = False, workers: int | None = None,
              scheduler: str | None = None, progress: Progress | None = None,
              settings: SweepSettings | None = None) -> int:
    """Run every point not yet in ``out``; returns the number computed now.

    ``workers=0`` runs in this process (no Dask); otherwise a LocalCluster of ``workers``
    single-threaded processes (default: one per core) on 127.0.0.1, or the cluster at
    ``scheduler`` (tcp://host:8786). A rerun with other settings raises UserError.
    """
    from gear_vib_node.batch.cluster import run_unordered
    from gear_vib_node.config.params import Params

    if settings is None:
        settings = SweepSettings.of(Params.from_json(params_json), axes, transient_cycles,
                                    record_cycles, lyapunov)
    files = SweepFiles(out, settings)
    done = files.open()
    todo = [p for p in points_of(axes) if p.key() not in done]
    grid = spectrum_grid(params_json, axes)
    keys = [a.key for a in axes]
    args = (params_json, keys)
    extra = (transient_cycles, record_cycles, lyapunov, grid)
    t0 = time.monotonic()
    if not todo:
        files.finish(grid)
        return 0
    tasks = [(*args, pt, *extra) for pt in todo]
    for i, result in enumerate(run_unordered(evaluate_point, tasks, workers, scheduler), 1):
        files.append(result)
        if progress:
            progress(i, len(todo), time.monotonic() - t0)
    files.finish(grid)
    return len(todo)


def print_progress(done: int, total: int, wall: float) -> None:
    """A progress line on stderr: points done, rate, estimated time left."""
    eta = wall / done * (total - done) if done else 0.0
    print(f"  {done}/{total} points, {wall:6.1f} s, eta {eta:6.1f} s", file=sys.stderr,
          flush=True)


def read_results(path: str | Path) -> list[dict[str, str]]:
    """The rows of a results CSV."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def axes_from_args(params: Iterable[str], starts: Iterable[float], stops: Iterable[float],
                   steps: Iterable[float]) -> list[Axis]:
    """Axes from repeated --param/--start/--stop/--step options."""
    from gear_vib_node.config.keys import SCHEMA
    from gear_vib_node.config.params import suggest
    from gear_vib_node.errors import ParamError

    params, starts, stops, steps = map(list, (params, starts, stops, steps))
    if not 1 <= len(params) <= 2 or not len(params) == len(starts) == len(stops) == len(steps):
        raise ParamError("sweep: give one or two --param, each with --start, --stop, --step")
    if len(params) == 2 and params[0] == params[1]:
        raise ParamError(f"--param {params[1]}: given twice; allowed two different keys")
    axes = []
    for key, a, b, s in zip(params, starts, stops, steps, strict=True):
        if key not in SCHEMA:
            raise ParamError(f"unknown parameter {key!r}.{suggest(key)}")
        if SCHEMA[key].type not in ("float", "int"):
            raise ParamError(f"--param {key}: a {SCHEMA[key].type} cannot be swept; "
                             "allowed: float or int keys")
        for v in (a, b):
            SCHEMA[key].check(SCHEMA[key].coerce(v))
        try:
            axes.append(Axis.of(key, a, b, s))
        except ValueError as exc:
            raise ParamError(str(exc)) from exc
    total = math.prod(len(a.values) for a in axes)
    if total > MAX_POINTS:
        raise ParamError(f"--step: {' x '.join(str(len(a.values)) for a in axes)} = {total} "
                         f"points; allowed at most {MAX_POINTS}")
    return axes
