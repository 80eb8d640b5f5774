"""rosbag2's ``metadata.yaml`` of a bag directory: what the writer keeps of each file and
topic, and the file itself (written while recording, and rebuilt from the files by
``gear-vib recover DIR`` after a hard kill)."""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

METADATA = "metadata.yaml"
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


def qos_yaml(reliability: str, depth: int) -> str:
    """rosbag2's offered_qos_profiles string for one publisher."""
    profile = {"history": "keep_last", "depth": depth, "reliability": reliability,
               "durability": "volatile", "deadline": _INFINITE, "lifespan": _INFINITE,
               "liveliness": "automatic", "liveliness_lease_duration": _INFINITE,
               "avoid_ros_namespace_conventions": False}
    return yaml.safe_dump([profile], sort_keys=False)


@dataclass
class FileStats:
    """One MCAP file of a recording: its path, message span (ns on the recording epoch),
    message counts per topic and payload bytes."""

    path: Path
    start_ns: int = -1
    end_ns: int = -1
    counts: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    payload_bytes: int = 0

    def add(self, topic: str, time_ns: int, size: int) -> None:
        """Count one message."""
        self.counts[topic] += 1
        self.payload_bytes += size
        if self.start_ns < 0 or time_ns < self.start_ns:
            self.start_ns = time_ns
        self.end_ns = max(self.end_ns, time_ns)


class FileTable:
    """The files of a recording as metadata.yaml lists them: per file its span and message
    count, per topic the total, with the names made by ``name_of(i)``.

    A recording of hours splits into hundreds of files. Keeping a FileStats (a Path, a
    dict of topics) per finished file left about 1 kB of small objects per split, each
    allocated between the short-lived messages of its moment; they pinned about 15 kB of
    the allocator's pools per split (the node's memory crept 50 kB a minute). A file here
    is one row of an int64 array, grown by doubling, and the per-topic totals are one
    dict with a fixed set of keys.
    """

    def __init__(self, name_of: Callable[[int], str]):
        self.name_of = name_of
        self.totals: dict[str, int] = defaultdict(int)
        self._rows = np.zeros((16, 3), dtype=np.int64)  # start_ns, end_ns, messages
        self.count = 0

    def add(self, stats: FileStats) -> None:
        """Fold one finished file in."""
        if self.count == len(self._rows):
            self._rows = np.concatenate([self._rows, np.zeros_like(self._rows)])
        self._rows[self.count] = (stats.start_ns, stats.end_ns, sum(stats.counts.values()))
        self.count += 1
        for topic, n in stats.counts.items():
            self.totals[topic] += n

    def array(self) -> np.ndarray:
        """(start_ns, end_ns, messages) per finished file, in order (count x 3, a view);
        -1 for a span that never started."""
        return self._rows[: self.count]


@dataclass(frozen=True)
class TopicMeta:
    """What rosbag2 lists of a topic: type, offered QoS (YAML) and RIHS01 type hash."""

    type: str
    qos: str
    type_hash: str


def bag_info(files: FileTable, topics: dict[str, TopicMeta], custom: dict[str, str],
             current: FileStats | None = None) -> BagInfo:
    """rosbag2's ``rosbag2_bagfile_information`` (version 9, storage mcap) of the finished
    ``files`` and of the one being written (``current``, named ``files.name_of`` of the
    next index)."""
    rows = files.array()
    totals = defaultdict(int, files.totals)
    if current is not None:
        now = np.array([[current.start_ns, current.end_ns, sum(current.counts.values())]])
        rows = np.concatenate([rows, now])
        for t, n in current.counts.items():
            totals[t] += n
    started = rows[rows[:, 0] >= 0]
    start = int(started[:, 0].min()) if len(started) else 0
    end = int(started[:, 1].max()) if len(started) else 0
    head = {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(totals.values()),
        "topics_with_message_count": [
            {"topic_metadata": {
                "name": t, "type": topics[t].type, "serialization_format": "cdr",
                "offered_qos_profiles": topics[t].qos,
                "type_description_hash": topics[t].type_hash},
             "message_count": n} for t, n in sorted(totals.items())],
        "compression_format": "",
        "compression_mode": "",
    }
    tail = {"custom_data": dict(custom), "ros_distro": "jazzy"}
    return BagInfo(head, rows, files.name_of, tail)


@dataclass(frozen=True)
class BagInfo:
    """metadata.yaml's content: the mapping before the file lists (``head``), the files
    (rows of start_ns, end_ns, messages; named by ``name_of``) and the mapping after them
    (``tail``)."""

    head: dict
    rows: np.ndarray
    name_of: Callable[[int], str]
    tail: dict

    def files(self) -> Iterable[tuple[str, int, int, int]]:
        """(name, start_ns >= 0, duration_ns, messages) per file, one at a time (no
        list of them all: see write_metadata)."""
        for i in range(len(self.rows)):
            t0, t1, n = (int(v) for v in self.rows[i])
            yield self.name_of(i), max(t0, 0), max(t1 - t0, 0), n


def write_metadata(bag: Path, info: BagInfo) -> Path:
    """Write ``bag/metadata.yaml`` atomically (a reader never sees half a file).

    PyYAML dumps the head and the tail; the file lists, which grow by one entry per
    split, are written a line at a time (names as JSON strings, which YAML reads as its
    double-quoted scalars). Dumping them through PyYAML built some kB of short-lived
    objects per file on every rewrite (every split and every few seconds), and the
    allocator kept that high-water mark: the recorder's memory grew with the number of
    files of the bag.
    """
    path = bag / METADATA
    tmp = path.with_suffix(".yaml.part")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write("rosbag2_bagfile_information:\n")
        fh.write(_indented(info.head))
        fh.write("  relative_file_paths:\n" if len(info.rows) else
                 "  relative_file_paths: []\n")
        for name, *_ in info.files():
            fh.write(f"  - {json.dumps(name)}\n")
        fh.write("  files:\n" if len(info.rows) else "  files: []\n")
        for name, start, duration, n in info.files():
            fh.write(f"  - path: {json.dumps(name)}\n"
                     f"    starting_time:\n      nanoseconds_since_epoch: {start}\n"
                     f"    duration:\n      nanoseconds: {duration}\n"
                     f"    message_count: {n}\n")
        fh.write(_indented(info.tail))
    tmp.replace(path)
    return path


def _indented(mapping: dict) -> str:
    """A mapping as block YAML, indented under the top-level key."""
    text = yaml.safe_dump(mapping, sort_keys=False)
    return "".join(f"  {line}\n" for line in text.splitlines())


def is_bag(directory: Path) -> bool:
    """A rosbag2-style directory: it holds a metadata.yaml."""
    return (directory / METADATA).is_file()
