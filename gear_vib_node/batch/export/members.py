"""One dataset member's file (.npz or .mcap) as the export sees it: its parameters, its
sample streams by channel name, each with its unit and its sample rate.

Channels are named as in the npz members and ``gear-vib indicators``: the model's own
(``acc_y1``, ``dte_loa``, ...), the tachometer's (``tacho_pinion``) and the sensor
topic's columns with a ``sensor_`` prefix (``sensor_pinion_bearing_y``). Units come from
the channel vocabulary (contract/channels.py), rates from the run's own parameters: the
model's channels at ``output.sample_rate_hz``, the sensors' at that over
``sensor.decimation`` (the DAQ keeps every D-th sample). Reading needs no numba.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.contract.channels import CHANNELS, SENSOR, TACHO
from gear_vib_node.errors import UserError
from gear_vib_node.recording.npz import params_of, read_npz, same_length

SENSOR_PREFIX = "sensor_"  # the npz's name of a sensor topic column


@dataclass(frozen=True)
class Stream:
    """One channel of one member: its samples, unit, rate (Hz) and the member time of
    its first sample (s, simulation time: the transient is before it)."""

    name: str
    values: np.ndarray
    unit: str
    rate_hz: float
    t0_s: float


def is_sensor(name: str) -> bool:
    """Whether ``name`` is a sensor column (``sensor_pinion_bearing_y``): by the sensor
    vocabulary, not the prefix alone (``sensor_t`` is its time, ``sensor_rate_hz`` its
    rate)."""
    column = name.removeprefix(SENSOR_PREFIX)
    return name.startswith(SENSOR_PREFIX) and column != "t" and column in SENSOR


def unit_of(name: str) -> str:
    """The unit of an exported channel name, from the channel vocabulary."""
    if is_sensor(name):
        return SENSOR[name.removeprefix(SENSOR_PREFIX)].unit
    return {**CHANNELS, **TACHO}[name].unit


def rate_of(name: str, params: dict[str, Any]) -> float:
    """The sample rate (Hz) of channel ``name`` in a run of ``params``."""
    model_hz = float(params["output.sample_rate_hz"])
    return model_hz / int(params["sensor.decimation"]) if is_sensor(name) else model_hz


def member_params(path: Path) -> dict[str, Any]:
    """A member's resolved parameters, read without its samples (one array of an npz,
    the metadata record of an MCAP file)."""
    if path.suffix.lower() == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                return json.loads(str(z["params_json"]))
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
            # the npz reader's checks phrase what is wrong with the file
            return params_of(read_npz(path), path)
    from gear_vib_node.recording.reader import file_metadata

    meta = file_metadata(path)
    if "params_json" not in meta:
        raise UserError(f"{path}: has no gear_vib_node metadata with its parameters; "
                        "allowed a member of gear-vib dataset")
    return json.loads(meta["params_json"])


def recorded_streams(path: Path, params: dict[str, Any]) -> dict[str, Stream]:
    """Every per-sample channel a member recorded (model, tachometer, sensors)."""
    raw = _npz_streams(path) if path.suffix.lower() == ".npz" else _mcap_streams(path)
    known = {**CHANNELS, **TACHO}
    out = {}
    for name, (t, x) in raw.items():
        if name == "t" or not (is_sensor(name) or name in known):
            continue
        out[name] = Stream(name, x, unit_of(name), rate_of(name, params),
                           float(t[0]) if t.size else 0.0)
    return out


def _npz_streams(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """An npz member's per-sample arrays, name -> (its time column in s, samples)."""
    arrays = read_npz(path)
    model = [n for n in arrays if n in CHANNELS or n in TACHO]
    sensors = [n for n in arrays if is_sensor(n)]
    out = {}
    if model:
        same_length(arrays, ["t", *model] if "t" in arrays else model, path)
        out.update({n: (arrays.get("t", np.zeros(1)), arrays[n]) for n in model})
    if sensors:
        same_length(arrays, ["sensor_t", *sensors] if "sensor_t" in arrays else sensors,
                    path)
        out.update({n: (arrays.get("sensor_t", np.zeros(1)), arrays[n]) for n in sensors})
    return out


def _mcap_streams(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """An MCAP member's sample topics' columns, named as in an npz, -> (t in s, samples)."""
    from gear_vib_node.recording.reader import load

    rec = load(path, strict=True)  # a torn member is not exported as if it were whole
    out = {}
    for topic, cols in rec.topics.items():
        sensor = topic.rsplit("/", 1)[-1] == "sensor"
        for name, x in cols.items():
            if name != "t":
                out[f"{SENSOR_PREFIX}{name}" if sensor else name] = (cols["t"], x)
    return out


def default_channels(names: Sequence[str]) -> list[str]:
    """What a member's export carries by default: its sensor columns when it has
    sensors (what a DAQ gives), else every model channel (in the vocabulary's order)."""
    sensors = [n for n in names if is_sensor(n)]
    if sensors:
        return sensors
    return [n for n in CHANNELS if n in names]


def select(streams: dict[str, Stream], wanted: Sequence[str], member: str
           ) -> list[Stream]:
    """The streams ``wanted``, in that order, or one line naming what the member lacks."""
    missing = [n for n in wanted if n not in streams]
    if missing:
        raise UserError(f"member {member}: has no channel {', '.join(missing)}; it has "
                        f"{', '.join(streams) or 'none'}")
    return [streams[n] for n in wanted]
