"""``gear-vib replay``: publish a recording's bytes on their topics with the original
timing, scaled by a rate (the equivalent of ``ros2 bag play``).

Messages are published as recorded, serialised bytes (no decode, no re-encode), with the
QoS recorded in ``offered_qos_profiles`` unless ``reliable`` overrides it. The schedule is
drift-free: message k is due at wall0 + (log_time_k - log_time_0) / rate. /clock (with
``clock``) carries each message's log_time, which is on the recording's epoch.

The files and the topics asked for are checked before ROS starts: a file that is not
MCAP, or a topic the recording does not hold, is an error before anything is published.
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import yaml
from mcap.records import Message

from gear_vib_node.contract.wire import encode_clock
from gear_vib_node.errors import shorten
from gear_vib_node.recording.reader import (
    RecordingError,
    iter_records,
    open_file,
    recording_files,
    summary_of,
)


def message_class(type_name: str):
    """pkg/msg/Type -> the Python message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _installed(type_name: str):
    """The message class of ``type_name``, or None when its package is not installed."""
    try:
        return message_class(type_name)
    except (ImportError, AttributeError, ValueError):
        return None


def _qos(metadata: dict[str, str], reliable: bool):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    depth, rel = 10, "reliable"
    try:
        prof = (yaml.safe_load(metadata.get("offered_qos_profiles", "")) or [{}])[0]
        depth = int(prof.get("depth") or 10)
        rel = str(prof.get("reliability", "reliable")).lower()
    except (yaml.YAMLError, AttributeError, TypeError, ValueError, IndexError):
        pass
    best_effort = rel in ("best_effort", "2") and not reliable
    return QoSProfile(depth=max(depth, 1), durability=DurabilityPolicy.VOLATILE,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE)


def plan(path: str | Path, topics: Sequence[str] | None
         ) -> tuple[list[Path], dict[str, tuple[str, dict[str, str]]]]:
    """(files, topic -> (type, channel metadata)) of what will be replayed; RecordingError
    for a file that is not a recording or a topic it does not hold."""
    files = recording_files(path)
    found = channels(files)
    if not found:
        raise RecordingError(f"{path}: holds no messages to replay")
    if topics:
        missing = [t for t in topics if t not in found]
        if missing:
            raise RecordingError(f"--topics {shorten(missing[0])}: not in the recording; "
                                 f"allowed: {', '.join(sorted(found))}")
        found = {t: v for t, v in found.items() if t in topics}
    return files, found


def replay(path: str | Path, rate: float = 1.0, loop: bool = False,
           topics: Sequence[str] | None = None, clock: bool = False, reliable: bool = False,
           delay_s: float = 1.0, quiet: bool = False) -> int:
    """Play the recording until its end (or forever with ``loop``); exit code 0."""
    files, found = plan(path, topics)
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("gear_vib_replay")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        pubs = {}
        for topic, (type_name, metadata) in found.items():
            cls = _installed(type_name)
            if cls is None:  # e.g. the audio's foxglove_msgs: recorded for Foxglove only
                if topics:
                    raise RecordingError(f"--topics {topic}: its type {type_name} is not "
                                         "installed here, so it cannot be published")
                if not quiet:
                    print(f"note: {topic} ({type_name}) is not replayed: the type is not "
                          "installed", file=sys.stderr)
                continue
            pubs[topic] = node.create_publisher(cls, topic, _qos(metadata, reliable))
        clock_pub = None
        if clock:
            from rclpy.qos import QoSProfile
            from rosgraph_msgs.msg import Clock

            clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=1))
        if not _wait_for_subscribers(list(pubs.values()), delay_s, stop):
            return 0
        sent = _play(files, pubs, clock_pub, rate, loop, stop)
        _wait_for_acks(list(pubs.values()))
        if not quiet:
            print(f"replayed {sent} messages from {', '.join(map(str, files))}",
                  file=sys.stderr)
        return 0
    finally:
        node.destroy_node()
        rclpy.shutdown()


def _play(files: list[Path], pubs: dict, clock_pub, rate: float, loop: bool,
          stop: threading.Event) -> int:
    sent = 0
    while not stop.is_set():
        wall0 = t0 = None
        for ch, _, rec in iter_records(files, topics=list(pubs)):
            if stop.is_set():
                break
            if not isinstance(rec, Message):
                continue
            if wall0 is None:
                wall0, t0 = time.monotonic(), rec.log_time
            due = wall0 + (rec.log_time - t0) * 1e-9 / rate
            while (wait := due - time.monotonic()) > 0 and not stop.is_set():
                stop.wait(min(wait, 0.05))
            if clock_pub is not None:
                clock_pub.publish(encode_clock(rec.log_time))
            pubs[ch.topic].publish(rec.data)
            sent += 1
        if not loop:
            break
    return sent


def _wait_for_acks(pubs: list, timeout_s: float = 3.0) -> None:
    """Before exiting, let reliable subscribers acknowledge the last messages: a process
    that ends right after publishing loses what is still in flight."""
    from rclpy.duration import Duration

    for p in pubs:
        p.wait_for_all_acked(Duration(seconds=timeout_s))


def _wait_for_subscribers(pubs: list, timeout_s: float, stop: threading.Event) -> bool:
    """Wait until every publisher has matched a subscriber (so that reliable delivery
    covers the first message), at most ``timeout_s``; False if stopped meanwhile."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(p.get_subscription_count() > 0 for p in pubs):
            return not stop.wait(0.2)  # both ends of each match settle
        if stop.wait(0.02):
            return False
    return not stop.is_set()


def channels(files: Sequence[Path]) -> dict[str, tuple[str, dict[str, str]]]:
    """topic -> (type, channel metadata), from each file's summary, or from a scan of its
    records where it has none (a killed writer's). RecordingError for a non-MCAP file."""
    out: dict[str, tuple[str, dict[str, str]]] = {}
    for path in files:
        with open_file(path) as fh:
            summary = summary_of(fh)
        if summary is not None:
            for ch in summary.channels.values():
                out.setdefault(ch.topic, (summary.schemas[ch.schema_id].name,
                                          dict(ch.metadata)))
            continue
        for ch, schema, rec in iter_records([path], truncated=[]):
            if isinstance(rec, Message) and ch.topic not in out:
                out[ch.topic] = (schema.name if schema else "", dict(ch.metadata))
    return out
