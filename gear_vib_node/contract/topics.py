"""The topic contract (msgs_doc/topics.yaml) and the MultiArray layouts built from it.

Pure Python and numpy: the node turns these rows into std_msgs messages, the tests and
tools check received messages against the same specs.

Layout of a sample stream: row-major ``[sample][channel]``; ``dim[0]`` label ``sample``
(size = samples in the chunk, stride = size * channels), ``dim[1]`` label the
comma-separated channel names with units, e.g. ``t[s],dte_loa[m]`` (size = channels,
stride = channels); ``data_offset`` 0. Spectra use the same layout with ``frequency``
rows: ``dim[0]`` label ``frequency``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from gear_vib_node.contract.channels import CHANNELS, label


def msgs_doc_dir() -> Path:
    """The contract's folder: ``msgs_doc/`` at the top of a source checkout (the
    repository's contract), else the copy an installed wheel carries as package data
    (``gear_vib_node/msgs_doc``)."""
    package = Path(__file__).resolve().parents[1]
    checkout = package.parent / "msgs_doc"
    return checkout if (checkout / "topics.yaml").exists() else package / "msgs_doc"


MSGS_DOC = msgs_doc_dir()
# the summary topic's rows, in order (runtime/views.py computes them)
STATISTICS = ("rms", "peak", "peak_to_peak", "crest_factor", "kurtosis")
TOPICS_FILE = MSGS_DOC / "topics.yaml"


@dataclass(frozen=True)
class TopicSpec:
    """One topic of the contract."""

    name: str
    type: str
    kind: str  # samples | spectrum | condition | tacho | pulses | sensor | diagnostics | clock
    rate: str
    description: str
    channels: tuple[str, ...] = ()
    keys: tuple[tuple[str, str], ...] = ()
    qos: tuple[str, int] | None = None  # default (reliability, depth); None: /clock's own

    @property
    def qos_key(self) -> str:
        """The schema's qos.<key>.* prefix for this topic (one for every waveform)."""
        return self.name.lstrip("/").split("/")[0]

    @property
    def row_label(self) -> str:
        """dim[0] label: ``frequency`` (spectra), ``change`` (the condition: its start and
        each change), ``pulse`` (tachometer pulses), ``sample``."""
        if self.kind == "summary":
            return ",".join(STATISTICS)
        return {"spectrum": "frequency", "condition": "change", "pulses": "pulse"}.get(
            self.kind, "sample")

    @cache  # noqa: B019 - a frozen spec of the contract, one per topic
    def column_label(self) -> str:
        """dim[1] label: channel names with units."""
        return label(self.channels)

    def with_channels(self, channels: list[str] | tuple[str, ...]) -> TopicSpec:
        """The same topic carrying these channels (the sensor topic's columns follow
        sensor.locations and sensor.output)."""
        return replace(self, channels=tuple(channels))


@cache
def load_topics(path: Path = TOPICS_FILE) -> dict[str, TopicSpec]:
    """Read the contract; topic name -> spec, in file order."""
    if not path.exists():
        raise FileNotFoundError(
            f"{path}: the topic contract is missing (the package ships it as data; "
            "reinstall with `pip install .`)")
    doc: dict[str, Any] = yaml.safe_load(path.read_text())
    specs = {}
    for name, t in doc["topics"].items():
        specs[name] = TopicSpec(
            name=name, type=t["type"], kind=t["kind"], rate=" ".join(str(t["rate"]).split()),
            description=" ".join(str(t["description"]).split()),
            channels=tuple(t.get("channels", ())),
            keys=tuple((k, str(v)) for k, v in (t.get("keys") or {}).items()),
            qos=(t["qos"]["reliability"], int(t["qos"]["depth"])) if "qos" in t else None)
    return specs


def qos_defaults() -> dict[str, tuple[str, int]]:
    """The documented QoS of every topic that has one: qos key -> (reliability, depth).
    The schema's qos.<key>.* parameters take their defaults from here."""
    return {spec.qos_key: spec.qos for spec in load_topics().values() if spec.qos}


WAVEFORM = "waveform/{topic}/{channel}"  # msgs_doc's name of every waveform topic


def waveform_topic(entry: str) -> tuple[str, str, str]:
    """(topic name, source topic, channel) of a view.waveforms entry ``topic.channel``."""
    source, _, channel = entry.partition(".")
    return WAVEFORM.format(topic=source, channel=channel), source, channel
RECORDED_ONLY = ("audio",)  # kinds recorded but not published on ROS (no type here)


def template_of(topic: str) -> str:
    """The msgs_doc entry a topic name belongs to (relative or absolute, any
    namespace): ``/ns/waveform/sensor/x`` -> the waveform entry, ``/ns/dte`` -> ``dte``."""
    parts = topic.strip("/").split("/")
    if "waveform" in parts[:-2]:
        return WAVEFORM
    return topic if topic.startswith("/") and topic in load_topics() else parts[-1]


def published_topics(params, has_sensors: bool) -> dict[str, TopicSpec]:
    """Every topic a run of ``params`` makes (relative names; /diagnostics absolute),
    with its spec: /clock when node.publish_clock, the sensor topic with sensors, the
    summary when view.summary, one waveform topic per entry of view.waveforms, the audio
    with view.audio."""
    out = {}
    for name, spec in load_topics().items():
        skip = ((spec.kind == "clock" and not params["node.publish_clock"])
                or (spec.kind == "sensor" and not has_sensors)
                or (spec.kind == "summary" and not params["view.summary"])
                or (spec.kind == "audio" and not params["view.audio"])
                or name == WAVEFORM)
        if not skip:
            out[name] = spec
    for entry in params["view.waveforms"]:
        name, _, channel = waveform_topic(entry)
        out[name] = replace(load_topics()[WAVEFORM], name=name, channels=(channel,))
    return out


def waveform_choices(sensor_columns: list[str]) -> list[str]:
    """Every allowed entry of view.waveforms: topic.channel of the sample streams, the
    sensor's columns and the spectrum's channels (not their t or frequency columns)."""
    out = [f"{name}.{c}" for name, s in load_topics().items()
           if s.kind in ("samples", "spectrum") for c in s.channels
           if c not in ("t", "frequency")]
    return out + [f"sensor.{c}" for c in sensor_columns]


def epoch_text(path: Path = TOPICS_FILE) -> str:
    """The documented time epoch."""
    return " ".join(str(yaml.safe_load(path.read_text())["epoch"]).split())


def sample_topics() -> list[TopicSpec]:
    """The per-chunk sample streams of the model's channels (not the tachometer's)."""
    return [s for s in load_topics().values() if s.kind == "samples"]


def column_indices(spec: TopicSpec) -> np.ndarray:
    """Columns of a chunk's full table (``t`` then the model outputs) for this stream."""
    order = list(CHANNELS)
    return np.array([order.index(c) for c in spec.channels], dtype=np.intp)


class Dim(NamedTuple):
    """A MultiArrayDimension, free of ROS types (wire.encode_multiarray takes these)."""

    label: str
    size: int
    stride: int


def layout_dims(spec: TopicSpec, rows: int) -> tuple[Dim, Dim]:
    """The two dimensions of a row-major ``rows x channels`` array."""
    cols = len(spec.channels)
    return Dim(spec.row_label, rows, rows * cols), Dim(spec.column_label(), cols, cols)


def check_layout(spec: TopicSpec, dims: list[Dim], data_len: int, data_offset: int) -> None:
    """Raise AssertionError unless a received array has this topic's documented layout."""
    assert data_offset == 0, f"{spec.name}: data_offset {data_offset} != 0"
    assert len(dims) == 2, f"{spec.name}: {len(dims)} dims, expected 2"
    rows, cols = dims
    assert rows.label == spec.row_label, f"{spec.name}: dim[0] label {rows.label!r}"
    assert cols.label == spec.column_label(), f"{spec.name}: dim[1] label {cols.label!r}"
    assert cols.size == len(spec.channels) and cols.stride == cols.size
    assert rows.stride == rows.size * cols.size
    assert data_len == rows.size * cols.size, (
        f"{spec.name}: {data_len} values for {rows.size} x {cols.size}")
