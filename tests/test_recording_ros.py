"""Recording by the node (in its own process), hard kills, unwritable paths, and replay to
a subscriber in this process."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from ros_support import NodeProcess, table
from test_recording import assert_same_as_loader, read_with_mcap_ros2, read_with_rosbags

from gear_vib_node.contract.wire import decode_multiarray
from gear_vib_node.recording.reader import iter_records, load

FS = 51200.0


def _bag_file(root: Path) -> Path:
    (bag,) = [p for p in root.iterdir() if p.is_dir()]
    (mcap,) = sorted(bag.glob("*.mcap"))
    return mcap


def _messages(path: Path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {}
    for ch, _, rec in iter_records([path]):
        if ch is not None:
            out.setdefault(ch.topic.rsplit("/", 1)[-1], []).append(bytes(rec.data))
    return out


def test_node_recording_is_standard_and_equals_offline(listener, tmp_path):
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=3", "record.enabled=true",
                       f"record.path={tmp_path / 'rec'}", "diagnostics.period_s=0.3")
    listener.subscribe(Float64MultiArray, node.topic("dte"))
    listener.wait_for(node.topic("dte"), 25, timeout=60)
    assert node.stop() == 0
    path = _bag_file(tmp_path / "rec")
    assert (path.parent / "metadata.yaml").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SIGTERM finished the file: summary and footer
        rec = load(path)
    assert rec.diagnostics and rec.diagnostics[0]["name"] == "gear_vib_node: simulation"
    assert_same_as_loader(path, rec, read_with_rosbags(path))
    assert_same_as_loader(path, rec, read_with_mcap_ros2(path))
    # the bag directory (metadata.yaml) reads too, with type hashes
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path.parent], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        conns = {c.topic: c for c in rd.connections}
        assert conns[f"{node.ns}/dte"].digest.startswith("RIHS01_")
        assert rd.message_count == sum(rec.message_counts.values())

    offline = tmp_path / "offline.mcap"
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.6",
                    "--out", str(offline), "--quiet"], check=True, timeout=120)
    # the same content, value for value (the CDR bytes themselves can differ: rclpy leaves
    # alignment padding uninitialised)
    live, off = _messages(path), _messages(offline)
    for topic in ("dte", "mesh_force", "friction_force", "acceleration", "spectrum"):
        n = len(off[topic])
        assert n >= 3 and len(live[topic]) >= n
        for a, b in zip(live[topic][:n], off[topic], strict=True):
            dims_a, va = decode_multiarray(a)
            dims_b, vb = decode_multiarray(b)
            assert dims_a == dims_b and np.array_equal(va, vb), f"{topic} differs"


def test_node_at_factor_0_records_inline_a_whole_run(listener, tmp_path):
    """At factor 0 the node writes its recording in the publishing thread (inline, no
    deadline to keep) and /diagnostics from the executor's: the file is whole, every
    sample of the run is in it once, in order, and it equals the offline run's."""
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=0", "record.enabled=true",
                       f"record.path={tmp_path / 'fast.mcap'}", "diagnostics.period_s=0.2")
    listener.subscribe(Float64MultiArray, node.topic("dte"))
    listener.wait_for(node.topic("dte"), 40, timeout=60)
    time.sleep(0.5)
    assert node.stop() == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # finished: summary and footer
        rec = load(tmp_path / "fast.mcap")
    t = rec.topics[f"{node.ns}/acceleration"]["t"]
    assert t.size >= 40 * 2560
    assert np.array_equal(np.round(t * FS), np.arange(t.size))  # no gap, no repeat
    assert len(rec.diagnostics) >= 2
    offline = tmp_path / "offline.mcap"
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.2",
                    "--out", str(offline), "--quiet"], check=True, timeout=120)
    live, off = _messages(tmp_path / "fast.mcap"), _messages(offline)
    for topic in ("dte", "acceleration", "tacho"):
        n = len(off[topic])  # the offline run's chunks: the live run's first
        assert n >= 3 and len(live[topic]) >= n
        for a, b in zip(live[topic][:n], off[topic], strict=True):
            assert np.array_equal(decode_multiarray(a)[1], decode_multiarray(b)[1]), topic


def test_hard_kill_loses_at_most_the_last_chunk(listener, tmp_path):
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=2", "record.enabled=true", "record.chunk_size=262144",
                       f"record.path={tmp_path / 'rec'}", "qos.dte.reliability=reliable",
                       "qos.dte.depth=100")
    listener.subscribe(Float64MultiArray, node.topic("dte"), reliable=True, depth=100)
    listener.wait_for(node.topic("dte"), 40, timeout=60)
    node.proc.send_signal(signal.SIGKILL)
    node.proc.wait(10)
    node.log.close()
    received = len(listener.messages[node.topic("dte")])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = load(_bag_file(tmp_path / "rec"))
    assert any("clean finish" in str(w.message) for w in caught)
    t = rec.topics[f"{node.ns}/dte"]["t"]
    k = np.round(t * FS).astype(int)
    assert np.array_equal(k, np.arange(k.size))  # from the start, no holes
    recorded = rec.message_counts[f"{node.ns}/dte"]
    # a 256 kB MCAP chunk holds less than one chunk of all topics (~550 kB), so at most
    # the batch being written and the one behind it are missing
    assert received - recorded <= 3, (received, recorded)
    _recover_the_bag(tmp_path / "rec", rec)


def _recover_the_bag(root: Path, killed) -> None:
    """`gear-vib recover DIR` leaves a bag that rosbags reads whole: clean files in the
    folder, the damaged one kept aside, metadata.yaml with the true counts and files."""
    import yaml
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    (bag,) = [p for p in root.iterdir() if p.is_dir()]
    res = subprocess.run([sys.executable, "-m", "gear_vib_node", "recover", str(bag)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    total = sum(killed.message_counts.values())
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == total
    assert info["relative_file_paths"] == [p.name for p in sorted(bag.glob("*.mcap"))]
    assert list(bag.glob("*.mcap.damaged")), "the original is kept"
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in info["topics_with_message_count"]}
    assert counts == killed.message_counts
    span = info["files"][0]["duration"]["nanoseconds"]
    assert span > 0 and info["duration"]["nanoseconds"] == span
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # clean now
        again = load(bag)
    assert again.message_counts == killed.message_counts
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        assert rd.message_count == total
        assert sum(1 for _ in rd.messages()) == total


def test_unwritable_record_path_is_reported_and_streaming_goes_on(listener):
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64MultiArray

    node = NodeProcess("realtime.factor=2", "record.enabled=true",
                       "record.path=/proc/gear_vib_cannot_write", "diagnostics.period_s=0.3")
    try:
        listener.subscribe(Float64MultiArray, node.topic("dte"))
        listener.subscribe(DiagnosticArray, "/diagnostics", reliable=True)
        listener.wait_for(node.topic("dte"), 10, timeout=60)
        deadline = time.monotonic() + 20
        ours = []
        while time.monotonic() < deadline and len(ours) < 5:
            ours = [s for m in listener.messages["/diagnostics"] for s in m.status
                    if s.hardware_id == node.node_name]
            time.sleep(0.1)
        values = {kv.key: kv.value for kv in ours[-1].values}
        assert int(values["errors"]) == 1  # the failure counted once
        assert "/proc/gear_vib_cannot_write" in values["last_error"]
        # asked to record and not recording: ERROR with the reason, in every report
        assert len(ours) >= 5
        for status in ours:
            vals = {kv.key: kv.value for kv in status.values}
            assert status.level in (b"\x02", 2), status
            assert vals["recording"] == "failed"
            assert "/proc/gear_vib_cannot_write" in status.message
        n = listener.count(node.topic("dte"))
        listener.wait_for(node.topic("dte"), n + 10, timeout=30)
    finally:
        assert node.stop() == 0
    assert "/proc/gear_vib_cannot_write" in node.output()


def test_replay_delivers_recorded_bytes_in_order(listener, tmp_path):
    from std_msgs.msg import Float64MultiArray

    path = tmp_path / "short.mcap"
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.4",
                    "--out", str(path), "--quiet"], check=True, timeout=120)
    recorded = _messages(path)
    ns = f"/replay{int(time.time() * 1000) % 100000}"
    got: dict[str, list[bytes]] = {}
    from rclpy.qos import QoSProfile

    for topic in ("dte", "acceleration", "spectrum"):
        def cb(data, topic=topic):
            got.setdefault(topic, []).append(bytes(data))

        listener.node.create_subscription(Float64MultiArray, f"/{topic}", cb,
                                          QoSProfile(depth=100), raw=True)
    proc = subprocess.run(
        [sys.executable, "-m", "gear_vib_node", "replay", str(path), "--rate", "2",
         "--reliable", "--delay", "15", "--topics", "/dte", "/acceleration", "/spectrum"],
        capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    time.sleep(0.5)
    for topic in ("dte", "acceleration", "spectrum"):
        n = len(got.get(topic, []))
        assert got.get(topic) == recorded[topic], (
            f"{topic}: {n} of {len(recorded[topic])} replayed messages arrived equal; "
            f"arrived per topic: { {k: len(v) for k, v in got.items()} }; {proc.stderr}")
    cols, data = table(_decode(got["dte"][0]))
    assert cols[0] == "t" and data[0, 0] == 0.0
    del ns


def _decode(raw: bytes):
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    return deserialize_message(raw, Float64MultiArray)


def test_replay_skips_the_audio_whose_type_is_not_installed(tmp_path):
    """The RawAudio channel is for Foxglove: replay publishes the rest and says so; asked
    for by name, it is an error before anything is played."""
    path = tmp_path / "audio.mcap"
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.1",
                    "--out", str(path), "--quiet", "--set", "view.audio=pinion_bearing_y"],
                   check=True, timeout=120)
    proc = subprocess.run([sys.executable, "-m", "gear_vib_node", "replay", str(path),
                           "--rate", "10", "--delay", "0.2"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "note: /audio (foxglove_msgs/msg/RawAudio) is not replayed" in proc.stderr
    assert "replayed" in proc.stderr
    bad = subprocess.run([sys.executable, "-m", "gear_vib_node", "replay", str(path),
                          "--topics", "/audio", "--delay", "0.2"], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "is not installed here" in bad.stderr
    assert "replayed" not in bad.stderr
