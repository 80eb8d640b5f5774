"""``gear-vib info`` and ``gear-vib recover``: what a recording holds, and a clean copy of
one whose writer was killed."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from gear_vib_node.recording.reader import (
    META_NAME,
    RecordingError,
    iter_records,
    recording_files,
)
from gear_vib_node.recording.writer import LIBRARY

_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "": CompressionType.NONE, "none": CompressionType.NONE}


@dataclass
class TopicInfo:
    type: str = ""
    count: int = 0
    first_ns: int = -1
    last_ns: int = -1


@dataclass
class Info:
    """A recording's summary, from a sequential read (works on truncated files too)."""

    files: list[Path]
    size_bytes: int = 0
    topics: dict[str, TopicInfo] = field(default_factory=lambda: defaultdict(TopicInfo))
    compression: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    uncompressed_bytes: int = 0
    compressed_bytes: int = 0
    meta: dict[str, str] = field(default_factory=dict)
    truncated: list[Path] = field(default_factory=list)

    def render(self) -> str:
        """The text ``gear-vib info`` prints."""
        from gear_vib_node.params import Params

        starts = [t.first_ns for t in self.topics.values() if t.first_ns >= 0]
        ends = [t.last_ns for t in self.topics.values()]
        span = (max(ends) - min(starts)) * 1e-9 if starts else 0.0
        lines = [f"files:       {', '.join(str(f) for f in self.files)}",
                 f"size:        {self.size_bytes / 1e6:.3f} MB"]
        comp = ", ".join(f"{k or 'none'} ({n} chunks)" for k, n in self.compression.items())
        ratio = (self.uncompressed_bytes / self.compressed_bytes
                 if self.compressed_bytes else 1.0)
        lines.append(f"compression: {comp or 'unchunked'}; ratio {ratio:.2f}")
        lines.append(f"duration:    {span:.4f} s of simulation time "
                     f"({min(starts) * 1e-9 if starts else 0:.4f} .. "
                     f"{max(ends) * 1e-9 if ends else 0:.4f} s)")
        state = ("TRUNCATED (writer killed?): " + ", ".join(map(str, self.truncated)) +
                 "; `gear-vib recover` writes a clean copy") if self.truncated else "complete"
        lines.append(f"state:       {state}")
        lines.append("topics:")
        for name, t in sorted(self.topics.items()):
            lines.append(f"  {name:28s} {t.type:38s} {t.count:8d} msgs")
        if self.meta:
            lines.append(f"recorded by: gear_vib_node {self.meta.get('version', '?')}, "
                         f"model {self.meta.get('model_kind', '?')}, "
                         f"{float(self.meta.get('sample_rate_hz', 'nan')):g} Hz")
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
    """Read a recording's summary."""
    files = recording_files(path)
    out = Info(files=files, size_bytes=sum(f.stat().st_size for f in files))
    for f in files:
        _chunk_stats(f, out)
    for ch, schema, rec in iter_records(files, out.truncated):
        if isinstance(rec, Metadata):
            if rec.name == META_NAME and not out.meta:
                out.meta = dict(rec.metadata)
            continue
        t = out.topics[ch.topic]
        t.type = schema.name if schema else "?"
        t.count += 1
        if t.first_ns < 0:
            t.first_ns = rec.log_time
        t.last_ns = max(t.last_ns, rec.log_time)
    return out


def _chunk_stats(path: Path, out: Info) -> None:
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, emit_chunks=True, record_size_limit=2**31).records:
                if isinstance(rec, Chunk):
                    out.compression[rec.compression] += 1
                    out.uncompressed_bytes += rec.uncompressed_size
                    out.compressed_bytes += len(rec.data)
        except Exception as exc:  # a torn tail; iter_records reports it
            if fh.tell() <= 8:
                raise RecordingError(f"{path}: not an MCAP file ({exc})") from exc


def recover(src: str | Path, dst: str | Path, compression: str = "zstd",
            force: bool = False) -> tuple[int, int]:
    """Copy every message of every complete chunk of ``src`` (a file or a split set) into a
    clean, indexed MCAP file ``dst``. Returns (messages, files read). ``src`` is only read."""
    files = recording_files(src)
    dst = Path(dst)
    if dst.exists() and not force:
        raise RecordingError(f"{dst}: exists; choose another name or pass --force")
    if dst.resolve() in {f.resolve() for f in files}:
        raise RecordingError(f"{dst}: is the source; write the copy elsewhere")
    tmp = dst.with_name(dst.name + ".part")
    count = 0
    with open(tmp, "wb") as fh:
        w = Writer(fh, compression=_COMPRESSION[compression])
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
            assert isinstance(rec, Message) and isinstance(ch, Channel)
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
    return count, len(files)


def _schema_id(w: Writer, schema: Schema | None, ids: dict) -> int:
    if schema is None:
        return 0
    key = (schema.name, schema.data)
    if key not in ids:
        ids[key] = w.register_schema(schema.name, schema.encoding, schema.data)
    return ids[key]
