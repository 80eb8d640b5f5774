"""``gear-vib topics`` and ``gear-vib echo``: what ros2cli would give, for our topics.

Both start a short-lived rclpy node, discover the graph (waiting up to ``--wait`` s), and
read the layouts from the messages themselves (dim[1].label), checked against msgs_doc.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from gear_vib_node.layouts import load_topics
from gear_vib_node.signals import parse_label

_HIDDEN = {"/rosout", "/parameter_events"}


def _wait_for_graph(node: Node, wait_s: float, topic: str | None = None) -> None:
    """Spin until ``topic`` (or any non-hidden topic) has a publisher, or wait_s passes."""
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        names = {n for n, _ in node.get_topic_names_and_types()}
        if topic is not None and topic in names and node.count_publishers(topic):
            return
        if topic is None and names - _HIDDEN and time.monotonic() > deadline - wait_s / 2:
            return


def _qos_text(qos) -> str:
    rel = "reliable" if qos.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
    dur = str(qos.durability.name).lower()
    # discovery does not advertise the history depth; show it only when known
    return f"{rel}, {dur}" + (f", depth {qos.depth}" if qos.depth else "")


def topics_table(node: Node, show_all: bool = False) -> list[str]:
    """Lines describing every topic with a publisher: type, QoS, publishing node."""
    docs = {("/" + n.lstrip("/")): s for n, s in load_topics().items()}
    lines = []
    for name, types in sorted(node.get_topic_names_and_types()):
        if name in _HIDDEN and not show_all:
            continue
        infos = node.get_publishers_info_by_topic(name)
        if not infos:
            continue
        leaf = "/" + name.rsplit("/", 1)[-1]
        spec = docs.get(name) or docs.get(leaf)
        pubs = ", ".join(sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                                 for i in infos}))
        lines.append(f"{name}  [{', '.join(types)}]  QoS {_qos_text(infos[0].qos_profile)}  "
                     f"from {pubs}")
        if spec is not None and spec.channels:
            lines.append(f"    {spec.kind}: {spec.column_label()}  ({spec.rate})")
    return lines


def cmd_topics(wait_s: float, show_all: bool) -> int:
    """Print what is published, with types and QoS."""
    rclpy.init()
    node = rclpy.create_node("gear_vib_topics")
    try:
        _wait_for_graph(node, wait_s)
        lines = topics_table(node, show_all)
        print("\n".join(lines) if lines else "no topics found (is the node running, in this "
              "ROS_DOMAIN_ID and discovery range?)")
        return 0 if lines else 1
    finally:
        node.destroy_node()
        rclpy.shutdown()


@dataclass
class EchoWindow:
    """What arrived in one print interval."""

    messages: int = 0
    rows: int = 0
    t_first: float = np.nan
    t_last: float = np.nan
    lo: dict = field(default_factory=dict)
    hi: dict = field(default_factory=dict)
    sq: dict = field(default_factory=lambda: defaultdict(float))
    labels: list = field(default_factory=list)

    def add_array(self, msg) -> None:
        """Fold in a Float64MultiArray."""
        dims = msg.layout.dim
        cols = parse_label(dims[1].label) if len(dims) == 2 else [("value", "")]
        data = np.asarray(msg.data).reshape(-1, len(cols))
        self.labels = [f"{n}[{u}]" for n, u in cols]
        self.messages += 1
        self.rows += data.shape[0]
        if cols[0][0] == "t" and data.size:
            if np.isnan(self.t_first):
                self.t_first = float(data[0, 0])
            self.t_last = float(data[-1, 0])
        for i, lab in enumerate(self.labels):
            col = data[:, i]
            if not col.size:
                continue
            self.lo[lab] = min(self.lo.get(lab, np.inf), float(col.min()))
            self.hi[lab] = max(self.hi.get(lab, -np.inf), float(col.max()))
            self.sq[lab] += float(np.sum(col * col))

    def render(self, topic: str, wall: float) -> str:
        """The compact view of this window."""
        head = f"{topic}: {self.messages / wall:6.2f} msg/s, {self.rows / wall:9.1f} rows/s"
        if not np.isnan(self.t_first):
            head += f", t {self.t_first:.4f} .. {self.t_last:.4f} s"
        out = [head]
        for lab in self.labels:
            if lab not in self.lo:
                continue
            rms = np.sqrt(self.sq[lab] / max(self.rows, 1))
            out.append(f"  {lab:24s} min {self.lo[lab]:+.4e}  max {self.hi[lab]:+.4e}  "
                       f"rms {rms:.4e}")
        return "\n".join(out)


def _subscriber_qos(node: Node, topic: str) -> QoSProfile:
    """Best effort (matches any publisher) unless every publisher is reliable."""
    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    return QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT)


def cmd_echo(topic: str, interval_s: float, count: int, duration_s: float,
             wait_s: float) -> int:
    """Subscribe and print a compact live view every ``interval_s``."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node("gear_vib_echo")
    try:
        name = topic if topic.startswith("/") else "/" + topic
        _wait_for_graph(node, wait_s, name)
        types = dict(node.get_topic_names_and_types()).get(name, [])
        is_diag = any("DiagnosticArray" in t for t in types) or name.endswith("/diagnostics")
        window = EchoWindow()
        state = {"received": 0}

        def on_array(msg):
            window.add_array(msg)
            state["received"] += 1

        def on_diag(msg):
            state["received"] += 1
            for s in msg.status:
                vals = "  ".join(f"{kv.key}={kv.value}" for kv in s.values)
                level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
                word = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}.get(level, str(level))
                print(f"{name}: [{word}] {s.name}: {s.message}\n  {vals}", flush=True)

        qos = _subscriber_qos(node, name)
        if is_diag:
            node.create_subscription(DiagnosticArray, name, on_diag, qos)
        else:
            node.create_subscription(Float64MultiArray, name, on_array, qos)
        t0 = last = time.monotonic()
        while True:
            rclpy.spin_once(node, timeout_sec=0.05)
            now = time.monotonic()
            if not is_diag and now - last >= interval_s:
                if window.messages:
                    print(window.render(name, now - last), flush=True)
                else:
                    print(f"{name}: no messages in the last {now - last:.1f} s", flush=True)
                window = EchoWindow()
                last = now
            if (count and state["received"] >= count) or (duration_s and now - t0 >=
                                                          duration_s):
                if window.messages:
                    print(window.render(name, max(now - last, 1e-9)), flush=True)
                return 0 if state["received"] else 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
