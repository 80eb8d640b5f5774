"""The ROS 2 node: streams the simulation in real-time-scaled chunks. rclpy lives here only.

Threads:
- the executor (main thread) serves parameters, /diagnostics and the status line;
- the *compute* thread steps the model chunk by chunk, up to ``node.queue_chunks`` ahead
  (the compiled solver releases the GIL, so computing and publishing overlap);
- the *publish* thread takes each chunk at its deadline (pacing.Pacer: drift-free) and
  publishes every topic of msgs_doc/topics.yaml, then the spectrum and /clock.

A chunk not ready by its deadline is an overrun: counted, reported in /diagnostics and the
status line, and published at once; later deadlines stay on the original schedule.
Live parameter updates are validated by the schema (a bad one is rejected with the
schema's reason, and streaming goes on) and applied by the compute thread between chunks.
"""

from __future__ import annotations

import queue
import signal
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from gear_vib_node.layouts import load_topics
from gear_vib_node.messages import Serialized, StreamMessages, diagnostics
from gear_vib_node.pacing import Pacer, PacingStats
from gear_vib_node.params import SCHEMA, Param, ParamError, Params
from gear_vib_node.runmeta import RunMeta
from gear_vib_node.simulation import Chunk, Simulation

NODE_NAME = "gear_vib_node"
_MSG_TYPES = {"std_msgs/msg/Float64MultiArray": Float64MultiArray,
              "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
              "rosgraph_msgs/msg/Clock": Clock}

_ROS_TYPES = {
    "float": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "bool": ParameterType.PARAMETER_BOOL,
    "str": ParameterType.PARAMETER_STRING,
    "float_list": ParameterType.PARAMETER_DOUBLE_ARRAY,
}
_PARAM_TYPES = {
    "float": Parameter.Type.DOUBLE,
    "int": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "str": Parameter.Type.STRING,
    "float_list": Parameter.Type.DOUBLE_ARRAY,
}


def descriptor(spec: Param) -> ParameterDescriptor:
    """The ROS descriptor of a schema key: type, description with unit and range, bounds
    (closed; open ends are enforced by the schema's own check), read-only unless live."""
    text = f"{spec.description} Unit: {spec.unit}. Allowed: {spec.range_text()}."
    d = ParameterDescriptor(name=spec.key, type=_ROS_TYPES[spec.type], description=text,
                            read_only=not spec.live)
    if spec.type == "float" and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    elif spec.type == "int" and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                        step=1)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    return d


def qos_profile(params: Params, key: str) -> QoSProfile:
    """The QoS of a topic from its qos.<key>.* parameters (volatile, keep last)."""
    reliable = params[f"qos.{key}.reliability"] == "reliable"
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(params[f"qos.{key}.depth"]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE)


@dataclass
class Computed:
    """A chunk and what it cost."""

    chunk: Chunk
    compute_s: float
    factor: float


class GearVibNode(Node):
    """Streams the gear model; see the module docstring."""

    def __init__(self, overrides: dict[str, Any] | None = None, preset: str | None = None,
                 files: Sequence[str] = (), node_name: str = NODE_NAME, **node_kwargs: Any):
        super().__init__(node_name, **node_kwargs)
        self.params = self._declare_schema(preset, files, overrides or {})
        self.topics = load_topics()
        self._pending: Params | None = None
        self._pending_lock = threading.Lock()
        self._stop = threading.Event()
        self._queue: queue.Queue[Computed] = queue.Queue(maxsize=self.params["node.queue_chunks"])
        self.stats = PacingStats()
        self.errors = 0
        self.last_error = ""
        self._sim_time = 0.0
        self._period_wall = time.monotonic()
        self._period_sim = 0.0
        self._solver = {"steps": 0, "rejected": 0}
        self._record_lock = threading.Lock()
        self._overruns_reported = 0  # what the last diagnostics said, for WARN/ERROR
        self._errors_reported = 0
        self._status_last = (time.monotonic(), 0.0)  # (wall, sim) of the last status line
        self.sim = Simulation(self.params)
        self._messages = StreamMessages(self.params, self.sim.fs)
        self._pubs = {
            name: self.create_publisher(_MSG_TYPES[spec.type], name,
                                        qos_profile(self.params, spec.qos_key))
            for name, spec in self.topics.items() if spec.kind != "clock"}
        if self.params["node.publish_clock"]:
            self._pubs["/clock"] = self.create_publisher(Clock, "/clock", QoSProfile(depth=1))
        self.recorder = None
        if self.params["record.enabled"]:
            self._start_recorder()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_timer(self.params["diagnostics.period_s"], self._publish_diagnostics)
        if self.params["node.status_period_s"] > 0:
            self.create_timer(self.params["node.status_period_s"], self._print_status)
        self._pacer = Pacer(self.params["realtime.factor"])
        self._threads = [threading.Thread(target=self._compute_loop, name="compute",
                                          daemon=True),
                         threading.Thread(target=self._publish_loop, name="publish",
                                          daemon=True)]

    # ---- parameters ------------------------------------------------------------------
    def _declare_schema(self, preset: str | None, files: Sequence[str],
                        cli_overrides: dict[str, Any]) -> Params:
        """Declare every schema key. Precedence: schema defaults < preset < our
        ``--params-file`` files < ROS overrides (``--ros-args -p`` / ``--params-file``)
        < ``--set``."""
        ros_overrides = {name: p.value for name, p in self._parameter_overrides.items()}
        unknown = sorted(set(ros_overrides) - set(SCHEMA) - {"use_sim_time"})
        if unknown:
            from gear_vib_node.params import suggest

            raise ParamError(f"unknown parameter {unknown[0]!r}.{suggest(unknown[0])}")
        merged = Params.resolve(preset, files, {**ros_overrides, **cli_overrides})
        for key, spec in SCHEMA.items():
            value = merged[key]
            if spec.type == "float_list" and not value:
                # an empty list would be typed as a byte array: declare the type, no value
                self.declare_parameter(key, Parameter.Type.DOUBLE_ARRAY, descriptor(spec),
                                       ignore_override=True)
            else:
                self.declare_parameter(key, value, descriptor(spec), ignore_override=True)
        return merged

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        """Validate an update with the schema; queue it for the compute thread."""
        updates = {}
        for p in changes:
            spec = SCHEMA.get(p.name)
            if spec is None:
                continue  # rclpy's own (use_sim_time, ...)
            if not spec.live:
                return SetParametersResult(successful=False,
                                           reason=f"{p.name} is read-only while streaming")
            updates[p.name] = [] if p.value is None else p.value
        if not updates:
            return SetParametersResult(successful=True)
        with self._pending_lock:
            base = self._pending or self.params
            try:
                new = base.updated(updates)
            except ParamError as exc:
                self.get_logger().warning(f"rejected parameter update: {exc}")
                return SetParametersResult(successful=False, reason=str(exc))
            self._pending = new
        return SetParametersResult(successful=True)

    def _take_pending(self) -> Params | None:
        with self._pending_lock:
            new, self._pending = self._pending, None
        return new

    # ---- threads -----------------------------------------------------------------
    def start(self) -> None:
        """Start computing and publishing.

        The interpreter's switch interval drops from 5 ms to 0.5 ms: when the publish
        thread wakes for a deadline while the compute thread runs Python code, it gets
        the GIL within 0.5 ms instead of 5 ms (the p99 publication jitter).
        """
        sys.setswitchinterval(5e-4)
        self._pacer.anchor(self.sim.t_next)
        self._period_sim = self.sim.t_next
        self._period_wall = time.monotonic()
        self._status_last = (self._period_wall, self._period_sim)
        for t in self._threads:
            t.start()

    def request_stop(self) -> None:
        """Ask both threads to finish the chunk in hand and stop."""
        self._stop.set()

    @property
    def stopped(self) -> bool:
        """True once stop was requested and both threads have finished."""
        return self._stop.is_set() and not any(t.is_alive() for t in self._threads)

    def join(self, timeout: float = 10.0) -> None:
        """Wait for both threads, then finish the recording cleanly."""
        for t in self._threads:
            t.join(timeout)
        if not any(t.is_alive() for t in self._threads):
            self.stop_recording()

    def _compute_loop(self) -> None:
        per_chunk = max(1, int(round(self.params["output.chunk_s"] * self.sim.fs)))
        factor = self.params["realtime.factor"]
        while not self._stop.is_set():
            new = self._take_pending()
            if new is not None:
                self.sim.update(new)
                self.params = new
                factor = new["realtime.factor"]
            t0 = time.perf_counter()
            try:
                chunk = self.sim.run_samples(per_chunk)
            except RuntimeError as exc:
                self._record_error(f"solver: {exc}; restarting from equilibrium")
                self.sim.restart()
                continue
            item = Computed(chunk, time.perf_counter() - t0, factor)
            while not self._stop.is_set():
                try:
                    self._queue.put(item, timeout=0.1)
                    break
                except queue.Full:
                    continue

    def _publish_loop(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=0.1)
            except queue.Empty:
                if self._stop.is_set():
                    return
                continue
            chunk = item.chunk
            t_end = (chunk.first_index + len(chunk)) / self.sim.fs
            if item.factor != self._pacer.factor:
                self._pacer.set_factor(item.factor, chunk.first_index / self.sim.fs)
            deadline = self._pacer.deadline(t_end)
            ready_late = deadline is not None and time.monotonic() > deadline + 0.002
            if not self._stop.is_set():
                self._pacer.wait_until(deadline, self._stop)
            # lateness is taken as publication starts: the jitter a subscriber sees
            lateness = None if deadline is None else time.monotonic() - deadline
            self.publish_chunk(chunk)
            self.stats.record(lateness, item.compute_s, ready_late)
            if self._stop.is_set():
                return  # the chunk in hand is out; stop

    # ---- publishing -----------------------------------------------------------------
    def publish_chunk(self, chunk: Chunk) -> None:
        """Every data topic (and /clock) for one chunk: serialised once, published, and
        recorded as the same bytes."""
        batch = self._messages.chunk(chunk)
        t_end = (chunk.first_index + len(chunk)) / self.sim.fs
        if "/clock" in self._pubs:
            batch.append(StreamMessages.clock(t_end))
        self._emit(batch)
        self._sim_time = t_end
        self._solver = self.sim.solver_stats()

    def _emit(self, batch: list[Serialized]) -> None:
        """Publish serialised messages and hand them to the recorder."""
        resolved = []
        for m in batch:
            pub = self._pubs[m.topic]
            pub.publish(m.data)
            resolved.append(Serialized(pub.topic_name, m.type, m.data, m.time_ns))
        with self._record_lock:
            if self.recorder is None:
                return
            from gear_vib_node.recording.writer import RecorderError

            try:
                self.recorder.write_batch(resolved)
            except RecorderError as exc:
                self._record_error(f"recording stopped: {exc}")
                self._close_recorder()

    def flush_publishers(self, timeout_s: float = 1.0) -> None:
        """Let reliable subscribers acknowledge the last chunk before the process ends."""
        from rclpy.duration import Duration

        for pub in self._pubs.values():
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    @property
    def published(self) -> list[str]:
        """Names of the topics this node publishes, resolved."""
        return [p.topic_name for p in self._pubs.values()]

    # ---- recording -------------------------------------------------------------------
    def _start_recorder(self) -> None:
        """Open the MCAP recorder; on failure report it and stream on without it."""
        from gear_vib_node.outlets import topic_qos
        from gear_vib_node.recording.writer import (
            BackgroundRecorder,
            McapRecorder,
            RecorderError,
            RecordOptions,
        )

        target = recording_target(self.params["record.path"])
        try:
            self.recorder = BackgroundRecorder(McapRecorder(
                target, RecordOptions.of(self.params), RunMeta.of(self.params),
                topic_qos(self.params, self.get_namespace()), self.sim.fs))
            self.get_logger().info(f"recording to {target}")
        except (RecorderError, OSError) as exc:
            self._record_error(f"recording disabled: {exc}")
            self.recorder = None

    def _close_recorder(self) -> None:
        rec, self.recorder = self.recorder, None
        if rec is not None:
            try:
                rec.close()
            except OSError as exc:
                self._record_error(f"closing the recording failed: {exc}")

    def stop_recording(self) -> None:
        """Finish the recording cleanly (summary, index, metadata)."""
        with self._record_lock:
            self._close_recorder()

    def _record_error(self, text: str) -> None:
        self.errors += 1
        self.last_error = text
        self.get_logger().error(text)

    def diagnostics_values(self) -> dict[str, str]:
        """The /diagnostics key-values (msgs_doc keys), as of now."""
        now = time.monotonic()
        wall = now - self._period_wall
        sim = self._sim_time - self._period_sim
        self._period_wall, self._period_sim = now, self._sim_time
        period = self.stats.period()
        p50, p99 = self.stats.jitter_ms()
        return {
            "sim_time_s": f"{self._sim_time:.6f}",
            "realtime_factor_target": f"{self._pacer.factor:g}",
            "realtime_factor_achieved": f"{sim / wall if wall > 0 else 0.0:.3f}",
            "chunks_published": str(self.stats.chunks),
            "compute_ms_mean": f"{period['compute_ms_mean']:.3f}",
            "compute_ms_max": f"{period['compute_ms_max']:.3f}",
            "publish_lag_ms_max": f"{period['publish_lag_ms_max']:.3f}",
            "publish_jitter_ms_p50": f"{p50:.3f}",
            "publish_jitter_ms_p99": f"{p99:.3f}",
            "overruns": str(self.stats.overruns),
            "solver_steps": str(self._solver["steps"]),
            "solver_rejected": str(self._solver["rejected"]),
            "errors": str(self.errors),
            "last_error": self.last_error,
        }

    def _publish_diagnostics(self) -> None:
        values = self.diagnostics_values()
        overruns_now = self.stats.overruns
        level, message = "OK", "streaming"
        if overruns_now > self._overruns_reported:
            level, message = "WARN", "chunks overran their deadline"
        if self.errors > self._errors_reported:
            level, message = "ERROR", self.last_error
        self._overruns_reported, self._errors_reported = overruns_now, self.errors
        self._emit([diagnostics(values, level, message, self.get_fully_qualified_name(),
                                self._sim_time)])

    def status_line(self) -> str:
        """One line: simulated time, achieved factor, chunks, overruns, errors."""
        now = time.monotonic()
        last = self._status_last
        wall, sim = now - last[0], self._sim_time - last[1]
        self._status_last = (now, self._sim_time)
        achieved = sim / wall if wall > 0 else 0.0
        return (f"[{self.get_name()}] t_sim {self._sim_time:10.3f} s  factor "
                f"{achieved:6.2f}x (target {self._pacer.factor:g})  chunks "
                f"{self.stats.chunks}  overruns {self.stats.overruns}  errors {self.errors}")

    def _print_status(self) -> None:
        print(self.status_line(), file=sys.stderr, flush=True)


def recording_target(path: str) -> Path:
    """``record.path``: a .mcap file as is; a directory gets a new bag named after the
    UTC start time (sortable, unique per second, and what rosbag2 tools expect)."""
    p = Path(path)
    if p.suffix.lower() == ".mcap":
        return p
    return p / time.strftime("gear_vib_%Y%m%dT%H%M%SZ", time.gmtime())


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments from ``--ros-args`` on)."""
    argv = list(argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def run(overrides: dict[str, Any], ros_args: list[str], preset: str | None = None,
        files: Sequence[str] = ()) -> int:
    """Run the node until SIGINT or SIGTERM; returns the exit code (0 on a clean stop)."""
    rclpy.init(args=["gear_vib_node", *ros_args],
               signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = GearVibNode(overrides, preset, files)
        executor = SingleThreadedExecutor()
        executor.add_node(node)

        def stop(signum, frame):  # noqa: ARG001 - signal handler signature
            node.request_stop()

        signal.signal(signal.SIGINT, stop)
        signal.signal(signal.SIGTERM, stop)
        node.start()
        print(f"[{node.get_name()}] streaming {', '.join(node.published)} at factor "
              f"{node.params['realtime.factor']:g}; Ctrl-C to stop", file=sys.stderr,
              flush=True)
        while not node.stopped:
            executor.spin_once(timeout_sec=0.05)
        node.join()
        node.flush_publishers()
        print(node.status_line(), file=sys.stderr, flush=True)
        return 0
    except ParamError as exc:
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            node.request_stop()
            node.join(2.0)
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
