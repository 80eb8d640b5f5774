"""``gear-vib info`` and ``gear-vib recover``: what a recording holds, and a clean recording
out of one whose writer was killed.

``recover`` keeps every message of every complete chunk. A standalone file gets a clean
copy beside it (``<name>.recovered.mcap``, or ``--out``). A bag directory, or a file
inside one, is repaired in place: each damaged file is replaced by its clean copy (the
original kept as ``<name>.mcap.damaged``) and ``metadata.yaml`` is rewritten from the
files, with the true counts, durations and file list, so that rosbags and ``ros2 bag``
read the folder. Reading needs no rclpy and no numba.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from gear_vib_node.config.runmeta import iso_utc
from gear_vib_node.host.paths import check_output
from gear_vib_node.recording.bag import (
    FileStats,
    FileTable,
    TopicMeta,
    bag_info,
    is_bag,
    qos_yaml,
    write_metadata,
)
from gear_vib_node.recording.mcapfile import McapFileWriter
from gear_vib_node.recording.reader import (
    ARRAY_TYPE,
    META_NAME,
    RecordingError,
    array_message,
    file_metadata,
    iter_records,
    open_file,
    recording_files,
    summary_of,
)
from gear_vib_node.recording.writer import LIBRARY, RecordOptions

_COMPRESSION_NAMES = {"": "none"}
DAMAGED_SUFFIX = ".damaged"


@dataclass
class TopicInfo:
    """One topic: type, message count, first and last log_time (ns), and for sample
    streams the simulation time (s) of its first and last sample."""

    type: str = ""
    count: int = 0
    first_ns: int = -1
    last_ns: int = -1
    first_sample_s: float | None = None
    last_sample_s: float | None = None


@dataclass
class Info:
    """A recording's summary (works on truncated files too)."""

    files: list[Path]
    size_bytes: int = 0
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    compression: dict[str, int] = field(default_factory=dict)
    uncompressed_bytes: int = 0
    compressed_bytes: int = 0
    meta: dict[str, str] = field(default_factory=dict)
    truncated: list[Path] = field(default_factory=list)

    def topic(self, name: str) -> TopicInfo:
        return self.topics.setdefault(name, TopicInfo())

    @property
    def sample_span(self) -> tuple[float, float] | None:
        """(first, last) sample time (s, simulation time) over the sample streams."""
        firsts = [t.first_sample_s for t in self.topics.values() if t.first_sample_s is not None]
        lasts = [t.last_sample_s for t in self.topics.values() if t.last_sample_s is not None]
        return (min(firsts), max(lasts)) if firsts and lasts else None

    def render(self) -> str:
        """The text ``gear-vib info`` prints."""
        from gear_vib_node.config.params import Params

        lines = [f"files:       {', '.join(str(f) for f in self.files)}",
                 f"size:        {self.size_bytes / 1e6:.3f} MB"]
        comp = ", ".join(f"{_COMPRESSION_NAMES.get(k, k)} ({n} chunks)"
                         for k, n in self.compression.items())
        ratio = (self.uncompressed_bytes / self.compressed_bytes
                 if self.compressed_bytes else 1.0)
        lines.append(f"compression: {comp or 'unchunked'}; ratio {ratio:.2f}")
        start_ns = int(self.meta.get("start_time_ns", 0) or 0)
        span = self.sample_span
        if span is not None:
            first, last = span
            lines.append(f"samples:     t = {first:.6f} .. {last:.6f} s of simulation time "
                         f"({last - first:.6f} s)")
            lines.append(f"wall clock:  {iso_utc(start_ns + int(first * 1e9))} .. "
                         f"{iso_utc(start_ns + int(last * 1e9))} (log_time = start + t)")
        state = ("TRUNCATED (writer killed?): " + ", ".join(map(str, self.truncated)) +
                 "; `gear-vib recover` writes a clean copy") if self.truncated else "complete"
        lines.append(f"state:       {state}")
        lines.append("topics:")
        for name, t in sorted(self.topics.items()):
            lines.append(f"  {name:28s} {t.type:38s} {t.count:8d} msgs")
        if self.meta:
            sensor = self.meta.get("sensor_rate_hz")  # files before it: not said
            lines.append(f"recorded by: gear_vib_node {self.meta.get('version', '?')}, "
                         f"model {self.meta.get('model_kind', '?')}, "
                         f"{float(self.meta.get('sample_rate_hz', 'nan')):g} Hz"
                         + (f" (sensor {float(sensor):g} Hz)" if sensor else "")
                         + f", started {self.meta.get('start_time', iso_utc(start_ns))}")
            if "params_json" in self.meta:
                p = Params.from_json(self.meta["params_json"])
                keys = ("operating.speed_rpm", "operating.pinion_torque", "surface.ra_um",
                        "surface.fractal_dimension", "model.friction", "model.fractal",
                        "supports.shaft_stiffness_xy", "output.chunk_s")
                lines.append("parameters:  " + ", ".join(f"{k}={p[k]}" for k in keys))
                lines.append("             (all of them: the metadata record "
                             f"'{META_NAME}', key params_json)")
        return "\n".join(lines)


def info(path: str | Path) -> Info:
    """Read a recording's summary: through each file's index where it has one, by a
    sequential scan where it has none (a killed writer's)."""
    files = recording_files(path)
    out = Info(files=files, size_bytes=sum(f.stat().st_size for f in files))
    out.meta = file_metadata(files[0])
    for f in files:
        with open_file(f) as fh:
            summary = summary_of(fh)
            if summary is not None:
                _indexed_info(fh, summary, out)
            else:
                _scanned_info(f, out)
    return out


def _indexed_info(fh, summary, out: Info) -> None:
    for ci in summary.chunk_indexes:
        out.compression[ci.compression] = out.compression.get(ci.compression, 0) + 1
        out.uncompressed_bytes += ci.uncompressed_size
        out.compressed_bytes += ci.compressed_size
    stats = summary.statistics
    counts = stats.channel_message_counts if stats is not None else {}
    reader = make_reader(fh)
    for cid, ch in summary.channels.items():
        t = out.topic(ch.topic)
        schema = summary.schemas.get(ch.schema_id)
        t.type = schema.name if schema else "?"
        t.count += counts.get(cid, 0)
        ends = [_first(reader, ch.topic, reverse) for reverse in (False, True)]
        for rev, hit in zip((False, True), ends, strict=True):
            if hit is None:
                continue
            _note(t, ch.topic, hit[0], hit[1], count=False, last=rev, first=not rev)


def _first(reader, topic: str, reverse: bool):
    for schema, _, message in reader.iter_messages(topics=[topic], reverse=reverse):
        return message, schema
    return None


def _note(t: TopicInfo, topic: str, rec: Message, schema: Schema | None, count: bool = True,
          first: bool = True, last: bool = True) -> None:
    if count:
        t.type = schema.name if schema else "?"
        t.count += 1
    if first and (t.first_ns < 0 or rec.log_time < t.first_ns):
        t.first_ns = rec.log_time
        if schema is not None and schema.name == ARRAY_TYPE:
            msg = array_message(topic, rec.log_time, rec.data)
            if msg.rows_label == "sample" and "t" in msg.names and msg.table.size:
                s = float(msg.columns()["t"][0])
                t.first_sample_s = s if t.first_sample_s is None else min(t.first_sample_s, s)
    if last and rec.log_time >= t.last_ns:
        t.last_ns = rec.log_time
        if schema is not None and schema.name == ARRAY_TYPE:
            msg = array_message(topic, rec.log_time, rec.data)
            if msg.rows_label == "sample" and "t" in msg.names and msg.table.size:
                s = float(msg.columns()["t"][-1])
                t.last_sample_s = s if t.last_sample_s is None else max(t.last_sample_s, s)


def _scanned_info(path: Path, out: Info) -> None:
    with open_file(path) as fh:
        try:
            for rec in StreamReader(fh, emit_chunks=True, record_size_limit=2**31).records:
                if isinstance(rec, Chunk):
                    out.compression[rec.compression] = out.compression.get(rec.compression,
                                                                           0) + 1
                    out.uncompressed_bytes += rec.uncompressed_size
                    out.compressed_bytes += len(rec.data)
        except Exception as exc:  # a torn tail; iter_records reports it
            if fh.tell() <= 8:
                raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc
    last: dict[str, tuple[Message, Schema | None]] = {}
    for ch, schema, rec in iter_records([path], out.truncated):
        if isinstance(rec, Metadata):
            continue
        t = out.topic(ch.topic)
        _note(t, ch.topic, rec, schema, last=False)
        last[ch.topic] = (rec, schema)
    for topic, (rec, schema) in last.items():
        _note(out.topic(topic), topic, rec, schema, count=False, first=False)


# ---- recovery --------------------------------------------------------------------------
def recover(src: str | Path, dst: str | Path | None = None, compression: str = "zstd",
            force: bool = False) -> tuple[int, int]:
    """Recover ``src``: a file, a split set or a bag directory. Returns (messages kept,
    files read). A standalone file is copied to ``dst`` (default
    ``<name>.recovered.mcap``); a bag, or a file in one, is repaired in place (see the
    module docstring). ``src`` is never overwritten without its original kept."""
    src = Path(src)
    bag = src if src.is_dir() else (src.parent if is_bag(src.parent) else None)
    if bag is not None and dst is None:
        return recover_bag(bag, compression, only=None if src.is_dir() else src)
    files = recording_files(src)
    dst = Path(dst) if dst is not None else src.with_name(src.stem + ".recovered.mcap")
    check_output(dst, "--out", inputs=files)  # never a source, even with --force
    if dst.exists() and not force:
        raise RecordingError(f"{dst}: exists; choose another name or pass --force")
    return _copy_clean(files, dst, compression), len(files)


def _copy_clean(files: list[Path], dst: Path, compression: str) -> int:
    """Every message of every complete chunk of ``files`` into a clean, indexed ``dst``
    (written as ``<dst>.part`` and renamed, removed on failure)."""
    tmp = dst.with_name(dst.name + ".part")
    count = 0
    try:
        with open(tmp, "wb", buffering=0) as fh:
            w = McapFileWriter(fh, RecordOptions.chunk_size, compression,
                               RecordOptions.zstd_level)
            w.start(profile="ros2", library=f"{LIBRARY} recover")
            schema_ids: dict[tuple[str, bytes], int] = {}
            channel_ids: dict[str, int] = {}
            seen_meta = False
            for ch, schema, rec in iter_records(files):
                if isinstance(rec, Metadata):
                    if not seen_meta:
                        w.add_metadata(rec.name, dict(rec.metadata))
                        seen_meta = rec.name == META_NAME
                    continue
                cid = channel_ids.get(ch.topic)
                if cid is None:
                    cid = channel_ids[ch.topic] = w.register_channel(
                        ch.topic, ch.message_encoding, _schema_id(w, schema, schema_ids),
                        dict(ch.metadata))
                w.add_message(cid, log_time=rec.log_time, data=rec.data,
                              publish_time=rec.publish_time, sequence=rec.sequence)
                count += 1
            w.finish()
        tmp.replace(dst)
    finally:
        tmp.unlink(missing_ok=True)
    return count


def _schema_id(w: McapFileWriter, schema: Schema | None, ids: dict) -> int:
    if schema is None:
        return 0
    key = (schema.name, schema.data)
    if key not in ids:
        ids[key] = w.register_schema(schema.name, schema.encoding, schema.data)
    return ids[key]


def recover_bag(bag: Path, compression: str = "zstd", only: Path | None = None
                ) -> tuple[int, int]:
    """Repair a bag in place: damaged files (or just ``only``) replaced by clean copies,
    the originals kept as ``.damaged``, and metadata.yaml rebuilt from the files.
    Returns (messages in the bag, files read)."""
    files = recording_files(bag)
    for f in files:
        if only is not None and f.resolve() != only.resolve():
            continue
        with open_file(f) as fh:
            clean = summary_of(fh) is not None
        if clean:
            continue
        fixed = f.with_name(f.name + ".recovered")
        _copy_clean([f], fixed, compression)
        os.replace(f, f.with_name(f.name + DAMAGED_SUFFIX))
        os.replace(fixed, f)
    stats, topics = scan_files(files)
    table = FileTable(lambda i: files[i].name)
    for fs in stats:
        table.add(fs)
    custom = {"gear_vib_node.recovered": "true"}
    meta = file_metadata(files[0])
    for key in ("version", "model_kind", "start_time"):
        if key in meta:
            custom[f"gear_vib_node.{key}"] = meta[key]
    write_metadata(bag, bag_info(table, topics, custom))
    return sum(sum(s.counts.values()) for s in stats), len(files)


def scan_files(files: list[Path]) -> tuple[list[FileStats], dict[str, TopicMeta]]:
    """Per file: message counts and spans; per topic: type, offered QoS and type hash."""
    stats: list[FileStats] = []
    topics: dict[str, TopicMeta] = {}
    for f in files:
        fs = FileStats(f)
        for ch, schema, rec in iter_records([f]):
            if isinstance(rec, Metadata) or not isinstance(ch, Channel):
                continue
            fs.add(ch.topic, rec.log_time, len(rec.data))
            if ch.topic not in topics:
                topics[ch.topic] = TopicMeta(
                    schema.name if schema else "",
                    ch.metadata.get("offered_qos_profiles", qos_yaml("reliable", 10)),
                    ch.metadata.get("topic_type_hash", ""))
        stats.append(fs)
    return stats, topics
