"""``gear-vib replay``: publish a recording's bytes on their topics with the original
timing, scaled by a rate (the equivalent of ``ros2 bag play``). rclpy lives here.

Messages are published as recorded, serialised bytes (no decode, no re-encode), with the
QoS recorded in ``offered_qos_profiles`` unless ``reliable`` overrides it. The schedule is
drift-free: message k is due at wall0 + (log_time_k - log_time_0) / rate.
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

from gear_vib_node.recording.reader import iter_records, recording_files


def message_class(type_name: str):
    """pkg/msg/Type -> the Python message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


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


def replay(path: str | Path, rate: float = 1.0, loop: bool = False,
           topics: Sequence[str] | None = None, clock: bool = False, reliable: bool = False,
           delay_s: float = 1.0, quiet: bool = False) -> int:
    """Play the recording until its end (or forever with ``loop``); exit code 0."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    files = recording_files(path)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("gear_vib_replay")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    pubs = {}
    clock_pub = None
    if clock:
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock

        clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=1))
    sent = 0
    try:
        for topic, (type_name, metadata) in channels(files).items():
            if not topics or topic in topics:
                pubs[topic] = node.create_publisher(message_class(type_name), topic,
                                                    _qos(metadata, reliable))
        if not _wait_for_subscribers(list(pubs.values()), delay_s, stop):
            return 0
        while not stop.is_set():
            wall0 = t0 = None
            for ch, schema, rec in iter_records(files):
                if stop.is_set():
                    break
                if not isinstance(rec, Message) or ch is None or schema is None:
                    continue
                if topics and ch.topic not in topics:
                    continue
                pub = pubs[ch.topic]
                if wall0 is None:
                    wall0, t0 = time.monotonic(), rec.log_time
                due = wall0 + (rec.log_time - t0) * 1e-9 / rate
                while (wait := due - time.monotonic()) > 0 and not stop.is_set():
                    stop.wait(min(wait, 0.05))
                if clock_pub is not None:
                    clock_pub.publish(_clock(rec.log_time))
                pub.publish(rec.data)
                sent += 1
            if not loop:
                break
        _wait_for_acks(list(pubs.values()))
        return 0
    finally:
        if not quiet:
            print(f"replayed {sent} messages from {', '.join(map(str, files))}",
                  file=sys.stderr)
        node.destroy_node()
        rclpy.shutdown()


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
    """topic -> (type, channel metadata), from each file's summary, or by a scan of the
    records where a file has none (a killed writer's)."""
    from mcap.reader import make_reader
    from mcap.records import Channel, Schema
    from mcap.stream_reader import StreamReader

    out: dict[str, tuple[str, dict[str, str]]] = {}
    for path in files:
        with open(path, "rb") as fh:
            summary = None
            try:
                summary = make_reader(fh).get_summary()
            except Exception:  # no or damaged summary: scan instead
                summary = None
            if summary is not None:
                for ch in summary.channels.values():
                    out.setdefault(ch.topic, (summary.schemas[ch.schema_id].name,
                                              dict(ch.metadata)))
                continue
            fh.seek(0)
            schemas: dict[int, str] = {}
            try:
                for rec in StreamReader(fh, record_size_limit=2**31).records:
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec.name
                    elif isinstance(rec, Channel):
                        out.setdefault(rec.topic, (schemas.get(rec.schema_id, ""),
                                                   dict(rec.metadata)))
            except Exception:  # the torn tail of a killed writer's file
                pass
    return out


def _clock(t_ns: int):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    return Clock(clock=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))
