"""Condition indicators of recordings: files, folders and dataset manifests into a table.

``gear-vib indicators PATH --out features.csv``: for every recording (an MCAP file or
split set, an npz) and every signal analysed, one row of ``indicators.INDICATORS``,
computed on the revolutions of one shaft, and ``envelope.ENVELOPE_INDICATORS``: the
squared-envelope lines of that shaft's bearing. The shaft's angle comes from the rotation
channels when the file has them, else from its tachometer pulses (order tracking with a
tachometer alone). With a manifest (or a folder holding one), each row carries the
member's labels, so the table is ready for a classifier.
"""

from __future__ import annotations

import csv
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gear_vib_node.config.params import Params, defaults
from gear_vib_node.dsp.envelope import ENVELOPE_INDICATORS, bearing_lines, shaft_hz
from gear_vib_node.dsp.indicators import INDICATORS, condition_indicators
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.measurement.acquisition import PASSBAND
from gear_vib_node.model.bearing_table import bearing_of
from gear_vib_node.recording.npz import NpzError, params_of, read_npz, require, same_length

SHAFT_CHANNELS = {"pinion": ("angle_pinion", 0, "gear.teeth_pinion"),
                  "gear": ("angle_gear", 1, "gear.teeth_gear")}  # angle, pulse shaft, teeth
DEFAULT_MODEL_SIGNALS = ("acc_y1", "acc_y2")  # without sensors: the bearings' accelerations
ROW_COLUMNS = ("file", "signal", "unit", "shaft")


@dataclass
class Signals:
    """What one recording offers the indicators: signals (name -> (t s, x, unit)), the
    shaft's unwrapped angle as a function of t, and the run's parameters."""

    signals: dict[str, tuple[np.ndarray, np.ndarray, str]]
    angle_t: np.ndarray
    angle: np.ndarray
    params: Params

    def angle_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(mask of t inside the angle's span, the angle there)."""
        inside = (t >= self.angle_t[0]) & (t <= self.angle_t[-1])
        return inside, np.interp(t[inside], self.angle_t, self.angle)


def read_signals(path: Path, shaft: str) -> Signals:
    """The signals and the ``shaft``'s angle of one recording (.mcap or .npz)."""
    if path.suffix.lower() == ".npz":
        return _from_npz(path, shaft)
    return _from_mcap(path, shaft)


def _from_mcap(path: Path, shaft: str) -> Signals:
    from gear_vib_node.recording.reader import load

    rec = load(path, topics=None)
    signals = {}
    for topic, cols in rec.topics.items():
        units = rec.units.get(topic, {})
        for name, x in cols.items():
            if name != "t":
                key = f"sensor_{name}" if topic.endswith("/sensor") else name
                signals[key] = (cols["t"], x, units.get(name, ""))
    angle_name, code, _ = SHAFT_CHANNELS[shaft]
    rotation = next((c for c in rec.topics.values() if angle_name in c), None)
    if rotation is not None:
        return Signals(signals, rotation["t"], rotation[angle_name], rec.params)
    pulses = rec.pulses
    if pulses:
        mine = pulses["shaft"] == code
        return _from_pulses(signals, pulses["t"][mine], pulses["pulse"][mine], rec.params,
                            path, shaft)
    raise UserError(f"{path}: has neither the rotation topic nor {shaft} tachometer pulses; "
                    "allowed a recording of either (record.topics)")


def _from_npz(path: Path, shaft: str) -> Signals:
    from gear_vib_node.contract.channels import CHANNELS, SENSOR

    arrays = read_npz(path)
    try:
        params = Params(defaults()).updated(params_of(arrays, path))  # as from_json
    except ParamError as exc:
        raise NpzError(f"{path}: its params_json is refused: {exc}") from exc
    require(arrays, ["t"], path)
    # by the sensor vocabulary, not the prefix alone: sensor_rate_hz is a scalar
    sensors = [n for n in arrays if n.startswith("sensor_") and n != "sensor_t"
               and n.removeprefix("sensor_") in SENSOR]
    model = [n for n in arrays if n in CHANNELS and n != "t"]
    same_length(arrays, ["t", *model], path)
    if sensors:
        require(arrays, ["sensor_t"], path)
        same_length(arrays, ["sensor_t", *sensors], path)
    signals = {}
    for name in sensors:
        unit = SENSOR[name.removeprefix("sensor_")].unit
        signals[name] = (arrays["sensor_t"], arrays[name], unit)
    for name in model:
        signals[name] = (arrays["t"], arrays[name], CHANNELS[name].unit)
    angle_name, code, _ = SHAFT_CHANNELS[shaft]
    if angle_name in arrays:
        return Signals(signals, arrays["t"], arrays[angle_name], params)
    if "pulse_t" not in arrays:
        raise NpzError(f"{path}: has neither the {angle_name} array nor tachometer pulses; "
                       "allowed an .npz of a run with either")
    require(arrays, ["pulse_shaft", "pulse_index"], path)
    same_length(arrays, ["pulse_t", "pulse_shaft", "pulse_index"], path)
    mine = arrays["pulse_shaft"] == code
    return _from_pulses(signals, arrays["pulse_t"][mine], arrays["pulse_index"][mine], params,
                        path, shaft)


def _from_pulses(signals, times: np.ndarray, index: np.ndarray, params: Params, path: Path,
                 shaft: str) -> Signals:
    """The angle from the pulses alone: pulse j rises at tacho.angle_deg + 2 pi j / ppr,
    linear in between (what order tracking with a tachometer does)."""
    if times.size < 2:
        raise UserError(f"{path}: {times.size} {shaft} tachometer pulses; the angle needs at "
                        "least two (a longer recording, or tacho.shafts)")
    ppr = int(params["tacho.pulses_per_rev"])
    angle = np.deg2rad(params["tacho.angle_deg"]) + 2.0 * np.pi * index / ppr
    return Signals(signals, times, angle, params)


def default_signals(found: Sequence[str]) -> list[str]:
    """The sensors' columns in m/s^2 when there are any, else the bearings' accelerations."""
    sensors = [s for s in found if s.startswith("sensor_") and not s.endswith("_v")]
    return sensors or [s for s in DEFAULT_MODEL_SIGNALS if s in found]


def file_rows(path: Path, shaft: str, wanted: Sequence[str]) -> list[dict]:
    """The indicator rows of one recording: one per signal."""
    data = read_signals(path, shaft)
    names = list(wanted) or default_signals(list(data.signals))
    if not names:
        raise UserError(f"{path}: no signal to analyse; allowed --signals among "
                        f"{', '.join(data.signals) or '(none)'}")
    mesh_order = int(data.params[SHAFT_CHANNELS[shaft][2]])
    rows = []
    for name in names:
        if name not in data.signals:
            raise UserError(f"{path}: no signal {name!r}; allowed "
                            f"{', '.join(data.signals)}")
        t, x, unit = data.signals[name]
        inside, angle = data.angle_at(t)
        if not np.all(np.isfinite(x[inside])):
            raise UserError(f"{path}: {name}: {np.count_nonzero(~np.isfinite(x[inside]))} "
                            "samples are not finite (NaN or inf); allowed finite signals")
        try:
            values = condition_indicators(x[inside], angle, mesh_order)
            values.update(_envelope(x[inside], t[inside], angle, data.params, shaft,
                                    name.startswith("sensor_")))
        except ValueError as exc:
            raise UserError(f"{path}: {name}: {exc}") from exc
        rows.append({"file": str(path), "signal": name, "unit": unit, "shaft": shaft,
                     **values})
    return rows


def _envelope(x: np.ndarray, t: np.ndarray, angle: np.ndarray, params: Params,
              shaft: str, sensor: bool) -> dict[str, float]:
    """The envelope indicators of one signal, for the bearing of ``shaft`` (its
    geometry from the run's parameters, its speed the mean over the signal); a sensor's
    band no higher than its anti-alias passband."""
    fs = 1.0 / float(np.median(np.diff(t)))
    orders = bearing_of(params, shaft).frequencies()
    return bearing_lines(x, fs, shaft_hz(t, angle), orders, PASSBAND * fs if sensor else None)


def sources(path: Path) -> Iterator[tuple[Path, dict[str, str]]]:
    """(recording, labels) of a file, a folder (its manifest if it has one) or a
    manifest CSV (members that are done, with their manifest row as labels)."""
    from gear_vib_node.batch.dataset import read_manifest

    if path.is_dir() and (path / "manifest.csv").exists():
        path = path / "manifest.csv"
    if path.suffix.lower() == ".csv":
        for row in read_manifest(path):
            if row.get("status") == "done":
                yield path.parent / row["file"], row
        return
    if path.is_dir():
        from gear_vib_node.recording.reader import _split_index

        found = sorted(p for p in path.iterdir() if p.suffix.lower() in (".mcap", ".npz"))
        for p in found:
            stem, index = _split_index(p)
            if index > 0 and p.suffix.lower() == ".mcap" and (
                    p.with_name(f"{stem}_0{p.suffix}").exists()):
                continue  # a split set's later parts load with its first
            yield p, {}
        return
    if not path.exists():
        raise UserError(f"{path}: no such file or folder")
    yield path, {}


def _rows_of_each(files: list[Path], shaft: str, wanted: Sequence[str],
                  workers: int) -> Iterator[list[dict]]:
    """``file_rows`` of each file, in order: here, or on ``workers`` processes."""
    if workers <= 1 or len(files) < 2:
        for f in files:
            yield file_rows(f, shaft, wanted)
        return
    from concurrent.futures import ProcessPoolExecutor
    from itertools import repeat

    with ProcessPoolExecutor(workers) as pool:
        yield from pool.map(file_rows, files, repeat(shaft), repeat(tuple(wanted)))


def write_features(path: Path, out: Path, shaft: str = "pinion",
                   wanted: Sequence[str] = (), workers: int = 1) -> int:
    """The indicators of every recording under ``path`` into the CSV ``out`` (labels
    first, then ROW_COLUMNS, INDICATORS and ENVELOPE_INDICATORS); returns the rows
    written. An indicator whose unit in INDICATORS is the signal's (rms, peak) is in the
    row's ``unit``. ``workers`` > 1: that many processes, one recording each at a time
    (the same table)."""
    rows: list[dict] = []
    labels: list[str] = []
    items = list(sources(path))
    each = _rows_of_each([f for f, _ in items], shaft, wanted, workers)
    for k, ((_, lab), found) in enumerate(zip(items, each, strict=True), 1):
        for row in found:
            rows.append({**{c: v for c, v in lab.items() if c != "file"}, **row})
        labels = labels or [c for c in lab if c != "file"]
        if len(items) > 10 and (k % 10 == 0 or k == len(items)):
            print(f"  {k}/{len(items)} recordings", file=sys.stderr, flush=True)
    if not rows:
        raise UserError(f"{path}: no recording found (done members, .mcap or .npz files)")
    columns = [*labels, *ROW_COLUMNS, *INDICATORS, *ENVELOPE_INDICATORS]
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in r.items()})
    return len(rows)


def read_features(path: str | Path) -> list[dict[str, str]]:
    """The rows of a features CSV."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
