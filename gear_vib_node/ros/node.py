"""The ROS 2 node: publishes the streaming pipeline's messages, records them, answers
parameters and reports /diagnostics.

What it puts together (each testable on its own):
- ``ParameterBridge`` (ros/bridge.py): the schema as ROS parameters, live updates into
  the one latest accepted set;
- ``Pipeline`` (streaming.py, no ROS): the compute and publish threads, pacing, and the
  serialised messages of every topic of msgs_doc/topics.yaml;
- ``RecordingSession`` (recording/session.py): the MCAP recording of the same bytes;
- ``Reporter`` (health.py): /diagnostics and the status line, each over its own periods.

The node compiles the model and finds the static equilibrium before it announces the
stream, so the first chunks are on time. Timers run on the steady clock, so
``use_sim_time`` does not stop /diagnostics or the status line. Message stamps and MCAP
log times are the wall-clock start of the stream plus simulated time (msgs_doc's epoch).
"""

from __future__ import annotations

import gc
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray

from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.topics import RECORDED_ONLY, load_topics, published_topics
from gear_vib_node.contract.wire import DIAGNOSTICS_TYPE, Serialized, Status, encode_diagnostics
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.host.process import TRIM_PERIOD_S, hold_mmap_threshold, trim_heaps
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.model.feasibility import check as check_feasible
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.recording.session import RecordingSession
from gear_vib_node.recording.writer import RecordOptions
from gear_vib_node.ros.bridge import ParameterBridge
from gear_vib_node.runtime.health import Errors, Reporter
from gear_vib_node.runtime.outlets import topic_qos
from gear_vib_node.runtime.pipeline import Pipeline

NODE_NAME = "gear_vib_node"
DIAG_NAME = "gear_vib_node: simulation"
_MSG_TYPES = {"std_msgs/msg/Float64MultiArray": Float64MultiArray,
              "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
              "rosgraph_msgs/msg/Clock": ClockMsg}


def qos_profile(params: Params, key: str) -> QoSProfile:
    """The QoS of a topic from its qos.<key>.* parameters (volatile, keep last)."""
    reliable = params[f"qos.{key}.reliability"] == "reliable"
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(params[f"qos.{key}.depth"]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE)


def recording_target(path: str) -> Path:
    """``record.path``: a .mcap file as is; a directory gets a new bag named after the
    UTC start time (sortable, unique per second, and what rosbag2 tools expect)."""
    p = Path(path)
    if p.suffix.lower() == ".mcap":
        return p
    return p / time.strftime("gear_vib_%Y%m%dT%H%M%SZ", time.gmtime())


def freeze_startup_objects() -> int:
    """Move every object alive after start-up (modules, compiled kernels, the model: some
    150,000) out of the cyclic garbage collector's reach, and return how many. A full
    collection of them holds the GIL for about 70 ms, stopping the compute and publish
    threads for most of the 100 ms the node computes ahead at the defaults; what the
    stream allocates later is collected as before."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


def warm_up(sim: Simulation) -> None:
    """Compile the solver, the messages' gather, the sensor chain, the summary's
    statistics and the spectrum (or load them from numba's cache) on throw-away copies, so
    that no chunk of the stream costs more than every later one does."""
    from gear_vib_node.contract.topics import column_indices, sample_topics
    from gear_vib_node.dsp.spectra import spectrum_rows
    from gear_vib_node.dsp.statistics import summary_rows
    from gear_vib_node.runtime.pipeline import sample_bytes

    spec = sample_topics()[0]
    sample_bytes(spec, sim.fork().run_samples(2), column_indices(spec))
    SensorChain.warm_up(sim.params)
    summary_rows(np.zeros((2, 2)))  # a float64 table and intp columns, as the stream
    spectrum_rows(np.zeros((2, 8)), 0, 1.0)  # channel-major float64 rows, as the buffer


class GearVibNode(Node):
    """Streams the gear model; see the module docstring."""

    def __init__(self, overrides: dict[str, Any] | None = None, preset: str | None = None,
                 files: Sequence[str] = (), node_name: str = NODE_NAME, **node_kwargs: Any):
        super().__init__(node_name, **node_kwargs)
        self.bridge = ParameterBridge(self, preset, files, overrides or {}, check_feasible)
        params = self.bridge.live.latest
        self.topics = load_topics()
        self.errors = Errors()
        self.sim = Simulation(params)
        warm_up(self.sim)
        self.pipeline = Pipeline(self.sim, self.bridge.live, self._emit, self._error,
                                 wanted=self._wanted)
        made = published_topics(params, self.pipeline.messages.sensors is not None)
        self._pubs = {
            name: self.create_publisher(_MSG_TYPES[spec.type], name,
                                        qos_profile(params, spec.qos_key))
            for name, spec in made.items()
            if spec.kind not in ("clock", *RECORDED_ONLY)}
        # recorded, not published: the resolved names of the topics ROS has no type for
        self._recorded_only = {name: self.resolve_topic_name(name) for name, spec in
                               made.items() if spec.kind in RECORDED_ONLY}
        if params["node.publish_clock"]:
            self._pubs["/clock"] = self.create_publisher(ClockMsg, "/clock", QoSProfile(depth=1))
        self.recording: RecordingSession | None = None
        self._diag_reporter: Reporter | None = None
        self._status_reporter: Reporter | None = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(params["diagnostics.period_s"], self._publish_diagnostics,
                          clock=steady)
        if params["node.status_period_s"] > 0:
            self.create_timer(params["node.status_period_s"], self._print_status, clock=steady)
        # a long-running stream: hand its heaps' free pages back, see heap.trim_heaps
        self.create_timer(TRIM_PERIOD_S, trim_heaps, clock=steady)

    @property
    def params(self) -> Params:
        """The latest accepted parameter set."""
        return self.bridge.live.latest

    # ---- parameters from outside: the schema's words ---------------------------------
    def set_parameters(self, parameter_list: list[Parameter]) -> list[SetParametersResult]:
        """rclpy's, answered in the schema's words where the schema refuses."""
        results = []
        for p in parameter_list:
            refusal = self.bridge.refusal([p])
            results.append(SetParametersResult(successful=False, reason=refusal) if refusal
                           else super().set_parameters([p])[0])
        return results

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """rclpy's, answered in the schema's words where the schema refuses."""
        refusal = self.bridge.refusal(parameter_list)
        if refusal:
            return SetParametersResult(successful=False, reason=refusal)
        return super().set_parameters_atomically(parameter_list)

    # ---- streaming ---------------------------------------------------------------------
    def start(self) -> None:
        """Open the recording and start the stream; t = 0 is now on the recording epoch."""
        start_ns = time.time_ns()
        self.pipeline.messages.start_ns = start_ns
        params = self.params
        if params["record.enabled"]:
            self.recording = RecordingSession(
                recording_target(params["record.path"]), RecordOptions.of(params),
                RunMeta.of(params, start_ns, self.sim.scenario.text
                           if self.sim.scenario is not None else ""),
                topic_qos(params, self.get_namespace()),
                params["record.topics"])
            if self.recording.failed:
                self._error(f"recording disabled: {self.recording.detail}")
            else:
                self.get_logger().info(f"recording to {self.recording.target}")
        self._diag_reporter = Reporter(self.pipeline, self.errors, self.recording)
        self._status_reporter = Reporter(self.pipeline, self.errors, self.recording)
        sys.setswitchinterval(5e-4)  # a waking publish thread gets the GIL within 0.5 ms
        self.pipeline.start()

    def request_stop(self) -> None:
        """Ask the pipeline to finish the chunk in hand and stop."""
        self.pipeline.request_stop()

    @property
    def stopped(self) -> bool:
        return self.pipeline.stopped

    def join(self, timeout: float = 10.0) -> None:
        """Wait for the pipeline, then finish the recording cleanly."""
        if self.pipeline.join(timeout) and self.recording is not None:
            failure = self.recording.close()
            if failure:
                self._error(failure)

    def _emit(self, batch: list[Serialized]) -> None:
        """Publish serialised messages and hand the same bytes to the recorder.

        What no subscriber has matched is recorded but not handed to DDS: the topics are
        volatile, so nobody could ever receive it, and rclpy copies every message into
        the middleware with the GIL held (about 7 us per 100 kB: some 0.1 ms of a
        recording node's publish thread per 0.05 s chunk at the defaults)."""
        resolved = []
        for m in batch:
            pub = self._pubs.get(m.topic)
            if pub is None:
                name = self._recorded_only.get(m.topic)
                if name is not None:
                    resolved.append(Serialized(name, m.type, m.data, m.time_ns))
                continue
            if pub.get_subscription_count() > 0:
                pub.publish(bytes(m.data))  # rclpy takes bytes, not a memoryview
            resolved.append(Serialized(pub.topic_name, m.type, m.data, m.time_ns))
        if self.recording is not None:
            # at factor 0 no deadline waits on the write: it goes inline (writer.py)
            failure = self.recording.write(resolved, inline=not self.pipeline.paced)
            if failure:
                self._error(failure)

    def _wanted(self, name: str) -> bool:
        """Whether anyone takes topic ``name`` (msgs_doc's relative name) this chunk: a
        matched subscriber, or the recording. What nobody takes is neither serialised nor
        published; the topics are volatile, so a subscriber that matches later gets the
        same messages from then on as if they had been published all along."""
        pub = self._pubs.get(name)
        if pub is not None and pub.get_subscription_count() > 0:
            return True
        if self.recording is None:
            return False
        resolved = pub.topic_name if pub is not None else self._recorded_only.get(name)
        return resolved is not None and self.recording.takes(resolved)

    def _error(self, text: str) -> None:
        self.errors.add(text)
        self.get_logger().error(text)

    def flush_publishers(self, timeout_s: float = 1.0) -> None:
        """Let reliable subscribers acknowledge the last chunk before the process ends."""
        from rclpy.duration import Duration

        for pub in self._pubs.values():
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    @property
    def published(self) -> list[str]:
        """Names of the topics this node publishes, resolved."""
        return [p.topic_name for p in self._pubs.values()]

    # ---- diagnostics -------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        if self._diag_reporter is None:
            return
        r = self._diag_reporter.report()
        status = Status(r.level, DIAG_NAME, r.message, self.get_fully_qualified_name(),
                        tuple(r.values.items()))
        ns = self.pipeline.messages.start_ns + int(round(self.pipeline.sim_time * 1e9))
        self._emit([Serialized("/diagnostics", DIAGNOSTICS_TYPE,
                               encode_diagnostics(ns, [status]), ns)])

    def status_line(self, whole_run: bool = False) -> str:
        """One line: simulated time, achieved factor, chunks, overruns, errors;
        ``whole_run``: the factor achieved over the whole run (the last line)."""
        if self._status_reporter is None:
            return f"[{self.get_name()}] not started"
        return self._status_reporter.status_line(self.get_name(), whole_run)

    def _print_status(self) -> None:
        print(self.status_line(), file=sys.stderr, flush=True)


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments from ``--ros-args`` on)."""
    argv = list(argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def check_ros_args(ros_args: Sequence[str]) -> None:
    """Refuse what rclpy would answer with a traceback: a missing or unreadable
    ``--params-file``, and a ``-p`` without ``key:=value``."""
    args = list(ros_args)
    for i, a in enumerate(args):
        nxt = args[i + 1] if i + 1 < len(args) else None
        if a == "--params-file":
            if nxt is None:
                raise ParamError("--ros-args --params-file: expected a file name")
            path = Path(nxt)
            if not path.is_file():
                raise ParamError(f"--ros-args --params-file {nxt}: no such file")
            from gear_vib_node.config.files import load_yaml

            load_yaml(path)  # the same bounded reader: a bad file is one clear line
        elif a in ("-p", "--param") and (nxt is None or ":=" not in nxt):
            raise ParamError(f"--ros-args {a} {nxt or ''}: expected key:=value, e.g. "
                             "-p operating.speed_rpm:=1200")


def run(overrides: dict[str, Any], ros_args: list[str], preset: str | None = None,
        files: Sequence[str] = ()) -> int:
    """Run the node until SIGINT or SIGTERM; returns the exit code (0 on a clean stop)."""
    check_ros_args(ros_args)
    try:
        rclpy.init(args=["gear_vib_node", *ros_args],
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rclpy's RCLError for arguments it cannot take
        raise ParamError(f"--ros-args: {str(exc).splitlines()[0]}") from exc
    node = None
    try:
        print(f"[{NODE_NAME}] compiling the model (cached after the first run) and finding "
              "the static equilibrium ...", file=sys.stderr, flush=True)
        node = GearVibNode(overrides, preset, files)
        executor = SingleThreadedExecutor()
        executor.add_node(node)

        def stop(signum, frame):  # noqa: ARG001 - signal handler signature
            node.request_stop()

        signal.signal(signal.SIGINT, stop)
        signal.signal(signal.SIGTERM, stop)
        freeze_startup_objects()
        if node.params["realtime.factor"] > 0.0:  # paced: see heap.hold_mmap_threshold
            hold_mmap_threshold()
        node.start()
        print(f"[{node.get_name()}] streaming {', '.join(node.published)} at factor "
              f"{node.params['realtime.factor']:g}; Ctrl-C to stop", file=sys.stderr,
              flush=True)
        while not node.stopped:
            executor.spin_once(timeout_sec=0.05)
        node.join()
        node.flush_publishers()
        if node.pipeline.scenario_ended:
            print(f"[{node.get_name()}] the scenario ended the run at "
                  f"{node.sim.stop_at:g} s", file=sys.stderr, flush=True)
        print(node.status_line(whole_run=True), file=sys.stderr, flush=True)
        return 0
    except UserError as exc:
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
