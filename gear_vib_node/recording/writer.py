"""MCAP recorder following rosbag2's conventions, with splitting and crash tolerance.

- profile ``ros2``; schemas ``ros2msg`` with their dependencies (schemas.py); messages
  ``cdr``, the very bytes that were published;
- channel metadata ``offered_qos_profiles`` (rosbag2's YAML) and ``topic_type_hash``
  (RIHS01, as rosbag2's MCAP plugin writes it);
- one metadata record ``gear_vib_node`` per file: resolved parameters (JSON), package
  version, model variant, sample rate, the time epoch (``start_time_ns``: the Unix time
  of t = 0), so every file describes itself; and, when the file is finished, one
  ``gear_vib_condition``: every change of the condition topic in it (condition.py);
- log_time = publish_time = the message's time on the recording epoch: the run's start
  (Unix ns) plus the simulation time of the chunk's first sample (wire.time_ns);
- chunked, compressed (zstd by default, lz4 or none) where it pays: the topics that
  compression shrinks by less than ``record.compress_min_saving`` go into uncompressed
  chunks (mcapfile.py); split by size and/or simulated duration at chunk boundaries,
  sequential names ``<name>_<i>.mcap``;
- every MCAP chunk goes to the OS as it completes (mcapfile.py: the messages' bytes by
  reference, with no copy through Python buffers), so a killed writer leaves every
  completed chunk readable, and written pages leave the page cache a window behind
  (pagecache.py); a directory target also gets a rosbag2
  ``metadata.yaml``, rewritten at every split, every METADATA_PERIOD_S while recording
  and at the end (``gear-vib recover DIR`` rewrites it from the files after a kill);
- a free-disk guard: once less than ``min_free_bytes`` is left on the target's disk the
  recorder finishes the file cleanly and refuses more (RecorderError, with the reason).

Targets: a path ending in ``.mcap`` is one file ``x.mcap``, and when it splits, the
later parts are ``x_1.mcap``, ``x_2.mcap``, ... (the loader reads them as one). Any other
path is a rosbag2-style directory holding ``<dirname>_<i>.mcap`` and ``metadata.yaml``.

Splitting bounds memory, not only file sizes: the MCAP writer keeps an index entry for
every chunk of the current file until it writes the summary at its end (about 30 kB per
simulated second at the defaults), so ``record.split_size_mb`` (500 MB by default) keeps
a long recording's memory flat.
"""

from __future__ import annotations

import shutil
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from gear_vib_node.config.keys.run import COMPRESSION_NAMES
from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.audio import AUDIO_META, audio_record
from gear_vib_node.contract.wire import Serialized
from gear_vib_node.errors import RecorderError
from gear_vib_node.host.paths import existing_folder
from gear_vib_node.host.threads import name_this_thread
from gear_vib_node.recording.bag import (
    FileStats,
    FileTable,
    TopicMeta,
    bag_info,
    qos_yaml,
    write_metadata,
)
from gear_vib_node.recording.condition import CONDITION_META, ConditionLog
from gear_vib_node.recording.mcapfile import McapFileWriter
from gear_vib_node.recording.reader import META_NAME
from gear_vib_node.recording.schemas import message_definition, type_hash

LIBRARY = "gear_vib_node"
METADATA_PERIOD_S = 5.0  # wall seconds between rewrites of a bag's metadata.yaml
DISK_CHECK_BYTES = 8 << 20  # payload between two looks at the free disk space
RECORDER_THREAD = "gvn-recorder"  # the background writer's name in the OS (osthreads.py)


@dataclass(frozen=True)
class RecordOptions:
    """How to write: compression (and the least saving, a fraction, for which a topic is
    compressed), chunk size (bytes), splitting (0 = never)."""

    compression: str = "zstd"
    zstd_level: int = -5
    chunk_size: int = 256 * 1024
    split_size_bytes: int = 0
    split_duration_s: float = 0.0
    min_free_bytes: int = 0
    min_saving: float = 0.1

    @classmethod
    def of(cls, params) -> RecordOptions:
        """From the record.* parameters."""
        return cls(params["record.compression"], int(params["record.zstd_level"]),
                   int(params["record.chunk_size"]),
                   int(params["record.split_size_mb"] * 1e6),
                   float(params["record.split_duration_s"]),
                   int(params["record.min_free_mb"] * 1e6),
                   float(params["record.compress_min_saving"]))


class McapRecorder:
    """Writes batches of serialised messages (one batch per chunk) to MCAP files."""

    def __init__(self, target: str | Path, options: RecordOptions, meta: RunMeta,
                 qos: dict[str, tuple[str, int]]):
        self.target = Path(target)
        self.options = options
        self.meta = meta
        self.qos = qos
        self.is_bag = self.target.suffix.lower() != ".mcap"
        self.files = FileTable(self._name_of)  # the finished ones
        self.current: FileStats | None = None  # the file being written
        self.topics: dict[str, TopicMeta] = {}
        self._writer: McapFileWriter | None = None
        self._fh: IO[bytes] | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._condition = ConditionLog()
        self.bytes_written = 0
        self._unchecked_bytes = DISK_CHECK_BYTES  # look at the disk before the first write
        self._metadata_due = time.monotonic() + METADATA_PERIOD_S
        self._custom = {"gear_vib_node.version": meta.version,  # metadata.yaml's custom_data
                        "gear_vib_node.model_kind": meta.model_kind,
                        "gear_vib_node.start_time": meta.start_iso}
        if options.compression not in COMPRESSION_NAMES:
            raise RecorderError(f"record.compression: {options.compression!r}; allowed: "
                                f"{', '.join(COMPRESSION_NAMES)}")
        self._check_disk(self.target / "x" if self.is_bag else self.target)
        self._open_next()

    # ---- files ---------------------------------------------------------------------
    def _name_of(self, i: int) -> str:
        """The name of the i-th file of the recording (0 first). A plain string: a Path
        per file and metadata rewrite would intern every name, churning the
        interpreter's table of interned strings as the bag grows."""
        if self.is_bag:
            return f"{self.target.name}_{i}.mcap"
        return self.target.name if i == 0 else f"{self.target.stem}_{i}.mcap"

    def _path_of(self, i: int) -> Path:
        """The i-th file of the recording (0 first)."""
        return (self.target if self.is_bag else self.target.parent) / self._name_of(i)

    def _open_next(self) -> None:
        path = self._path_of(self.files.count)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            # unbuffered: the writer hands its chunks to the kernel itself
            self._fh = open(path, "wb", buffering=0)  # noqa: SIM115 - lives across writes
        except OSError as exc:
            raise RecorderError(f"cannot record to {path}: {exc.strerror or exc}") from exc
        self._writer = McapFileWriter(self._fh, self.options.chunk_size,
                                      self.options.compression, self.options.zstd_level,
                                      self.options.min_saving)
        self._writer.start(profile="ros2", library=f"{LIBRARY} {self.meta.version}")
        self._writer.add_metadata(META_NAME, self.meta.record())
        audio = audio_record(Params.from_json(self.meta.params_json))
        if audio:
            self._writer.add_metadata(AUDIO_META, audio)
        self._schemas.clear()
        self._channels.clear()
        self._condition = ConditionLog()
        self.current = FileStats(path)
        self._write_bag_metadata()

    def _finish_file(self) -> None:
        if self._writer is None:
            return
        try:
            self._writer.add_metadata(CONDITION_META, self._condition.record())
            self._writer.finish()
            self._fh.close()
        finally:
            self.bytes_written += self.current.path.stat().st_size
            self.files.add(self.current)
            self.current = None
            self._writer = None
            self._fh = None

    def _channel(self, topic: str, type_name: str) -> int:
        cid = self._channels.get(topic)
        if cid is not None:
            return cid
        meta = self.topics.get(topic)
        if meta is None:  # once per recording: a new one per file would churn memory
            meta = self.topics[topic] = TopicMeta(
                type_name, qos_yaml(*self.qos.get(topic, ("reliable", 10))),
                type_hash(type_name))
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(type_name, "ros2msg",
                                               message_definition(type_name).encode())
            self._schemas[type_name] = sid
        cid = self._writer.register_channel(topic, "cdr", sid, {
            "offered_qos_profiles": meta.qos, "topic_type_hash": meta.type_hash})
        self._channels[topic] = cid
        return cid

    # ---- writing -------------------------------------------------------------------
    def write_batch(self, messages: list[Serialized]) -> None:
        """Write one chunk's messages (absolute topic names), splitting first if due."""
        if self._writer is None:
            raise RecorderError(f"{self.target}: recorder is closed")
        if messages and self._split_due(messages[0].time_ns):
            self._finish_file()
            self._open_next()
        stats = self.current
        self._guard_disk(sum(len(m.data) for m in messages))
        try:
            ids = [self._channel(m.topic, m.type) for m in messages]
            packed = [self._writer.packs(cid, m.data) for cid, m in zip(ids, messages, strict=True)]
            # the compressed kind first, in order: one chunk kind after the other, so
            # that no chunk of this batch spans a chunk of the next
            for i in sorted(range(len(messages)), key=lambda i: not packed[i]):
                m = messages[i]
                self._writer.add_message(ids[i], log_time=m.time_ns, data=m.data,
                                         publish_time=m.time_ns,
                                         sequence=stats.counts[m.topic], packed=packed[i])
                stats.add(m.topic, m.time_ns, len(m.data))
                if m.topic.endswith("/condition"):
                    self._condition.observe(m)
        except OSError as exc:
            raise RecorderError(f"writing {stats.path} failed: {exc.strerror or exc}") from exc
        if time.monotonic() >= self._metadata_due:
            self._metadata_due = time.monotonic() + METADATA_PERIOD_S
            self._write_bag_metadata()

    def _guard_disk(self, incoming: int) -> None:
        """Finish cleanly, and refuse, once the disk is nearly full (looked at every
        DISK_CHECK_BYTES of payload: statvfs is cheap, but not free)."""
        self._unchecked_bytes += incoming
        if self.options.min_free_bytes <= 0 or self._unchecked_bytes < DISK_CHECK_BYTES:
            return
        self._unchecked_bytes = 0
        try:
            self._check_disk(self.current.path)
        except RecorderError:
            self.close()
            raise

    def _check_disk(self, path: Path) -> None:
        """Refuse when the disk of ``path`` (a file to be written) is nearly full."""
        if self.options.min_free_bytes <= 0:
            return
        free = shutil.disk_usage(existing_folder(path)).free
        if free < self.options.min_free_bytes:
            raise RecorderError(
                f"{path.parent}: only {free / 1e6:.0f} MB free on its disk, below "
                f"record.min_free_mb = {self.options.min_free_bytes / 1e6:g} MB; recording "
                "stopped (everything written so far is kept)")

    def _split_due(self, t_ns: int) -> bool:
        stats = self.current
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
        write_metadata(self.target, bag_info(self.files, self.topics, self._custom,
                                             self.current))


class BackgroundRecorder:
    """A McapRecorder fed through a queue by its own thread, so that compressing and
    writing never delays the caller (the node's publish thread and its deadlines).

    The queue is bounded (``max_batches``); when the disk cannot keep up the caller waits
    rather than dropping data. A failure is kept and reported by ``error``; later batches
    are discarded, and the file is finished cleanly so nothing already written is lost.

    A caller with no deadline to keep (a stream at factor 0) writes ``inline``: in its own
    thread, after what is queued. On two cores, where the solver holds one, a recorder
    thread beside the publishing one only takes turns with it on the other core, handing
    the interpreter lock and the chunk's bytes across at every turn: writing inline took
    the node at factor 0 from 15.8x to 17.6x (recording at the defaults, alternating).
    """

    def __init__(self, recorder: McapRecorder, max_batches: int = 256):
        import queue

        self.recorder = recorder
        self.error: RecorderError | None = None
        self._lock = threading.Lock()  # one writer at a time: the thread or a caller
        self._queue: queue.Queue[list[Serialized] | None] = queue.Queue(max_batches)
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()

    @property
    def target(self) -> Path:
        return self.recorder.target

    def write_batch(self, messages: list[Serialized], inline: bool = False) -> None:
        """Queue one chunk's messages, or with ``inline`` write them now, after what is
        queued (raises the writer's error, once it has failed)."""
        if self.error is not None:
            raise self.error
        if not inline:
            self._queue.put(messages)
            return
        self._queue.join()  # the queued batches first: the file stays in order
        self._write(messages)
        if self.error is not None:
            raise self.error

    def _write(self, batch: list[Serialized]) -> None:
        with self._lock:
            if self.error is not None:
                return
            try:
                self.recorder.write_batch(batch)
            except RecorderError as exc:
                self.error = exc

    def _run(self) -> None:
        name_this_thread(RECORDER_THREAD)
        while True:
            batch = self._queue.get()
            try:
                if batch is None:
                    break
                self._write(batch)
            finally:
                self._queue.task_done()
        try:
            with self._lock:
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
