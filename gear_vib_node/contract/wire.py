"""ROS 2 wire formats without ROS: CDR for the message types the project publishes and
records, time stamps on the recording epoch, and the serialised message itself.

Everything that writes or reads a recording uses this module, so that ``simulate --out
x.mcap``, ``gear-vib info``, ``recover`` and ``load()`` need neither rclpy nor numba. The
node publishes the very bytes made here (rclpy's ``publish`` takes serialised bytes).

CDR here is XCDR1, little endian (encapsulation header 00 01 00 00), as rmw_fastrtps
writes it: every primitive is aligned to its size, counted from the byte after the
4-byte header; strings are a uint32 length (with the NUL), the bytes and a NUL;
sequences a uint32 count and the elements. Tests hold the encoders to rclpy's
serialiser and to two independent decoders (rosbags, mcap-ros2-support).

Time: a message's stamp and MCAP log_time are ``start_ns + round(t * 1e9)``: the run's
start on the Unix epoch (ns) plus the simulation time t (s) of the sample.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

NS_PER_S = 1_000_000_000
_HEADER_LE = b"\x00\x01\x00\x00"

MULTIARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
RAW_AUDIO_TYPE = "foxglove_msgs/msg/RawAudio"

# diagnostic_msgs/DiagnosticStatus levels
LEVELS = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 3}
LEVEL_NAMES = {v: k for k, v in LEVELS.items()}


class CdrError(ValueError):
    """Bytes that are not the CDR of the expected message type."""


@dataclass(frozen=True)
class Serialized:
    """One message ready to publish or record: topic (relative as in msgs_doc, or
    absolute), ROS type name, CDR bytes, and its time (ns on the recording epoch).

    ``data`` is bytes, or a memoryview of them (multiarray_buffer: the sample streams):
    ``bytes(data)`` for an API that takes bytes alone, at no cost when it is bytes."""

    topic: str
    type: str
    data: bytes | memoryview
    time_ns: int


def time_ns(t: float, start_ns: int = 0) -> int:
    """Simulation time t (s) -> ns on the recording epoch (start_ns at t = 0)."""
    return start_ns + int(round(t * 1e9))


def split_ns(ns: int) -> tuple[int, int]:
    """ns -> (sec, nanosec) of a builtin_interfaces/Time."""
    return ns // NS_PER_S, ns % NS_PER_S


# ---- encoding --------------------------------------------------------------------------
class _Writer:
    """Appends aligned CDR primitives to a buffer."""

    def __init__(self) -> None:
        self.parts: list[bytes] = [_HEADER_LE]
        self.pos = 0  # bytes after the encapsulation header

    def _align(self, n: int) -> None:
        pad = -self.pos % n
        if pad:
            self.parts.append(b"\x00" * pad)
            self.pos += pad

    def raw(self, fmt: str, *values) -> None:
        size = struct.calcsize("<" + fmt)
        self._align(struct.calcsize("<" + fmt[0]))
        self.parts.append(struct.pack("<" + fmt, *values))
        self.pos += size

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.raw("I", len(data))
        self.parts.append(data)
        self.pos += len(data)

    def doubles(self, values: np.ndarray) -> None:
        self.raw("I", values.size)
        self._align(8)
        self.parts.append(values.tobytes())
        self.pos += values.nbytes

    def octets(self, data: bytes) -> None:
        self.raw("I", len(data))
        self.parts.append(data)
        self.pos += len(data)

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def encode_multiarray(dims: Sequence[tuple[str, int, int]], rows: np.ndarray) -> bytes:
    """CDR of a std_msgs/Float64MultiArray: layout dims [(label, size, stride)], data
    offset 0, and the values of ``rows`` in C order."""
    values = np.ascontiguousarray(rows, dtype="<f8")
    # join reads the array's buffer itself: tobytes() would copy the values once more
    return b"".join((_multiarray_head(tuple(map(tuple, dims)), values.size), values.data))


def multiarray_buffer(dims: Sequence[tuple[str, int, int]], count: int
                      ) -> tuple[memoryview, np.ndarray]:
    """A Float64MultiArray's CDR (layout dims, data offset 0) with room for ``count``
    values, and a writable float64 view of that room: what the caller writes into the
    view is the message, with no copy of the values through a table or a join.

    The message is a memoryview: a bytes-like object the recorder, ``b"".join`` and the
    decoders take as they are (rclpy's ``publish`` wants ``bytes(message)``). It starts
    4 bytes into its buffer, so that the values, 4 bytes past an 8-byte boundary of the
    message (its encapsulation header), sit on an 8-byte boundary of the buffer."""
    head = _multiarray_head(tuple(map(tuple, dims)), count)
    pad = -len(head) % 8
    raw = np.empty(pad + len(head) + 8 * count, dtype=np.uint8)
    raw[pad:pad + len(head)] = np.frombuffer(head, dtype=np.uint8)
    return memoryview(raw.data)[pad:], raw[pad + len(head):].view("<f8")


@functools.lru_cache(maxsize=256)
def _multiarray_head(dims: tuple[tuple[str, int, int], ...], count: int) -> bytes:
    """Everything of a Float64MultiArray before its values, up to the 8-byte alignment of
    the first one. A stream's topics repeat the same few layouts chunk after chunk, and
    packing the labels field by field took about a fifth of serialising a chunk."""
    w = _Writer()
    w.raw("I", len(dims))
    for label, size, stride in dims:
        w.string(label)
        w.raw("II", size, stride)
    w.raw("I", 0)  # data_offset
    w.raw("I", count)
    w._align(8)
    return w.bytes()


def encode_clock(ns: int) -> bytes:
    """CDR of a rosgraph_msgs/Clock at ``ns`` (ns on the recording epoch)."""
    w = _Writer()
    w.raw("iI", *split_ns(ns))
    return w.bytes()


def encode_raw_audio(ns: int, pcm: np.ndarray, sample_rate: int, channels: int = 1) -> bytes:
    """CDR of a foxglove_msgs/RawAudio: timestamp ``ns``, ``pcm`` (int16, interleaved)
    as little-endian pcm-s16, the rate (Hz) and the channel count."""
    w = _Writer()
    w.raw("iI", *split_ns(ns))
    w.octets(np.ascontiguousarray(pcm, dtype="<i2").tobytes())
    w.string("pcm-s16")
    w.raw("II", int(sample_rate), int(channels))
    return w.bytes()


@dataclass(frozen=True)
class Status:
    """One diagnostic_msgs/DiagnosticStatus: level name (OK, WARN, ERROR, STALE), name,
    message, hardware id and key-value pairs."""

    level: str
    name: str
    message: str
    hardware_id: str
    values: tuple[tuple[str, str], ...] = ()


def encode_diagnostics(ns: int, statuses: Sequence[Status], frame_id: str = "") -> bytes:
    """CDR of a diagnostic_msgs/DiagnosticArray stamped ``ns``."""
    w = _Writer()
    w.raw("iI", *split_ns(ns))
    w.string(frame_id)
    w.raw("I", len(statuses))
    for s in statuses:
        w.raw("B", LEVELS[s.level])
        w.string(s.name)
        w.string(s.message)
        w.string(s.hardware_id)
        w.raw("I", len(s.values))
        for k, v in s.values:
            w.string(k)
            w.string(v)
    return w.bytes()


# ---- decoding --------------------------------------------------------------------------
class _Reader:
    """Reads aligned CDR primitives (either endianness)."""

    def __init__(self, data: bytes):
        if len(data) < 4:
            raise CdrError("truncated CDR message")
        self.endian = "<" if data[1] & 1 else ">"
        self.buf = memoryview(data)[4:]
        self.pos = 0

    def raw(self, fmt: str):
        self.pos = -(-self.pos // struct.calcsize(fmt[0])) * struct.calcsize(fmt[0])
        try:
            values = struct.unpack_from(self.endian + fmt, self.buf, self.pos)
        except struct.error as exc:
            raise CdrError(f"truncated CDR message ({exc})") from exc
        self.pos += struct.calcsize(self.endian + fmt)
        return values if len(values) > 1 else values[0]

    def string(self) -> str:
        n = self.raw("I")
        if n == 0 or self.pos + n > len(self.buf):
            raise CdrError("truncated CDR string")
        text = bytes(self.buf[self.pos:self.pos + n - 1]).decode(errors="replace")
        self.pos += n
        return text

    def doubles(self) -> np.ndarray:
        count = self.raw("I")
        self.pos = -(-self.pos // 8) * 8
        if self.pos + 8 * count > len(self.buf):
            raise CdrError("truncated CDR array")
        return np.frombuffer(self.buf, dtype=np.dtype(self.endian + "f8"), count=count,
                             offset=self.pos)


def decode_multiarray(data: bytes) -> tuple[list[tuple[str, int, int]], np.ndarray]:
    """CDR Float64MultiArray -> ([(label, size, stride)], data as a read-only view)."""
    r = _Reader(data)
    dims = []
    for _ in range(r.raw("I")):
        label = r.string()
        size, stride = r.raw("II")
        dims.append((label, size, stride))
    r.raw("I")  # data_offset
    return dims, r.doubles()


def decode_raw_audio(data: bytes) -> tuple[int, np.ndarray, str, int, int]:
    """CDR foxglove_msgs/RawAudio -> (timestamp ns, samples (int16 for pcm-s16), format,
    sample rate Hz, channels)."""
    r = _Reader(data)
    sec, nanosec = r.raw("iI")
    n = r.raw("I")
    if r.pos + n > len(r.buf):
        raise CdrError("truncated CDR audio")
    raw = bytes(r.buf[r.pos:r.pos + n])
    r.pos += n
    fmt = r.string()
    rate, channels = r.raw("II")
    samples = np.frombuffer(raw, dtype="<i2") if fmt == "pcm-s16" else np.frombuffer(raw,
                                                                                    "u1")
    return sec * NS_PER_S + nanosec, samples, fmt, rate, channels


def decode_clock(data: bytes) -> int:
    """CDR rosgraph_msgs/Clock -> ns."""
    sec, nanosec = _Reader(data).raw("iI")
    return sec * NS_PER_S + nanosec


def decode_diagnostics(data: bytes) -> tuple[int, list[Status]]:
    """CDR DiagnosticArray -> (stamp ns, statuses)."""
    r = _Reader(data)
    sec, nanosec = r.raw("iI")
    r.string()  # frame_id
    out = []
    for _ in range(r.raw("I")):
        level = r.raw("B")
        name, message, hardware_id = r.string(), r.string(), r.string()
        values = tuple((r.string(), r.string()) for _ in range(r.raw("I")))
        out.append(Status(LEVEL_NAMES.get(level, str(level)), name, message, hardware_id,
                          values))
    return sec * NS_PER_S + nanosec, out
