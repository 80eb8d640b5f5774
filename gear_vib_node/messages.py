"""The ROS messages of a run, built from chunks and serialised once (CDR).

The node publishes these bytes and the MCAP recorder writes the very same bytes, so a
recording holds exactly what subscribers received. The sample streams and spectra are
encoded straight from numpy (``encode_multiarray``, checked against rclpy's serialiser);
the other types go through rclpy.serialization; ``simulate --out x.mcap`` builds them
the same way with no ROS graph (serialisation needs the message packages, not a context).
"""

from __future__ import annotations

import array
import struct
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from gear_vib_node.layouts import TopicSpec, column_indices, layout_dims, load_topics
from gear_vib_node.params import Params
from gear_vib_node.simulation import Chunk
from gear_vib_node.spectra import SpectrumBuffer

DIAG_NAME = "gear_vib_node: simulation"
_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
           "ERROR": DiagnosticStatus.ERROR}


@dataclass(frozen=True)
class Serialized:
    """One message ready to publish or record: topic (relative as in msgs_doc, or
    absolute), ROS type name, CDR bytes, and its time on the simulation epoch (ns)."""

    topic: str
    type: str
    data: bytes
    time_ns: int


def multiarray(spec: TopicSpec, rows: np.ndarray) -> Float64MultiArray:
    """A Float64MultiArray with the documented row-major layout."""
    msg = Float64MultiArray()
    for d in layout_dims(spec, rows.shape[0]):
        msg.layout.dim.append(MultiArrayDimension(label=d.label, size=d.size,
                                                  stride=d.stride))
    msg.layout.data_offset = 0
    msg.data = array.array("d", np.ascontiguousarray(rows, dtype=np.float64).tobytes())
    return msg


def encode_multiarray(spec: TopicSpec, rows: np.ndarray) -> bytes:
    """CDR (little endian, XCDR1 as rmw_fastrtps writes) of the documented
    Float64MultiArray, straight from numpy.

    The same bytes as ``serialize_message(multiarray(spec, rows))``, less the copies
    through array.array and the message object (a test holds the two equal, and rclpy,
    rosbags and mcap-ros2-support decode them): the sample streams are most of what the
    node publishes and records, so this is the cheap path for them.
    """
    rows = np.ascontiguousarray(rows, dtype="<f8")
    parts = [b"\x00\x01\x00\x00", struct.pack("<I", 2)]
    pos = 4  # bytes after the encapsulation header, for alignment
    for d in layout_dims(spec, rows.shape[0]):
        label = d.label.encode() + b"\x00"
        pad = -(pos + 4 + len(label)) % 4
        parts += [struct.pack("<I", len(label)), label, b"\x00" * pad,
                  struct.pack("<II", d.size, d.stride)]
        pos += 4 + len(label) + pad + 8
    parts.append(struct.pack("<II", 0, rows.size))  # data_offset, sequence length
    pos += 8
    parts.append(b"\x00" * (-pos % 8))
    parts.append(rows.tobytes())
    return b"".join(parts)


def sim_time_msg(t: float) -> Time:
    """A builtin_interfaces/Time on the simulation epoch (s since the run's start)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_ns(t: float) -> int:
    """Seconds of simulation time -> integer nanoseconds (the MCAP log_time)."""
    return int(round(t * 1e9))


class StreamMessages:
    """Turns chunks into the serialised messages of every topic in msgs_doc."""

    def __init__(self, params: Params, fs: float):
        self.topics = load_topics()
        self.fs = fs
        self._columns = {name: column_indices(spec) for name, spec in self.topics.items()
                         if spec.kind == "samples"}
        spec = self.topics["spectrum"]
        self._spectrum_cols = column_indices(
            TopicSpec("spectrum_source", "", "samples", "", "", spec.channels[1:]))
        self._spectrum = SpectrumBuffer(params["spectrum.length"], len(spec.channels) - 1, fs)
        self._every = int(params["spectrum.every_chunks"])
        self._chunks = 0

    def chunk(self, chunk: Chunk) -> list[Serialized]:
        """Every sample stream of one chunk, and the spectrum when one is due.

        Messages carry the time of the chunk's first sample (the spectrum: of the last
        sample in its window).
        """
        table = np.column_stack([chunk.t, chunk.values])
        t0 = time_ns(float(chunk.t[0]))
        out = [Serialized(name, self.topics[name].type,
                          encode_multiarray(self.topics[name], table[:, cols]), t0)
               for name, cols in self._columns.items()]
        self._spectrum.push(table[:, self._spectrum_cols])
        self._chunks += 1
        if self._spectrum.ready and self._chunks % self._every == 0:
            spec = self.topics["spectrum"]
            out.append(Serialized("spectrum", spec.type,
                                  encode_multiarray(spec, self._spectrum.spectrum()),
                                  time_ns(float(chunk.t[-1]))))
        return out

    @staticmethod
    def clock(t_end: float) -> Serialized:
        """/clock at simulation time t_end (s)."""
        return Serialized("/clock", "rosgraph_msgs/msg/Clock",
                          serialize_message(Clock(clock=sim_time_msg(t_end))), time_ns(t_end))


def diagnostics(values: dict[str, str], level: str, message: str, hardware_id: str,
                t_sim: float) -> Serialized:
    """/diagnostics with one status named DIAG_NAME, stamped with simulation time."""
    status = DiagnosticStatus(level=_LEVELS[level], name=DIAG_NAME, message=message,
                              hardware_id=hardware_id,
                              values=[KeyValue(key=k, value=v) for k, v in values.items()])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = sim_time_msg(t_sim)
    return Serialized("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                      serialize_message(msg), time_ns(t_sim))
