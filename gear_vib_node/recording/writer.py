"""MCAP recorder following rosbag2's conventions, with splitting and crash tolerance.

- profile ``ros2``; schemas ``ros2msg`` with their dependencies (schemas.py); messages
  ``cdr``, the very bytes that were published;
- channel metadata ``offered_qos_profiles`` (rosbag2's YAML) and ``topic_type_hash``
  (RIHS01, as rosbag2's MCAP plugin writes it);
- one metadata record ``gear_vib_node`` per file: resolved parameters (JSON), package
  version, model variant, sample rate, time epoch, so every file describes itself;
- log_time = publish_time = the message's time on the simulation epoch (ns since t = 0:
  the first sample of the chunk for sample streams);
- chunked, compressed (zstd by default, lz4 or none), split by size and/or simulated
  duration at chunk boundaries, sequential names ``<name>_<i>.mcap``;
- after every chunk of messages the file is flushed to the OS, so a killed writer leaves
  every completed MCAP chunk readable; a directory target also gets a rosbag2
  ``metadata.yaml``, rewritten at every split and at the end.

Targets: a path ending in ``.mcap`` is one file (``x.mcap``; with splitting
``x_0.mcap``, ``x_1.mcap``, ...). Any other path is a rosbag2-style directory holding
``<dirname>_<i>.mcap`` and ``metadata.yaml``.
"""

from __future__ import annotations

import threading
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import mcap.writer as mcap_writer
import yaml
import zstandard
from mcap.writer import CompressionType, Writer

from gear_vib_node.messages import Serialized
from gear_vib_node.recording.reader import META_NAME
from gear_vib_node.recording.schemas import message_definition, type_hash
from gear_vib_node.runmeta import RunMeta

LIBRARY = "gear_vib_node"
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


class RecorderError(OSError):
    """The recording cannot go on (path not writable, disk full); names the path."""


@dataclass(frozen=True)
class RecordOptions:
    """How to write: compression, chunk size (bytes), splitting (0 = never)."""

    compression: str = "zstd"
    zstd_level: int = -5
    chunk_size: int = 256 * 1024
    split_size_bytes: int = 0
    split_duration_s: float = 0.0

    @classmethod
    def of(cls, params) -> RecordOptions:
        """From the record.* parameters."""
        return cls(params["record.compression"], int(params["record.zstd_level"]),
                   int(params["record.chunk_size"]),
                   int(params["record.split_size_mb"] * 1e6),
                   float(params["record.split_duration_s"]))


class _LevelledZstd:
    """Stands in for the zstandard module inside mcap.writer.

    mcap's writer compresses each chunk with ``zstandard.compress(data)``, the library's
    level 3. Simulated doubles barely compress (1.12x at level -5, 1.24x at 3), and level
    3 costs five times the CPU of -5, CPU the node needs for simulating; this shim lets
    ``record.zstd_level`` choose. One compressor per thread (they are not thread-safe).
    """

    level = -5

    def __init__(self) -> None:
        self._local = threading.local()

    def compress(self, data: bytes) -> bytes:
        comp = getattr(self._local, "comp", None)
        if comp is None or self._local.level != self.level:
            comp = self._local.comp = zstandard.ZstdCompressor(level=self.level)
            self._local.level = self.level
        return comp.compress(data)

    def __getattr__(self, name: str):
        return getattr(zstandard, name)


_ZSTD = _LevelledZstd()
mcap_writer.zstandard = _ZSTD


def qos_yaml(reliability: str, depth: int) -> str:
    """rosbag2's offered_qos_profiles string for one publisher."""
    profile = {"history": "keep_last", "depth": depth, "reliability": reliability,
               "durability": "volatile", "deadline": _INFINITE, "lifespan": _INFINITE,
               "liveliness": "automatic", "liveliness_lease_duration": _INFINITE,
               "avoid_ros_namespace_conventions": False}
    return yaml.safe_dump([profile], sort_keys=False)


@dataclass
class _FileStats:
    path: Path
    start_ns: int = -1
    end_ns: int = -1
    counts: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    payload_bytes: int = 0


class McapRecorder:
    """Writes batches of serialised messages (one batch per chunk) to MCAP files."""

    def __init__(self, target: str | Path, options: RecordOptions, meta: RunMeta,
                 qos: dict[str, tuple[str, int]], sample_rate_hz: float):
        self.target = Path(target)
        self.options = options
        self.meta = meta
        self.qos = qos
        self.sample_rate_hz = sample_rate_hz
        self.is_bag = self.target.suffix.lower() != ".mcap"
        self.files: list[_FileStats] = []
        self.types: dict[str, str] = {}
        self._writer: Writer | None = None
        self._fh: IO[bytes] | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.bytes_written = 0
        if options.compression not in _COMPRESSION:
            raise RecorderError(f"record.compression: {options.compression!r}; allowed: "
                                f"{', '.join(_COMPRESSION)}")
        _ZSTD.level = options.zstd_level
        self._open_next()

    # ---- files ---------------------------------------------------------------------
    @property
    def splitting(self) -> bool:
        return self.options.split_size_bytes > 0 or self.options.split_duration_s > 0

    def _next_path(self) -> Path:
        i = len(self.files)
        if self.is_bag:
            return self.target / f"{self.target.name}_{i}.mcap"
        if not self.splitting:
            return self.target
        return self.target.with_name(f"{self.target.stem}_{i}.mcap")

    def _open_next(self) -> None:
        path = self._next_path()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open(path, "wb")  # noqa: SIM115 - lives across many writes
        except OSError as exc:
            raise RecorderError(f"cannot record to {path}: {exc.strerror or exc}") from exc
        self._writer = Writer(self._fh, chunk_size=self.options.chunk_size,
                              compression=_COMPRESSION[self.options.compression])
        self._writer.start(profile="ros2", library=f"{LIBRARY} {self.meta.version}")
        self._writer.add_metadata(META_NAME, {
            "params_json": self.meta.params_json, "version": self.meta.version,
            "model_kind": self.meta.model_kind, "sample_rate_hz": repr(self.sample_rate_hz),
            "epoch": "simulation time: ns since the start of the run (t = 0)"})
        self._schemas.clear()
        self._channels.clear()
        self.files.append(_FileStats(path))
        self._write_bag_metadata()

    def _finish_file(self) -> None:
        if self._writer is None:
            return
        try:
            self._writer.finish()
            self._fh.close()
        finally:
            self.bytes_written += self.files[-1].path.stat().st_size
            self._writer = None
            self._fh = None

    def _channel(self, topic: str, type_name: str) -> int:
        cid = self._channels.get(topic)
        if cid is not None:
            return cid
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(type_name, "ros2msg",
                                               message_definition(type_name).encode())
            self._schemas[type_name] = sid
        reliability, depth = self.qos.get(topic, ("reliable", 10))
        cid = self._writer.register_channel(topic, "cdr", sid, {
            "offered_qos_profiles": qos_yaml(reliability, depth),
            "topic_type_hash": type_hash(type_name)})
        self._channels[topic] = cid
        self.types[topic] = type_name
        return cid

    # ---- writing -------------------------------------------------------------------
    def write_batch(self, messages: list[Serialized]) -> None:
        """Write one chunk's messages (absolute topic names), splitting first if due."""
        if self._writer is None:
            raise RecorderError(f"{self.target}: recorder is closed")
        if messages and self._split_due(messages[0].time_ns):
            self._finish_file()
            self._open_next()
        stats = self.files[-1]
        try:
            for m in messages:
                cid = self._channel(m.topic, m.type)
                self._writer.add_message(cid, log_time=m.time_ns, data=m.data,
                                         publish_time=m.time_ns,
                                         sequence=stats.counts[m.topic])
                stats.counts[m.topic] += 1
                stats.payload_bytes += len(m.data)
                if stats.start_ns < 0:
                    stats.start_ns = m.time_ns
                stats.end_ns = max(stats.end_ns, m.time_ns)
            self._fh.flush()
        except OSError as exc:
            raise RecorderError(f"writing {stats.path} failed: {exc.strerror or exc}") from exc

    def _split_due(self, t_ns: int) -> bool:
        stats = self.files[-1]
        if stats.start_ns < 0:
            return False
        o = self.options
        if o.split_duration_s > 0 and (t_ns - stats.start_ns) >= o.split_duration_s * 1e9:
            return True
        # the payload, not the file's current size: mcap holds a chunk in memory until it
        # is full, so the file lags by up to a chunk
        return o.split_size_bytes > 0 and stats.payload_bytes >= o.split_size_bytes

    def close(self) -> None:
        """Finish the current file (summary, index, footer) and the bag metadata."""
        if self._writer is None:
            return
        try:
            self._finish_file()
        finally:
            self._write_bag_metadata()

    # ---- rosbag2 metadata.yaml -------------------------------------------------------
    def _write_bag_metadata(self) -> None:
        if not self.is_bag:
            return
        totals: dict[str, int] = defaultdict(int)
        for f in self.files:
            for t, n in f.counts.items():
                totals[t] += n
        started = [f for f in self.files if f.start_ns >= 0]
        start = min((f.start_ns for f in started), default=0)
        end = max((f.end_ns for f in started), default=0)
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": end - start},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(totals.values()),
            "topics_with_message_count": [
                {"topic_metadata": {
                    "name": t, "type": self.types[t], "serialization_format": "cdr",
                    "offered_qos_profiles": qos_yaml(*self.qos.get(t, ("reliable", 10))),
                    "type_description_hash": type_hash(self.types[t])},
                 "message_count": n} for t, n in sorted(totals.items())],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path.name for f in self.files],
            "files": [{"path": f.path.name,
                       "starting_time": {"nanoseconds_since_epoch": max(f.start_ns, 0)},
                       "duration": {"nanoseconds": max(f.end_ns - f.start_ns, 0)},
                       "message_count": sum(f.counts.values())} for f in self.files],
            "custom_data": {"gear_vib_node.version": self.meta.version,
                            "gear_vib_node.model_kind": self.meta.model_kind},
            "ros_distro": "jazzy",
        }
        path = self.target / "metadata.yaml"
        tmp = path.with_suffix(".yaml.part")
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
        tmp.replace(path)


class BackgroundRecorder:
    """A McapRecorder fed through a queue by its own thread, so that compressing and
    writing never delays the caller (the node's publish thread and its deadlines).

    The queue is bounded (``max_batches``); when the disk cannot keep up the caller waits
    rather than dropping data. A failure is kept and reported by ``error``; later batches
    are discarded, and the file is finished cleanly so nothing already written is lost.
    """

    def __init__(self, recorder: McapRecorder, max_batches: int = 256):
        import queue

        self.recorder = recorder
        self.error: RecorderError | None = None
        self._queue: queue.Queue[list[Serialized] | None] = queue.Queue(max_batches)
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()

    @property
    def target(self) -> Path:
        return self.recorder.target

    def write_batch(self, messages: list[Serialized]) -> None:
        """Queue one chunk's messages (raises the writer's error, once it has failed)."""
        if self.error is not None:
            raise self.error
        self._queue.put(messages)

    def _run(self) -> None:
        while True:
            batch = self._queue.get()
            if batch is None:
                break
            if self.error is not None:
                continue
            try:
                self.recorder.write_batch(batch)
            except RecorderError as exc:
                self.error = exc
        try:
            self.recorder.close()
        except OSError as exc:
            self.error = self.error or RecorderError(str(exc))

    def close(self, timeout: float = 30.0) -> None:
        """Write what is queued, finish the file, stop the thread."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join(timeout)
        if self.error is not None:
            raise self.error
