"""Load recordings into numpy: a file, a split set, or a rosbag2-style directory.

Reading needs only the recording extra (mcap, zstandard, lz4): no rclpy, no numba. A file
with a summary is read through its index, so ``topics=`` and a time window read only the
chunks they need; a file whose writer was killed (no summary, a torn last chunk) is read
sequentially, record by record, and still gives every message of every complete chunk;
such a file is marked ``truncated``.

Memory stays near the size of what is returned: each channel's array is allocated once
(from the summary's message counts where there is one) and every message is decoded
straight into it; the CDR of Float64MultiArray is read in place (wire.decode_multiarray).
"""

from __future__ import annotations

import json
import re
import struct
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import InvalidMagic, McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from gear_vib_node.config.params import Params
from gear_vib_node.contract.audio import AUDIO_META
from gear_vib_node.contract.channels import parse_label
from gear_vib_node.contract.wire import (
    DIAGNOSTICS_TYPE,
    LEVELS,
    MULTIARRAY_TYPE,
    RAW_AUDIO_TYPE,
    CdrError,
    decode_diagnostics,
    decode_multiarray,
    decode_raw_audio,
)
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.recording.condition import CONDITION_META, parse_record

ARRAY_TYPE = MULTIARRAY_TYPE
META_NAME = "gear_vib_node"

__all__ = ["ArrayMessage", "Recording", "RecordingError", "array_message", "decode_multiarray",
           "iter_chunks", "iter_records", "load", "recording_files"]


class RecordingError(UserError, ValueError):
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

    ``topics[topic][channel]``: continuous arrays of each sample stream (``t`` included,
    simulation time in s); ``spectra[topic]``: ``frequency`` (bins), ``t`` (simulation
    time of each spectrum's last sample) and per channel an array (spectra x bins);
    ``diagnostics``: one dict per status; ``params``: the resolved parameters the run
    used; ``meta``: version, model variant, sample rate and ``start_time_ns`` (the Unix
    time of t = 0); ``units``: per topic, channel -> unit; ``condition``: the condition
    topic's channels, a row at each chunk's start and at each change in it (``t``: when);
    ``pulses``: the tachometer's pulses (``t``, ``shaft``, ``pulse``); ``condition_log``: the
    condition at the start of each file and at every change (recording/condition.py),
    one dict (channel -> value, ``t`` in s) per change. The viewing topics (viewing.py):
    ``summary``: ``t`` (each chunk's first sample, s) and per statistic (``rms`` ...) a
    dict channel -> array over the chunks; ``waveforms[topic]``: ``values`` (the
    messages' arrays end to end), ``t`` and ``sizes`` per message, ``channel``, ``unit``;
    ``audio``: ``pcm`` (int16 end to end), ``t`` per message (first sample, s),
    ``sample_rate_hz``, ``m_s2_per_count`` and ``values`` (pcm x scale, m/s^2).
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
    condition: dict[str, np.ndarray] = field(default_factory=dict)
    condition_log: list[dict[str, float]] = field(default_factory=list)
    pulses: dict[str, np.ndarray] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    waveforms: dict[str, dict[str, Any]] = field(default_factory=dict)
    audio: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """The time column of the first sample stream (s, simulation time)."""
        for cols in self.topics.values():
            return cols["t"]
        return np.empty(0)

    @property
    def start_ns(self) -> int:
        """The Unix time (ns) of t = 0: log_time = start_ns + t (0 for old recordings)."""
        return int(self.meta.get("start_time_ns", 0) or 0)


def recording_files(path: str | Path | Sequence[str | Path]) -> list[Path]:
    """The .mcap files of a file (with its split parts: x.mcap, x_1.mcap, x_2.mcap, ...
    of the same run), a split set named x_0.mcap, x_1.mcap, ..., a directory, or an
    explicit list, in recording order."""
    if isinstance(path, (list, tuple)):
        return [Path(p) for p in path]
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"), key=_split_index)
        if not files:
            raise RecordingError(f"{path}: directory holds no .mcap files")
        return files
    parts = sorted((p for p in path.parent.glob(f"{path.stem}_*.mcap")
                    if re.fullmatch(rf"{re.escape(path.stem)}_\d+", p.stem)),
                   key=_split_index)
    if path.exists():
        if not parts:
            return [path]
        run = file_metadata(path).get("start_time_ns")
        return [path] + [p for p in parts if run is not None
                         and file_metadata(p).get("start_time_ns") == run]
    if parts:
        return parts
    raise RecordingError(f"{path}: no such file or directory")


def _split_index(p: Path) -> tuple[str, int]:
    m = re.match(r"^(.*)_(\d+)$", p.stem)
    return (m.group(1), int(m.group(2))) if m else (p.stem, -1)


def array_message(topic: str, time_ns: int, data: bytes) -> ArrayMessage:
    try:
        dims, values = decode_multiarray(data)
    except CdrError as exc:
        raise RecordingError(f"{topic}: {exc}") from exc
    if len(dims) != 2:
        raise RecordingError(f"{topic}: expected 2 dims, got {len(dims)}")
    (rows_label, rows, _), (cols_label, ncols, _) = dims
    names, units = (list(x) for x in zip(*parse_label(cols_label), strict=True))
    if rows * ncols != values.size:
        raise RecordingError(f"{topic}: {values.size} values for {rows} x {ncols}")
    return ArrayMessage(topic, time_ns, names, units, rows_label,
                        values.reshape(rows, ncols))


# ---- records ---------------------------------------------------------------------------
Record = tuple[Channel | None, Schema | None, Message | Metadata]


def open_file(path: Path):
    try:
        return open(path, "rb")  # noqa: SIM115 - the callers close it
    except OSError as exc:
        raise RecordingError(f"{path}: cannot open ({exc.strerror})") from exc


def summary_of(fh):
    """The file's summary, or None (a killed writer's file has none)."""
    try:
        reader = make_reader(fh)
        summary = reader.get_summary()
    except (McapError, struct.error, ValueError, EOFError, OSError):
        return None
    finally:
        fh.seek(0)
    return summary


def iter_records(files: Sequence[Path], truncated: list[Path] | None = None,
                 topics: Sequence[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[Record]:
    """(channel, schema, record) for every metadata record and every message (of
    ``topics``, with log_time in [start_ns, end_ns]), in file order.

    A file with a summary is read through its index; one that ends early (killed writer)
    is read sequentially, yields what its complete chunks hold and is appended to
    ``truncated``; a file that is not MCAP raises RecordingError.
    """
    for path in files:
        fh = open_file(path)
        try:
            if summary_of(fh) is not None:
                yield from _indexed(fh, topics, start_ns, end_ns)
            else:
                yield from _sequential(fh, path, truncated, topics, start_ns, end_ns)
        finally:
            fh.close()


def _indexed(fh, topics, start_ns, end_ns) -> Iterator[Record]:
    reader = make_reader(fh)
    for meta in reader.iter_metadata():
        yield None, None, meta
    for schema, channel, message in reader.iter_messages(
            topics=list(topics) if topics else None, starting_at=start_ns, ending_at=end_ns,
            log_time_order=False):
        yield channel, schema, message


def _keep(ch: Channel | None, rec: Message, topics, start_ns, end_ns) -> bool:
    if ch is None or (topics and ch.topic not in topics):
        return False
    if start_ns is not None and rec.log_time < start_ns:
        return False
    return end_ns is None or rec.log_time <= end_ns


def _sequential(fh, path: Path, truncated, topics, start_ns, end_ns) -> Iterator[Record]:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        for rec in StreamReader(fh, record_size_limit=2**31).records:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if _keep(ch, rec, topics, start_ns, end_ns):
                    yield ch, schemas.get(ch.schema_id), rec
            elif isinstance(rec, Metadata):
                yield None, None, rec
    except McapError as exc:
        if fh.tell() <= 8 or isinstance(exc, InvalidMagic):
            raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
        _mark(truncated, path)
    except (EOFError, struct.error, ValueError) as exc:
        if fh.tell() <= 8:
            raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
        _mark(truncated, path)
    except Exception as exc:  # zstd/lz4 errors on a torn chunk: their own types
        if "zstd" not in type(exc).__module__ and "lz4" not in type(exc).__module__:
            raise
        _mark(truncated, path)


def _mark(truncated: list[Path] | None, path: Path) -> None:
    if truncated is not None and path not in truncated:
        truncated.append(path)


def iter_chunks(path: str | Path | Sequence[str | Path], topics: Sequence[str] | None = None
                ) -> Iterator[ArrayMessage]:
    """Array messages one by one (constant memory): for files too large to load whole."""
    for ch, schema, rec in iter_records(recording_files(path), topics=topics):
        if (isinstance(rec, Message) and ch is not None and schema is not None
                and schema.name == ARRAY_TYPE):
            yield array_message(ch.topic, rec.log_time, rec.data)


# ---- loading ---------------------------------------------------------------------------
class _Columns:
    """Per-channel arrays of one sample stream, grown in place as messages arrive."""

    def __init__(self, names: list[str], capacity: int):
        self.names = names
        self.size = 0
        self.arrays = {n: np.empty(max(capacity, 1)) for n in names}

    def add(self, table: np.ndarray, keep: slice | np.ndarray) -> None:
        rows = table[keep]
        n = rows.shape[0]
        if self.size + n > next(iter(self.arrays.values())).size:
            new = max(2 * (self.size + n), 1024)
            for k, a in self.arrays.items():
                b = np.empty(new)
                b[: self.size] = a[: self.size]
                self.arrays[k] = b
        for i, name in enumerate(self.names):
            self.arrays[name][self.size:self.size + n] = rows[:, i]
        self.size += n

    def result(self) -> dict[str, np.ndarray]:
        for a in self.arrays.values():
            a.resize(self.size, refcheck=False)  # in place: we hold the only reference
        return self.arrays


class _Spectra:
    """The spectra of one topic: bins once, per channel a (spectra x bins) array."""

    def __init__(self, msg: ArrayMessage, capacity: int):
        self.names = msg.names
        self.frequency = msg.table[:, 0].copy()
        self.times: list[int] = []
        bins = msg.table.shape[0]
        self.arrays = {n: np.empty((max(capacity, 1), bins)) for n in msg.names[1:]}

    def add(self, time_ns: int, msg: ArrayMessage) -> None:
        k = len(self.times)
        for i, name in enumerate(self.names[1:], start=1):
            a = self.arrays[name]
            if k >= a.shape[0]:
                a = self.arrays[name] = np.concatenate([a, np.empty_like(a)])
            a[k] = msg.table[:, i]
        self.times.append(time_ns)

    def result(self, start_ns: int) -> dict[str, np.ndarray]:
        n = len(self.times)
        out = {"frequency": self.frequency,
               "t": (np.array(self.times, dtype=np.int64) - start_ns) * 1e-9}
        for name, a in self.arrays.items():
            a.resize((n, a.shape[1]), refcheck=False)
            out[name] = a
        return out


class _Views:
    """The viewing topics of a recording (viewing.py) as they are read."""

    def __init__(self, rec: Recording):
        self.rec = rec
        self.audio_meta: dict[str, str] = {}
        self._summary: list[tuple[float, ArrayMessage]] = []
        self._waves: dict[str, list[tuple[float, np.ndarray]]] = {}
        self._audio: list[tuple[float, np.ndarray, int]] = []

    def add(self, topic: str, log_time: int, msg: ArrayMessage, start, end) -> bool:
        """Take a summary or waveform message; False for any other."""
        from gear_vib_node.contract.topics import STATISTICS, WAVEFORM, template_of

        t = (log_time - self.rec.start_ns) * 1e-9
        if msg.rows_label == ",".join(STATISTICS):
            if _chunk_in(self.rec, log_time, start, end):
                self._summary.append((t, msg))
            return True
        if template_of(topic) == WAVEFORM:
            if _chunk_in(self.rec, log_time, start, end):
                self.rec.units.setdefault(topic, dict(zip(msg.names, msg.units, strict=True)))
                self._waves.setdefault(topic, []).append((t, msg.table[:, 0].copy()))
            return True
        return False

    def add_audio(self, r: Message) -> None:
        try:
            ns, pcm, fmt, rate, _ = decode_raw_audio(r.data)
        except CdrError as exc:
            raise RecordingError(f"audio: {exc}") from exc
        self._audio.append(((ns - self.rec.start_ns) * 1e-9, pcm.copy(), rate))

    def finish(self) -> None:
        rec = self.rec
        if self._summary:
            from gear_vib_node.contract.topics import STATISTICS

            names = self._summary[0][1].names
            stack = np.stack([m.table for _, m in self._summary])  # chunks x stats x cols
            rec.summary = {"t": np.array([t for t, _ in self._summary])}
            for i, stat in enumerate(STATISTICS):
                rec.summary[stat] = {n: stack[:, i, j].copy() for j, n in enumerate(names)}
        for topic, parts in self._waves.items():
            name, unit = next(iter(rec.units[topic].items()))
            rec.waveforms[topic] = {
                "t": np.array([t for t, _ in parts]), "sizes": np.array([v.size for _, v
                                                                        in parts]),
                "values": np.concatenate([v for _, v in parts]), "channel": name,
                "unit": unit}
        if self._audio:
            scale = float(self.audio_meta.get("m_s2_per_count", "nan"))
            pcm = np.concatenate([p for _, p, _ in self._audio])
            rec.audio = {"t": np.array([t for t, _, _ in self._audio]), "pcm": pcm,
                         "sample_rate_hz": self._audio[0][2], "m_s2_per_count": scale,
                         "column": self.audio_meta.get("column", ""),
                         "values": pcm * scale}


def _counts_from_summaries(files: Sequence[Path]) -> dict[str, int]:
    """Messages per topic from the files' summaries (topics of files without one: 0)."""
    counts: dict[str, int] = {}
    for path in files:
        with open_file(path) as fh:
            summary = summary_of(fh)
        if summary is None or summary.statistics is None:
            continue
        for cid, n in summary.statistics.channel_message_counts.items():
            topic = summary.channels[cid].topic
            counts[topic] = counts.get(topic, 0) + n
    return counts


def load(path: str | Path | Sequence[str | Path], strict: bool = False,
         topics: Sequence[str] | None = None, start: float | None = None,
         end: float | None = None) -> Recording:
    """Load a recording (file, split set, directory or list of files) into numpy.

    ``topics``: only these (absolute names, e.g. ``/acceleration``); ``start``/``end``:
    only the samples with start <= t <= end (simulation time, s), read through the index
    where the file has one. A file that ends without a clean finish is loaded up to its
    last complete chunk with a warning (an error with ``strict``).
    """
    files = recording_files(path)
    rec = Recording(files=files)
    _read_metadata(rec, files)
    window = _log_window(rec, start, end)
    # preallocate from the summaries' counts only for a whole read: a window takes what
    # it needs as it comes
    expected = _counts_from_summaries(files) if window == (None, None) else {}
    columns: dict[str, _Columns] = {}
    spectra: dict[str, _Spectra] = {}
    condition: dict[str, _Columns] = {}
    pulses: dict[str, _Columns] = {}
    counts: dict[str, int] = {}
    views = _Views(rec)
    for ch, schema, r in iter_records(files, rec.truncated, topics, *window):
        if isinstance(r, Metadata):
            if r.name == CONDITION_META:
                rec.condition_log.extend(parse_record(dict(r.metadata)))
            elif r.name == AUDIO_META:
                views.audio_meta = dict(r.metadata)
            continue
        counts[ch.topic] = counts.get(ch.topic, 0) + 1
        type_name = schema.name if schema is not None else ""
        if type_name == RAW_AUDIO_TYPE:
            if _chunk_in(rec, r.log_time, start, end):
                views.add_audio(r)
            continue
        if type_name == ARRAY_TYPE:
            msg = array_message(ch.topic, r.log_time, r.data)
            if views.add(ch.topic, r.log_time, msg, start, end):
                continue
            rec.units.setdefault(ch.topic, dict(zip(msg.names, msg.units, strict=True)))
            if msg.rows_label == "frequency":
                if not _spectrum_in(r.log_time, rec.start_ns, start, end):
                    continue
                if ch.topic not in spectra:
                    spectra[ch.topic] = _Spectra(msg, expected.get(ch.topic, 0))
                spectra[ch.topic].add(r.log_time, msg)
                continue
            if msg.rows_label in ("change", "chunk"):  # the condition ("chunk": before
                # it gained a row per change)
                if _chunk_in(rec, r.log_time, start, end):
                    condition.setdefault(ch.topic, _Columns(msg.names, 0)).add(
                        msg.table, slice(None))
                continue
            if msg.rows_label == "pulse":  # tachometer pulses: a table per chunk
                keep = _rows_in(msg, start, end)
                pulses.setdefault(ch.topic, _Columns(msg.names, 0)).add(msg.table, keep)
                continue
            keep = _rows_in(msg, start, end)
            if ch.topic not in columns:
                columns[ch.topic] = _Columns(msg.names,
                                             expected.get(ch.topic, 0) * msg.table.shape[0])
            columns[ch.topic].add(msg.table, keep)
        elif type_name == DIAGNOSTICS_TYPE:
            rec.diagnostics.extend(_diagnostics(r, rec.start_ns))
    rec.topics = {t: c.result() for t, c in columns.items()}
    rec.spectra = {t: sp.result(rec.start_ns) for t, sp in spectra.items()}
    if condition:
        rec.condition = next(iter(condition.values())).result()
    if pulses:
        rec.pulses = next(iter(pulses.values())).result()
    views.finish()
    rec.message_counts = counts
    if rec.truncated:
        text = (f"{', '.join(map(str, rec.truncated))}: ends without a clean finish (writer "
                "killed?); loaded every complete chunk. `gear-vib recover` writes a clean copy.")
        if strict:
            raise RecordingError(text)
        warnings.warn(text, stacklevel=2)
    return rec


def _log_window(rec: Recording, start: float | None, end: float | None
                ) -> tuple[int | None, int | None]:
    """The log_time range (ns) that can hold samples of [start, end]: a message is stamped
    with its first sample, so the range opens one chunk early."""
    if start is None and end is None:
        return None, None
    if start is not None and end is not None and end < start:
        raise RecordingError(f"--end {end:g} s is before --start {start:g} s")
    chunk_s = rec.params["output.chunk_s"] if rec.params is not None else 60.0
    lo = None if start is None else rec.start_ns + int((start - chunk_s) * 1e9)
    hi = None if end is None else rec.start_ns + int(end * 1e9)
    return lo, hi


def _chunk_in(rec: Recording, log_time: int, start: float | None, end: float | None
              ) -> bool:
    """A chunk (stamped with its first sample) overlaps [start, end]."""
    t = (log_time - rec.start_ns) * 1e-9
    chunk_s = rec.params["output.chunk_s"] if rec.params is not None else 0.0
    return (start is None or t + chunk_s > start + 1e-12) and (end is None or t <= end + 1e-12)


def _spectrum_in(log_time: int, start_ns: int, start: float | None, end: float | None
                 ) -> bool:
    """A spectrum (stamped with the last sample of its window) lies in [start, end]."""
    t = (log_time - start_ns) * 1e-9
    return (start is None or t >= start - 1e-12) and (end is None or t <= end + 1e-12)


def _rows_in(msg: ArrayMessage, start: float | None, end: float | None):
    if start is None and end is None:
        return slice(None)
    t = msg.table[:, msg.names.index("t")] if "t" in msg.names else None
    if t is None:
        return slice(None)
    keep = np.ones(t.size, dtype=bool)
    if start is not None:
        keep &= t >= start
    if end is not None:
        keep &= t <= end
    return keep


def file_metadata(path: Path) -> dict[str, str]:
    """A file's gear_vib_node metadata record (written before its first message), or {}."""
    with open_file(path) as fh:
        if summary_of(fh) is not None:
            for r in make_reader(fh).iter_metadata():
                if r.name == META_NAME:
                    return dict(r.metadata)
            return {}
        try:
            for r in StreamReader(fh, record_size_limit=2**31).records:
                if isinstance(r, Metadata) and r.name == META_NAME:
                    return dict(r.metadata)
                if isinstance(r, Message):
                    return {}
        except (McapError, EOFError, struct.error, ValueError) as exc:
            if fh.tell() <= 8:
                raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
        return {}


def _read_metadata(rec: Recording, files: Sequence[Path]) -> None:
    """The first file's gear_vib_node metadata (each file carries the same)."""
    rec.meta = file_metadata(files[0])
    if "params_json" in rec.meta:
        try:
            rec.params = Params.from_json(rec.meta["params_json"])
        except (ParamError, json.JSONDecodeError) as exc:
            warnings.warn(f"recorded parameters do not validate: {exc}", stacklevel=3)


def _diagnostics(r: Message, start_ns: int) -> list[dict]:
    try:
        _, statuses = decode_diagnostics(r.data)
    except CdrError as exc:
        raise RecordingError(f"/diagnostics: {exc}") from exc
    return [{"t": (r.log_time - start_ns) * 1e-9, "level": LEVELS.get(s.level, -1),
             "name": s.name, "message": s.message, "hardware_id": s.hardware_id,
             "values": dict(s.values)} for s in statuses]
