"""``gear-vib topics``, ``echo`` and ``param``: what ros2cli would give, for our node.

Each starts a short-lived rclpy node, waits for discovery to settle (the topic list
unchanged for SETTLE_S, or ``--wait`` s at most), and reads layouts from the messages
themselves (dim[1].label), checked against msgs_doc. ``param`` calls the node's
parameter services, as ``ros2 param`` does.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from gear_vib_node.contract.channels import parse_label
from gear_vib_node.contract.topics import load_topics
from gear_vib_node.errors import UserError, shorten

_HIDDEN = {"/rosout", "/parameter_events"}
SETTLE_S = 1.5  # discovery has settled when the graph is unchanged this long ...
MIN_WAIT_S = 2.0  # ... and at least this long after joining: a new participant's
# endpoints can take a second to arrive while stale ones of a node that just left linger


def _graph(node: Node) -> frozenset:
    return frozenset((n, tuple(t), node.count_publishers(n))
                     for n, t in node.get_topic_names_and_types())


def wait_for_graph(node: Node, wait_s: float, topic: str | None = None) -> None:
    """Spin until ``topic`` has a publisher, or (without a topic) until the graph holds
    a non-hidden topic and stays unchanged for SETTLE_S, MIN_WAIT_S at the least;
    at most ``wait_s``."""
    t0 = time.monotonic()
    deadline = t0 + wait_s
    last, since = None, t0
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        if topic is not None:
            if node.count_publishers(topic):
                return
            continue
        graph = _graph(node)
        if graph != last:
            last, since = graph, time.monotonic()
        elif ({g[0] for g in graph} - _HIDDEN and time.monotonic() - since >= SETTLE_S
              and time.monotonic() - t0 >= MIN_WAIT_S):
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


class _Session:
    """rclpy initialised and one node, for one command."""

    def __init__(self, name: str):
        rclpy.init()
        self.node = rclpy.create_node(name)

    def __enter__(self) -> Node:
        return self.node

    def __exit__(self, *exc) -> None:
        self.node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


def cmd_topics(wait_s: float, show_all: bool) -> int:
    """Print what is published, with types and QoS."""
    with _Session("gear_vib_topics") as node:
        wait_for_graph(node, wait_s)
        lines = topics_table(node, show_all)
        print("\n".join(lines) if lines else "no topics found (is the node running, in this "
              "ROS_DOMAIN_ID and discovery range?)")
        return 0 if lines else 1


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
    statistics: list = field(default_factory=list)  # the summary's rows, when it is one
    latest: np.ndarray | None = None

    def add_array(self, msg) -> None:
        """Fold in a Float64MultiArray (the summary: keep its latest statistics)."""
        dims = msg.layout.dim
        cols = parse_label(dims[1].label) if len(dims) == 2 else [("value", "")]
        data = np.asarray(msg.data).reshape(-1, len(cols))
        if len(dims) == 2 and "," in dims[0].label:  # rows named: the summary's statistics
            self.statistics = dims[0].label.split(",")
            self.labels = [f"{n}[{u}]" for n, u in cols]
            self.messages += 1
            self.latest = data.copy()
            return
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

    def render(self, topic: str, wall: float | None) -> str:
        """The compact view of this window; ``wall`` None for a partial window (the first,
        which began when the subscription did), whose counts are not a rate."""
        if wall is None:
            head = f"{topic}: {self.messages} msgs, {self.rows} rows (first block)"
        else:
            head = (f"{topic}: {self.messages / wall:6.2f} msg/s, {self.rows / wall:9.1f} "
                    "rows/s")
        if not np.isnan(self.t_first):
            head += f", t {self.t_first:.4f} .. {self.t_last:.4f} s"
        out = [head]
        if self.statistics and self.latest is not None:
            out.append(f"  {'latest chunk':24s} " + "  ".join(f"{s:>12s}"
                                                          for s in self.statistics))
            for i, lab in enumerate(self.labels):
                out.append(f"  {lab:24s} " + "  ".join(f"{v:12.4e}"
                                                       for v in self.latest[:, i]))
            return "\n".join(out)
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


def _print_diagnostics(name: str, msg) -> None:
    for s in msg.status:
        vals = "  ".join(f"{kv.key}={kv.value}" for kv in s.values)
        level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
        word = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}.get(level, str(level))
        print(f"{name}: [{word}] {s.name}: {s.message}\n  {vals}", flush=True)


def cmd_echo(topic: str, interval_s: float, count: int, duration_s: float,
             wait_s: float) -> int:
    """Subscribe and print a compact live view every ``interval_s``."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64MultiArray

    with _Session("gear_vib_echo") as node:
        name = topic if topic.startswith("/") else "/" + topic
        wait_for_graph(node, wait_s, name)
        types = dict(node.get_topic_names_and_types()).get(name)
        if not types or not node.count_publishers(name):
            known = sorted(n for n, _ in node.get_topic_names_and_types() if n not in _HIDDEN)
            raise UserError(f"{shorten(name)}: no such topic is published (waited {wait_s:g} "
                            f"s); known: {', '.join(known) or 'none'}")
        is_diag = any("DiagnosticArray" in t for t in types)
        window = EchoWindow()
        state = {"received": 0}

        def on_array(msg):
            window.add_array(msg)
            state["received"] += 1

        def on_diag(msg):
            state["received"] += 1
            _print_diagnostics(name, msg)

        qos = _subscriber_qos(node, name)
        if is_diag:
            node.create_subscription(DiagnosticArray, name, on_diag, qos)
        else:
            node.create_subscription(Float64MultiArray, name, on_array, qos)
        try:
            return _echo_loop(node, name, window, state, is_diag, interval_s, count,
                              duration_s)
        except (KeyboardInterrupt, ExternalShutdownException):
            return 0


def _echo_loop(node, name, window, state, is_diag, interval_s, count, duration_s) -> int:
    t0 = last = time.monotonic()
    first = True
    while True:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.monotonic()
        if not is_diag and now - last >= interval_s:
            if window.messages:
                print(window.render(name, None if first else now - last), flush=True)
                first = False
            else:
                print(f"{name}: no messages in the last {now - last:.1f} s", flush=True)
            window.__init__()
            last = now
        if (count and state["received"] >= count) or (duration_s and now - t0 >= duration_s):
            if window.messages:
                print(window.render(name, None if first else max(now - last, 1e-9)),
                      flush=True)
            return 0 if state["received"] else 1


# ---- param ---------------------------------------------------------------------------
def call_service(node: Node, srv_type, service: str, request, timeout_s: float):
    """The response of ``service`` (another node's, e.g. ``/gear_vib_node/get_parameters``)
    to ``request``, spinning ``node`` until it comes; raises UserError when the service is
    not there, or does not answer, within ``timeout_s`` (s). The client is destroyed
    either way: a caller that calls again (a bench, a long-lived tool) keeps no
    endpoints of the calls before."""
    client = node.create_client(srv_type, service)
    try:
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise UserError(f"{service}: no such service (is the node running, and is its "
                            "name right? e.g. /gear_vib_node)")
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
        if not future.done():
            raise UserError(f"{service}: no answer within {timeout_s:g} s")
        return future.result()
    finally:
        node.destroy_client(client)


def set_parameter(node: Node, node_name: str, key: str, value, timeout_s: float) -> None:
    """Set one parameter of the node ``node_name`` (``/ns/gear_vib_node``) through its
    parameter service; raises UserError with the node's reason when it refuses."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    msg = Parameter(key, value=value).to_parameter_msg()
    res = call_service(node, SetParameters, f"{node_name}/set_parameters",
                       SetParameters.Request(parameters=[msg]), timeout_s)
    result = res.results[0]
    if not result.successful:
        raise UserError(f"set {key} refused: {result.reason}")


def _value_text(value) -> str:
    """A parameter value as YAML would write it, on one line: 60.0, true, [0.1, 0.2]."""
    from rclpy.parameter import parameter_value_to_python

    v = parameter_value_to_python(value)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, str)):
        return str(v)
    return yaml.safe_dump(list(v), default_flow_style=True).strip()


def cmd_param(action: str, target: str, key: str | None, value: str | None,
              timeout_s: float) -> int:
    """``gear-vib param list|get|set|describe NODE [KEY [VALUE]]``."""
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters

    node_name = target if target.startswith("/") else "/" + target
    with _Session("gear_vib_param") as node:
        if action == "list":
            res = call_service(node, ListParameters, f"{node_name}/list_parameters",
                               ListParameters.Request(), timeout_s)
            print("\n".join(sorted(res.result.names)))
            return 0
        if action == "get":
            res = call_service(node, GetParameters, f"{node_name}/get_parameters",
                               GetParameters.Request(names=[key]), timeout_s)
            if not res.values or res.values[0].type == 0:
                raise UserError(f"{node_name}: no parameter {shorten(key)}")
            print(_value_text(res.values[0]))
            return 0
        if action == "describe":
            res = call_service(node, DescribeParameters, f"{node_name}/describe_parameters",
                               DescribeParameters.Request(names=[key]), timeout_s)
            d = res.descriptors[0]
            print(f"{d.name}: {d.description}" + ("  (read-only)" if d.read_only else ""))
            return 0
        parsed = yaml.safe_load(value) if value is not None else None
        set_parameter(node, node_name, key, parsed, timeout_s)
        print(f"set {key} = {value}")
        return 0
