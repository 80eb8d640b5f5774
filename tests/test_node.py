"""The ROS 2 node, run in its own process, observed by real subscribers in this one."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from ros_support import NodeProcess, require_loopback_only, table

from gear_vib_node.config.params import Params
from gear_vib_node.contract.topics import (
    RECORDED_ONLY,
    Dim,
    check_layout,
    published_topics,
)

FS = 51200.0
NEW_RPM = 1370.0
ACC = ("acc_x1", "acc_y1", "acc_z1", "acc_x2", "acc_y2", "acc_z2", "acc_theta2")


def _types():
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray

    return {"std_msgs/msg/Float64MultiArray": Float64MultiArray,
            "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
            "rosgraph_msgs/msg/Clock": Clock}


def _dims(msg) -> list[Dim]:
    return [Dim(d.label, d.size, d.stride) for d in msg.layout.dim]


def _mesh_harmonic(f_peak: float, rpm: float, z1: int = 23, bin_hz: float = FS / 8192):
    """(harmonic order, distance in bins) of a frequency against the mesh frequency."""
    f_mesh = z1 * rpm / 60.0
    order = max(1, round(f_peak / f_mesh))
    return order, abs(f_peak - order * f_mesh) / bin_hz


def _dominant(msg, channel: str) -> float:
    cols, data = table(msg)
    amp = data[1:, cols.index(channel)]  # skip DC
    return float(data[1 + int(np.argmax(amp)), 0])


def test_every_topic_matches_msgs_doc(listener):
    waves = "sensor.pinion_bearing_y,dte.dte_loa,spectrum.acc_y1"
    node = NodeProcess("realtime.factor=2", "node.publish_clock=true",
                       "diagnostics.period_s=0.5", f"view.waveforms={waves}")
    try:
        params = Params.resolve(overrides={"node.publish_clock": True,
                                           "view.waveforms": waves})
        specs = {n: s for n, s in published_topics(params, True).items()
                 if s.kind not in RECORDED_ONLY}
        assert "summary" in specs and "waveform/spectrum/acc_y1" in specs
        types = _types()
        for name, spec in specs.items():
            listener.subscribe(types[spec.type], node.topic(name),
                               reliable=spec.kind in ("spectrum", "diagnostics", "clock"))
        for name, spec in specs.items():
            msgs = listener.wait_for(node.topic(name), 2, timeout=40)
            msg = msgs[-1]
            if spec.kind in ("samples", "spectrum", "sensor", "summary"):
                check_layout(spec, _dims(msg), len(msg.data), msg.layout.data_offset)
                cols, data = table(msg)
                assert cols == list(spec.channels)
                finite = data if spec.kind != "summary" else data[:4]  # kurtosis: NaN
                assert np.all(np.isfinite(finite))  # for a constant channel
            elif spec.kind == "waveform":
                (d0, d1) = _dims(msg)
                assert d0.label in ("sample", "frequency") and d1.size == 1
                assert d1.label.split("[")[0] == spec.channels[0]
                assert d0.size == len(msg.data) > 0
            elif spec.kind == "diagnostics":
                ours = [s for m in msgs for s in m.status if s.hardware_id == node.node_name]
                assert ours, "no diagnostics from our node"
                sensors = [c for c in specs["sensor"].channels if c != "t"]
                documented = [k.replace("<sensor>", s) for k, _ in spec.keys
                              for s in (sensors if "<sensor>" in k else [""])]
                assert [kv.key for kv in ours[-1].values] == documented
            elif spec.kind == "clock":
                # on the recording epoch: the stream's wall-clock start plus simulated time
                ns = [m.clock.sec * 10**9 + m.clock.nanosec for m in msgs]
                assert abs(ns[-1] * 1e-9 - time.time()) < 60.0
                steps = np.diff(ns) * 1e-9 * FS  # whole samples between chunk ends
                assert np.allclose(steps, np.round(steps), atol=1e-3) and steps.min() > 0
        # the spectrum's frequency column is the documented bin grid
        cols, spec_rows = table(listener.messages[node.topic("spectrum")][-1])
        assert np.allclose(spec_rows[:, 0], np.arange(spec_rows.shape[0]) * FS / 8192)
    finally:
        assert node.stop() == 0


def test_time_column_continuous_over_50_chunks_and_live_speed_change(listener):
    """Reliable dte; >= 50 chunks with no gap, no repeat, exact 1/fs steps; then a live
    speed change moves the spectral peak to the new mesh frequency, with no jump."""
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=3", "qos.dte.reliability=reliable",
                       "qos.dte.depth=100")
    try:
        listener.subscribe(Float64MultiArray, node.topic("dte"), reliable=True, depth=100)
        listener.subscribe(Float64MultiArray, node.topic("spectrum"), reliable=True)
        spectra = listener.wait_for(node.topic("spectrum"), 10, timeout=40)
        before = {c: _dominant(spectra[-1], c) for c in ACC}
        for c, f in before.items():
            assert _mesh_harmonic(f, 1000.0)[1] <= 1.0, f"{c}: {f} Hz, not a 1000 rpm harmonic"

        n_before = listener.count(node.topic("spectrum"))
        res = listener.set_parameters(node.node_name, {"operating.speed_rpm": NEW_RPM})
        assert res[0].successful, res[0].reason
        # wait for spectra whose whole window lies after the change
        window_chunks = int(np.ceil(8192 / 2560)) + 3
        spectra = listener.wait_for(node.topic("spectrum"), n_before + window_chunks + 2,
                                    timeout=40)
        after = {c: _dominant(spectra[-1], c) for c in ACC}
        for c, f in after.items():
            assert _mesh_harmonic(f, NEW_RPM)[1] <= 1.0, f"{c}: {f} Hz, not a new harmonic"
        # 1370/1000 is 137/100: the two harmonic series share no frequency below Nyquist,
        # so a peak that is not an old harmonic has moved
        moved = [c for c in ACC if _mesh_harmonic(after[c], 1000.0)[1] > 1.0]
        assert len(moved) >= len(ACC) - 1, f"peaks did not move: {before} -> {after}"

        dte = listener.wait_for(node.topic("dte"), 50, timeout=40)
        t = np.concatenate([table(m)[1][:, 0] for m in dte])
        k = np.round(t * FS).astype(np.int64)
        assert len(dte) >= 50
        assert np.array_equal(k, np.arange(k[0], k[0] + k.size)), "gap or repeat in t"
        assert np.array_equal(t, k / FS), "t is not exactly k / fs"
    finally:
        assert node.stop() == 0


def test_invalid_update_is_rejected_and_stream_goes_on(listener):
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=3", "qos.dte.reliability=reliable",
                       "qos.dte.depth=100")
    try:
        listener.subscribe(Float64MultiArray, node.topic("dte"), reliable=True, depth=100)
        listener.wait_for(node.topic("dte"), 3, timeout=40)
        res = listener.set_parameters(node.node_name, {"surface.ra_um": 1.2})
        assert not res[0].successful
        assert "surface.ra_um" in res[0].reason and "1.2" in res[0].reason
        assert "1.1545" in res[0].reason  # the allowed range (rclpy's or the schema's words)
        res = listener.set_parameters(node.node_name, {"surface.fractal_dimension": 2.5})
        assert not res[0].successful and "surface.fractal_dimension" in res[0].reason
        res = listener.set_parameters(node.node_name, {"gear.teeth_pinion": 30})
        assert not res[0].successful and "read-only" in res[0].reason.lower()
        n = listener.count(node.topic("dte"))
        dte = listener.wait_for(node.topic("dte"), n + 20, timeout=40)
        k = np.round(np.concatenate([table(m)[1][:, 0] for m in dte]) * FS).astype(np.int64)
        assert np.array_equal(k, np.arange(k[0], k[0] + k.size))
    finally:
        assert node.stop() == 0


def test_sigterm_exits_zero_quickly(listener):
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=1")
    listener.subscribe(Float64MultiArray, node.topic("dte"))
    listener.wait_for(node.topic("dte"), 2, timeout=40)
    t0 = time.monotonic()
    assert node.stop(signal.SIGTERM) == 0
    assert time.monotonic() - t0 < 5.0


def test_sigint_exits_zero(listener):
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=0")
    listener.subscribe(Float64MultiArray, node.topic("dte"))
    listener.wait_for(node.topic("dte"), 2, timeout=40)
    assert node.stop(signal.SIGINT) == 0


def test_bad_parameters_at_start_exit_2():
    require_loopback_only()
    node = NodeProcess("surface.ra_um=2")
    rc = node.proc.wait(30)
    out = node.output()
    node.stop()
    assert rc == 2
    assert "surface.ra_um" in out and "Traceback" not in out


def test_topics_and_echo_tools(ros):
    import subprocess
    import sys

    node = NodeProcess("realtime.factor=2")
    try:
        cli = [sys.executable, "-m", "gear_vib_node"]
        out = subprocess.run([*cli, "echo", node.topic("dte"), "--count", "40", "--interval",
                              "0.3", "--wait", "20"], capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 0, out.stderr
        assert "dte_loa[m]" in out.stdout and "rms" in out.stdout
        # the first block began with the subscription: counted, not shown as a rate. Windows
        # that close before the subscription has matched say so, and do not count as it.
        blocks = [ln for ln in out.stdout.splitlines() if ln.startswith(node.topic("dte"))
                  and "no messages in the last" not in ln]
        assert "(first block)" in blocks[0] and "msg/s" not in blocks[0]
        assert any("msg/s" in b for b in blocks[1:])
        top = subprocess.run([*cli, "topics", "--wait", "3"], capture_output=True, text=True,
                             timeout=60)
        assert top.returncode == 0, top.stderr
        for name, spec in published_topics(Params.resolve(), True).items():
            if spec.kind in RECORDED_ONLY:
                continue
            line = next(ln for ln in top.stdout.splitlines() if ln.startswith(node.topic(name)))
            assert spec.type in line
            assert f"QoS {spec.qos[0]}" in line
        diag = subprocess.run([*cli, "echo", "/diagnostics", "--count", "1", "--wait", "20"],
                              capture_output=True, text=True, timeout=60)
        assert diag.returncode == 0 and "realtime_factor_achieved=" in diag.stdout
    finally:
        assert node.stop() == 0


def test_params_files_and_int_values_reach_the_node(listener, tmp_path):
    """Both params-file forms load, and an integer in YAML for a double key is accepted."""
    from rcl_interfaces.srv import GetParameters

    ros_file = tmp_path / "ros.yaml"
    ros_file.write_text("/**:\n  ros__parameters:\n    operating:\n      speed_rpm: 1200\n")
    ours = tmp_path / "ours.yaml"
    ours.write_text("surface:\n  ra_um: 0.3\n")
    node = NodeProcess("realtime.factor=2", args=("--params-file", str(ours)),
                       ros_args=("--params-file", str(ros_file)))
    try:
        client = listener.node.create_client(GetParameters, f"{node.node_name}/get_parameters")
        assert client.wait_for_service(timeout_sec=30)
        future = client.call_async(GetParameters.Request(
            names=["operating.speed_rpm", "surface.ra_um", "gear.teeth_pinion"]))
        deadline = time.monotonic() + 10
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        speed, ra, teeth = future.result().values
        assert speed.double_value == 1200.0
        assert ra.double_value == pytest.approx(0.3)
        assert teeth.integer_value == 23
    finally:
        assert node.stop() == 0


def test_a_live_fault_severity_takes_effect_at_the_next_chunk(listener):
    """Tip loss on pinion tooth 0, set on the running node: the condition topic shows it
    from one chunk on, and from that chunk's first sample tooth 0's passes carry less
    stiffness (none before); t stays continuous across the change."""
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=2", "mesh.stiffness_model=potential_energy",
                       "qos.mesh_force.reliability=reliable", "qos.mesh_force.depth=200",
                       "qos.condition.depth=200")
    try:
        listener.subscribe(Float64MultiArray, node.topic("mesh_force"), reliable=True,
                           depth=200)
        listener.subscribe(Float64MultiArray, node.topic("condition"), reliable=True,
                           depth=200)
        listener.wait_for(node.topic("condition"), 8, timeout=40)
        res = listener.set_parameters(node.node_name, {"fault.tip_loss_mm": 1.0})
        assert res[0].successful, res[0].reason
        n = listener.count(node.topic("condition"))
        conds = listener.wait_for(node.topic("condition"), n + 12, timeout=40)
        mesh = listener.wait_for(node.topic("mesh_force"), len(conds), timeout=40)
    finally:
        assert node.stop() == 0
    rows = np.vstack([table(m)[1] for m in conds])
    cols = table(conds[0])[0]
    t0, tip = rows[:, 0], rows[:, cols.index("tip_loss_mm")]
    switch = int(np.argmax(tip > 0))
    assert switch > 0 and np.all(tip[:switch] == 0.0) and np.all(tip[switch:] == 1.0)
    cols_m = table(mesh[0])[0]
    data = np.vstack([table(m)[1] for m in mesh])
    t, k = data[:, 0], data[:, cols_m.index("mesh_stiffness")]
    tooth = data[:, cols_m.index("tooth_pinion")]
    steps = np.round(np.diff(t) * FS)
    assert np.all(steps == 1.0), "gap or repeat in t"
    # each pass of pinion tooth 0 as the leading pair: its least stiffness against the
    # least of the other teeth's passes
    other = np.median([k[tooth == j].min() for j in range(1, 23) if np.any(tooth == j)])
    passes = np.split(np.arange(t.size), np.flatnonzero(np.diff((tooth == 0).astype(int)))
                      + 1)
    seen = {"before": 0, "after": 0}
    for idx in passes:
        if tooth[idx[0]] != 0 or idx.size < 20:  # not tooth 0, or a pass cut by the record
            continue
        if t[idx[-1]] < t0[switch]:
            assert k[idx].min() > 0.97 * other
            seen["before"] += 1
        elif t[idx[0]] >= t0[switch]:
            assert k[idx].min() < 0.9 * other
            seen["after"] += 1
    assert seen["before"] >= 1 and seen["after"] >= 3, seen


def test_the_node_runs_a_scenario_and_its_condition_shows_the_values(listener, tmp_path):
    """A scenario on the node: the speed set at 2.02 s is in the condition from the row at
    2.02 s on, and `end: stop` ends the node by itself, exit 0.

    The row at the change itself is checked in the node's recording, which has every row
    whatever discovery does: on a loaded CI machine this subscriber was once matched only
    at 2.1 s. What did arrive live must be those same rows, up to the last chunk."""
    from std_msgs.msg import Float64MultiArray

    from gear_vib_node.recording.reader import load

    path = tmp_path / "s.yaml"
    path.write_text("end: stop\nsteps:\n  - at: 0.0\n    set: {operating.speed_rpm: 600}\n"
                    "  - at: 2.02\n    set: {operating.speed_rpm: 1200}\n"
                    "  - at: 4.0\n    hold: true\n")
    # factor 1: 4 s of wall time, for discovery to match this subscriber before the end
    node = NodeProcess("realtime.factor=1", "qos.condition.depth=100", "output.chunk_s=0.05",
                       "record.enabled=true", f"record.path={tmp_path / 'rec'}",
                       args=("run", "--scenario", str(path)))
    try:
        listener.subscribe(Float64MultiArray, node.topic("condition"), reliable=True,
                           depth=100)
        code = node.proc.wait(timeout=60)
    finally:
        node.stop()
    assert code == 0 and "the scenario ended the run at 4 s" in node.output()
    (bag,) = (tmp_path / "rec").iterdir()
    rec = load(bag)
    t, rpm = rec.condition["t"], rec.condition["speed_rpm"]
    assert t.max() < 4.0 and t.max() >= 3.9  # the last chunk, up to the end
    assert np.all(rpm[t < 2.02] == 600.0) and np.all(rpm[t >= 2.02] == 1200.0)
    assert np.any(np.isclose(t, 2.02, atol=1 / FS))  # the change has its own row

    live = listener.messages[node.topic("condition")]
    assert live, "no condition row reached the subscriber in 4 s"
    cols = table(live[0])[0]
    rows = np.vstack([table(m)[1] for m in live])
    idx = np.searchsorted(t, rows[:, 0])
    assert np.all(idx < t.size) and np.array_equal(t[idx], rows[:, 0])
    assert np.array_equal(rpm[idx], rows[:, cols.index("speed_rpm")])
    assert rows[-1, 0] == t.max()  # reliable: the last chunk's row arrived too
