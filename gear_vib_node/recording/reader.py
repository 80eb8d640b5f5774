"""Load recordings into numpy: a file, a split set, or a rosbag2-style directory.

The files are read sequentially, record by record, so a file whose writer was killed
(no summary, a torn last chunk) still gives every message of every complete chunk; such
a file is marked ``truncated``. Sample streams are decoded straight from CDR into numpy
(Float64MultiArray is fixed-layout CDR); other types go through rclpy's deserialiser.
"""

from __future__ import annotations

import json
import re
import struct
import warnings
from collections import defaultdict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from gear_vib_node.params import ParamError, Params
from gear_vib_node.signals import parse_label

ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
META_NAME = "gear_vib_node"


class RecordingError(ValueError):
    """A recording that cannot be read, phrased for the user (names the path)."""


@dataclass
class ArrayMessage:
    """One decoded Float64MultiArray: channel names, units and the rows x columns table."""

    topic: str
    time_ns: int
    names: list[str]
    units: list[str]
    rows_label: str
    table: np.ndarray

    def columns(self) -> dict[str, np.ndarray]:
        """Channel name -> column (views)."""
        return {n: self.table[:, i] for i, n in enumerate(self.names)}


@dataclass
class Recording:
    """Everything in a recording, as numpy arrays by channel name.

    ``topics[topic][channel]``: continuous arrays of each sample stream (``t`` included);
    ``spectra[topic]``: ``frequency`` (bins), ``t`` (one per spectrum) and per channel an
    array (spectra x bins); ``diagnostics``: one dict per status; ``params``: the resolved
    parameters the run used; ``meta``: version and model variant; ``units``: per topic,
    channel -> unit.
    """

    files: list[Path]
    topics: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    spectra: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    units: dict[str, dict[str, str]] = field(default_factory=dict)
    diagnostics: list[dict] = field(default_factory=list)
    params: Params | None = None
    meta: dict[str, str] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)
    truncated: list[Path] = field(default_factory=list)

    @property
    def t(self) -> np.ndarray:
        """The time column of the first sample stream (s, simulation epoch)."""
        for cols in self.topics.values():
            return cols["t"]
        return np.empty(0)


def recording_files(path: str | Path | Sequence[str | Path]) -> list[Path]:
    """The .mcap files of a file, a split set (x.mcap -> x_0.mcap, x_1.mcap, ...), a
    directory, or an explicit list, in recording order."""
    if isinstance(path, (list, tuple)):
        return [Path(p) for p in path]
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"), key=_split_index)
        if not files:
            raise RecordingError(f"{path}: directory holds no .mcap files")
        return files
    if path.exists():
        return [path]
    split = sorted(path.parent.glob(f"{path.stem}_*.mcap"), key=_split_index)
    if split:
        return split
    raise RecordingError(f"{path}: no such file or directory")


def _split_index(p: Path) -> tuple[str, int]:
    m = re.match(r"^(.*)_(\d+)$", p.stem)
    return (m.group(1), int(m.group(2))) if m else (p.stem, -1)


def decode_multiarray(data: bytes) -> tuple[list[tuple[str, int, int]], np.ndarray]:
    """CDR (little or big endian) Float64MultiArray -> ([(label, size, stride)], data)."""
    if len(data) < 4:
        raise RecordingError("truncated CDR message")
    endian = "<" if data[1] & 1 else ">"
    buf = memoryview(data)[4:]
    pos = 0

    def u32() -> int:
        nonlocal pos
        pos = (pos + 3) & ~3
        (v,) = struct.unpack_from(endian + "I", buf, pos)
        pos += 4
        return v

    dims = []
    for _ in range(u32()):
        n = u32()
        label = bytes(buf[pos:pos + n - 1]).decode()
        pos += n
        size, stride = u32(), u32()
        dims.append((label, size, stride))
    u32()  # data_offset
    count = u32()
    pos = (pos + 7) & ~7
    values = np.frombuffer(buf, dtype=np.dtype(endian + "f8"), count=count, offset=pos)
    return dims, values


def _array_message(topic: str, time_ns: int, data: bytes) -> ArrayMessage:
    dims, values = decode_multiarray(data)
    if len(dims) != 2:
        raise RecordingError(f"{topic}: expected 2 dims, got {len(dims)}")
    (rows_label, rows, _), (cols_label, ncols, _) = dims
    names, units = (list(x) for x in zip(*parse_label(cols_label), strict=True))
    return ArrayMessage(topic, time_ns, names, units, rows_label,
                        values.reshape(rows, ncols))


@dataclass
class _FileState:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)


def iter_records(files: Sequence[Path], truncated: list[Path] | None = None
                 ) -> Iterator[tuple[Channel | None, Schema | None, Message | Metadata]]:
    """(channel, schema, record) for every message and metadata record, in file order.

    A file that ends early (killed writer) yields what its complete chunks hold and is
    appended to ``truncated``; a file that is not MCAP raises RecordingError.
    """
    for path in files:
        state = _FileState()
        try:
            fh = open(path, "rb")  # noqa: SIM115 - closed in finally, across yields
        except OSError as exc:
            raise RecordingError(f"{path}: cannot open ({exc.strerror})") from exc
        try:
            reader = StreamReader(fh, record_size_limit=2**31)
            try:
                for rec in reader.records:
                    if isinstance(rec, Schema):
                        state.schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        state.channels[rec.id] = rec
                    elif isinstance(rec, Message):
                        ch = state.channels.get(rec.channel_id)
                        yield ch, state.schemas.get(ch.schema_id) if ch else None, rec
                    elif isinstance(rec, Metadata):
                        yield None, None, rec
            except McapError as exc:
                if fh.tell() <= 8 or "magic" in type(exc).__name__.lower():
                    raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
                _mark(truncated, path)
            except (EOFError, struct.error, ValueError) as exc:
                if fh.tell() <= 8:
                    raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
                _mark(truncated, path)
            except Exception as exc:  # zstd/lz4 errors on a torn chunk
                if "zstd" in type(exc).__module__ or "lz4" in type(exc).__module__:
                    _mark(truncated, path)
                else:
                    raise
        finally:
            fh.close()


def _mark(truncated: list[Path] | None, path: Path) -> None:
    if truncated is not None and path not in truncated:
        truncated.append(path)


def iter_chunks(path: str | Path | Sequence[str | Path], topics: Sequence[str] | None = None
                ) -> Iterator[ArrayMessage]:
    """Array messages one by one (constant memory): for files too large to load whole."""
    for ch, schema, rec in iter_records(recording_files(path)):
        if (isinstance(rec, Message) and ch is not None and schema is not None
                and schema.name == ARRAY_TYPE and (topics is None or ch.topic in topics)):
            yield _array_message(ch.topic, rec.log_time, rec.data)


def load(path: str | Path | Sequence[str | Path], strict: bool = False) -> Recording:
    """Load a recording (file, split set, directory or list of files) into numpy."""
    files = recording_files(path)
    rec = Recording(files=files)
    parts: dict[str, list[np.ndarray]] = defaultdict(list)
    names: dict[str, list[str]] = {}
    spectra: dict[str, list[tuple[int, np.ndarray]]] = defaultdict(list)
    counts: dict[str, int] = defaultdict(int)
    for ch, schema, r in iter_records(files, rec.truncated):
        if isinstance(r, Metadata):
            _read_meta(rec, r)
            continue
        if ch is None:
            continue
        counts[ch.topic] += 1
        type_name = schema.name if schema is not None else ""
        if type_name == ARRAY_TYPE:
            msg = _array_message(ch.topic, r.log_time, r.data)
            if msg.rows_label == "frequency":
                spectra[ch.topic].append((r.log_time, msg.table))
                names.setdefault(ch.topic, msg.names)
            else:
                parts[ch.topic].append(msg.table)
                names.setdefault(ch.topic, msg.names)
            rec.units.setdefault(ch.topic, dict(zip(msg.names, msg.units, strict=True)))
        elif type_name == "diagnostic_msgs/msg/DiagnosticArray":
            rec.diagnostics.extend(_diagnostics(r))
    for topic, tables in parts.items():
        data = np.concatenate(tables)
        rec.topics[topic] = {n: np.ascontiguousarray(data[:, i])
                             for i, n in enumerate(names[topic])}
    for topic, items in spectra.items():
        stack = np.stack([tab for _, tab in items])
        out = {"frequency": stack[0, :, 0],
               "t": np.array([t for t, _ in items], dtype=np.float64) * 1e-9}
        out.update({n: stack[:, :, i] for i, n in enumerate(names[topic]) if i > 0})
        rec.spectra[topic] = out
    rec.message_counts = dict(counts)
    if rec.truncated:
        text = (f"{', '.join(map(str, rec.truncated))}: ends without a clean finish (writer "
                "killed?); loaded every complete chunk. `gear-vib recover` writes a clean copy.")
        if strict:
            raise RecordingError(text)
        warnings.warn(text, stacklevel=2)
    return rec


def _read_meta(rec: Recording, r: Metadata) -> None:
    if r.name != META_NAME:
        return
    rec.meta = dict(r.metadata)
    if "params_json" in r.metadata and rec.params is None:
        try:
            rec.params = Params.from_json(r.metadata["params_json"])
        except (ParamError, json.JSONDecodeError) as exc:
            warnings.warn(f"recorded parameters do not validate: {exc}", stacklevel=3)


def _diagnostics(r: Message) -> list[dict]:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    msg = deserialize_message(r.data, DiagnosticArray)
    out = []
    for s in msg.status:
        level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
        out.append({"t": r.log_time * 1e-9, "level": level, "name": s.name,
                    "message": s.message, "hardware_id": s.hardware_id,
                    "values": {kv.key: kv.value for kv in s.values}})
    return out
