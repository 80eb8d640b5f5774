"""The node as a ROS citizen under awkward input: parameter sets from outside answered in
the schema's words, integers for doubles, use_sim_time, unreachable factors, a clean
start; and the command-line tools' errors. The node runs in its own process."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
from ros_support import NodeProcess, require_loopback_only

CLI = [sys.executable, "-m", "gear_vib_node"]


def _diagnostics(listener, node, n: int, timeout: float = 30.0) -> list:
    """The node's own DiagnosticStatus entries, at least ``n`` of them."""
    deadline = time.monotonic() + timeout
    ours: list = []
    while time.monotonic() < deadline:
        ours = [s for m in listener.messages["/diagnostics"] for s in m.status
                if s.hardware_id == node.node_name]
        if len(ours) >= n:
            break
        time.sleep(0.05)
    assert len(ours) >= n, f"{len(ours)} of {n} diagnostics"
    return ours


def _values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def _get_double(listener, node, key: str) -> float:
    from rcl_interfaces.srv import GetParameters

    client = listener.node.create_client(GetParameters, f"{node.node_name}/get_parameters")
    assert client.wait_for_service(timeout_sec=30)
    future = client.call_async(GetParameters.Request(names=[key]))
    deadline = time.monotonic() + 10
    while not future.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    value = future.result().values[0]
    assert value.type == 3, f"{key} is not a double any more (type {value.type})"
    return value.double_value


def test_sets_from_outside_are_answered_in_the_schemas_words(listener):
    node = NodeProcess("realtime.factor=2")
    try:
        # an integer for a double key is the double it means (what `ros2 param set` sends)
        res = listener.set_parameters(node.node_name, {"operating.speed_rpm": 1200})
        assert res[0].successful, res[0].reason
        assert _get_double(listener, node, "operating.speed_rpm") == 1200.0
        # out of range: the schema's key, value and range, not rclpy's wording
        res = listener.set_parameters(node.node_name, {"surface.ra_um": 1.2})
        assert not res[0].successful
        assert res[0].reason.startswith("surface.ra_um: 1.2 um is out of range; allowed "
                                        "[0, 1.15455) um"), res[0].reason
        # an undeclared key names itself and the closest keys
        res = listener.set_parameters(node.node_name, {"operating.sped_rpm": 900.0})
        assert not res[0].successful
        assert "'operating.sped_rpm'" in res[0].reason
        assert "operating.speed_rpm" in res[0].reason
        # a torque the teeth cannot carry is refused with the reason, streaming goes on
        res = listener.set_parameters(node.node_name, {"operating.pinion_torque": 1e5})
        assert not res[0].successful and "no static equilibrium" in res[0].reason
        res = listener.set_parameters(node.node_name, {"gear.teeth_pinion": 30})
        assert not res[0].successful and "read-only" in res[0].reason
        # the refusals changed nothing that was accepted before them
        assert _get_double(listener, node, "operating.speed_rpm") == 1200.0
        # the project's own `param` tool, as a user would type it
        out = subprocess.run([*CLI, "param", "set", node.node_name, "operating.pinion_torque",
                              "60"], capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        got = subprocess.run([*CLI, "param", "get", node.node_name,
                              "operating.pinion_torque"], capture_output=True, text=True,
                             timeout=60)
        assert got.returncode == 0 and got.stdout.strip() == "60.0", got
        bad = subprocess.run([*CLI, "param", "set", node.node_name, "surface.ra_um", "2"],
                             capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and "surface.ra_um: 2 um is out of range" in bad.stderr
        assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
        listed = subprocess.run([*CLI, "param", "list", node.node_name],
                                capture_output=True, text=True, timeout=60)
        assert listed.returncode == 0, listed.stderr
        assert {"operating.speed_rpm", "surface.ra_um"} <= set(listed.stdout.split())
        described = subprocess.run([*CLI, "param", "describe", node.node_name,
                                    "gear.teeth_pinion"], capture_output=True, text=True,
                                   timeout=60)
        assert described.returncode == 0, described.stderr
        assert described.stdout.strip().endswith("(read-only)"), described.stdout
    finally:
        assert node.stop() == 0


def test_use_sim_time_keeps_diagnostics_and_the_status_line(listener):
    from diagnostic_msgs.msg import DiagnosticArray

    node = NodeProcess("realtime.factor=2", "diagnostics.period_s=0.3",
                       "node.status_period_s=0.5", ros_args=("-p", "use_sim_time:=true"))
    try:
        listener.subscribe(DiagnosticArray, "/diagnostics", reliable=True)
        _diagnostics(listener, node, 5)
        time.sleep(1.5)
    finally:
        assert node.stop() == 0
    assert node.output().count("t_sim") >= 3


def test_a_factor_beyond_the_machine_is_not_a_stream_of_overruns(listener):
    from diagnostic_msgs.msg import DiagnosticArray

    node = NodeProcess("realtime.factor=1000", "diagnostics.period_s=0.5")
    try:
        listener.subscribe(DiagnosticArray, "/diagnostics", reliable=True)
        ours = _diagnostics(listener, node, 6)
    finally:
        assert node.stop() == 0
    last = _values(ours[-1])
    assert int(last["saturated_chunks"]) > 10
    assert int(last["overruns"]) <= 2, last
    assert any(_level(s) == 1 and "as fast as possible" in s.message for s in ours)


def test_the_stream_starts_on_time(listener):
    """Compiled and settled before the stream is announced: no overruns at the start."""
    from diagnostic_msgs.msg import DiagnosticArray

    node = NodeProcess("realtime.factor=1", "diagnostics.period_s=0.5")
    try:
        listener.subscribe(DiagnosticArray, "/diagnostics", reliable=True)
        ours = _diagnostics(listener, node, 6)
    finally:
        assert node.stop() == 0
    assert int(_values(ours[-1])["overruns"]) == 0
    assert "streaming" in node.output()


def test_tools_say_what_is_wrong(ros, tmp_path):
    node = NodeProcess("realtime.factor=2")
    try:
        # discovery settles before the listing: the node is found every time
        for _ in range(3):
            top = subprocess.run([*CLI, "topics", "--wait", "8"], capture_output=True,
                                 text=True, timeout=60)
            assert top.returncode == 0 and node.topic("dte") in top.stdout, top
        # a fresh process discovers the graph anew: on a loaded machine that takes seconds
        unknown = subprocess.run([*CLI, "echo", node.topic("nope"), "--wait", "6"],
                                 capture_output=True, text=True, timeout=60)
        assert unknown.returncode == 2 and "no such topic" in unknown.stderr
        assert node.topic("dte") in unknown.stderr  # the known ones are listed
        zero = subprocess.run([*CLI, "echo", node.topic("dte"), "--count", "0"],
                              capture_output=True, text=True, timeout=60)
        assert zero.returncode == 2 and "--count" in zero.stderr
        # a node that is not there: one line naming its service, after --timeout
        absent = subprocess.run([*CLI, "param", "get", "/no_such_node", "surface.ra_um",
                                 "--timeout", "1"], capture_output=True, text=True,
                                timeout=60)
        assert absent.returncode == 2, absent
        assert absent.stderr.strip().splitlines() == [
            "gear-vib: error: /no_such_node/get_parameters: no such service (is the node "
            "running, and is its name right? e.g. /gear_vib_node)"], absent.stderr
    finally:
        assert node.stop() == 0
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all" * 10)
    rep = subprocess.run([*CLI, "replay", str(junk)], capture_output=True, text=True,
                         timeout=60)
    assert rep.returncode == 2 and "not an MCAP file" in rep.stderr
    assert "replayed" not in rep.stderr and "Traceback" not in rep.stderr
    sample = "recordings/healthy.mcap"
    rep = subprocess.run([*CLI, "replay", sample, "--topics", "/nope"], capture_output=True,
                         text=True, timeout=60)
    assert rep.returncode == 2 and "/nope" in rep.stderr and "/dte" in rep.stderr
    assert "replayed" not in rep.stderr


def test_bad_ros_arguments_are_one_line():
    require_loopback_only()
    for ros_args in (["--params-file", "missing.yaml"], ["-p", "operating.speed_rpm"]):
        res = subprocess.run([*CLI, "run", "--ros-args", *ros_args], capture_output=True,
                             text=True, timeout=60)
        assert res.returncode == 2, res
        assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("command", [["params"], ["topics", "--doc"]])
def test_a_closed_pipe_ends_quietly(command):
    res = subprocess.run(f"{sys.executable} -m gear_vib_node {' '.join(command)} | head -n 1",
                         shell=True, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.strip()
    assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr


def test_startup_objects_are_frozen_out_of_the_collector():
    """What is alive when the node starts streaming (modules, kernels, the model) is out
    of the cyclic collector's reach, so no later collection walks it while holding the
    GIL (a full walk takes about 70 ms of the 100 ms the node computes ahead); what is
    made afterwards is collected as before."""
    import gc

    from gear_vib_node.ros.node import freeze_startup_objects

    before = [object()]  # a container alive at start-up
    try:
        frozen = freeze_startup_objects()
        after = [object()]
        tracked = {id(o) for o in gc.get_objects()}
        assert frozen > 10_000 and gc.get_freeze_count() == frozen
        assert id(before) not in tracked and id(after) in tracked
    finally:
        gc.unfreeze()


WARM_CODE = r"""
import sys
from numba.core.registry import CPUDispatcher
from gear_vib_node.config.params import Params
from gear_vib_node.ros.node import warm_up
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.runtime.pipeline import StreamMessages

def compiled():
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith("gear_vib_node"):
            for attr, f in vars(mod).items():
                if isinstance(f, CPUDispatcher):
                    out[f"{name}.{attr}"] = len(f.signatures)
    return out

params = Params.resolve(overrides={"view.waveforms": ["sensor.pinion_bearing_y"],
                                   "view.audio": "pinion_bearing_y"})
sim = Simulation(params)
messages = StreamMessages(params)
warm_up(sim)
before = compiled()
for _ in range(8):  # the first spectrum comes once its window is full (chunk 4)
    messages.chunk(sim.run_samples(params.samples_per_chunk))
after = compiled()
print(sorted(k for k in after if after[k] != before.get(k, 0)))
"""


def test_warm_up_leaves_nothing_to_compile_in_the_first_chunk():
    """Every compiled kernel the stream's first chunks call (the solver, the sensor
    chain, the summary, the spectrum) is compiled or loaded by warm_up, before the stream
    starts: no chunk stops to compile (a cold cache after install made 15 overruns, and
    the spectrum's kernels, compiled at the first spectrum, 23 on a cold make run)."""
    out = subprocess.run([sys.executable, "-c", WARM_CODE], capture_output=True, text=True,
                         timeout=600, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout
