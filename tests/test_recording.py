"""MCAP recordings without a ROS graph: offline recording, independent readers, splits,
truncation, recovery, bad input, and the sample recordings."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from gear_vib_node.batch.features import read_signals
from gear_vib_node.contract.channels import npz_channel
from gear_vib_node.contract.wire import decode_multiarray
from gear_vib_node.recording.reader import RecordingError, load
from gear_vib_node.recording.tools import info, recover

ROOT = Path(__file__).resolve().parents[1]
FS = 51200.0


def simulate(out: Path, *sets: str, duration: float = 0.3) -> None:
    cmd = [sys.executable, "-m", "gear_vib_node", "simulate", "--duration", str(duration),
           "--out", str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


@pytest.fixture(scope="module")
def offline(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    simulate(path, "record.chunk_size=262144")
    return path


def read_with_rosbags(path: Path) -> dict[str, list]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((stamp, msg))
    return out


def read_with_mcap_ros2(path: Path) -> dict[str, list]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def assert_same_as_loader(path: Path, rec, decoded: dict[str, list]) -> None:
    for topic, cols in rec.topics.items():
        msgs = decoded[topic]
        names = [c.split("[")[0] for c in msgs[0][1].layout.dim[1].label.split(",")]
        table = np.concatenate([np.asarray(m.data).reshape(-1, len(names)) for _, m in msgs])
        for i, name in enumerate(names):
            assert np.array_equal(table[:, i], cols[name]), (path, topic, name)
        # log_time is the first sample's time on the recording epoch: start + t
        assert rec.start_ns > 1.5e18  # a real date (after 2017), not 1970
        assert [t for t, _ in msgs] == [rec.start_ns + int(round(m.data[0] * 1e9))
                                        for _, m in msgs]
    for topic, spec in rec.spectra.items():
        msgs = decoded[topic]
        last = np.asarray(msgs[-1][1].data).reshape(-1, msgs[-1][1].layout.dim[1].size)
        assert np.array_equal(last[:, 0], spec["frequency"])
        assert np.array_equal(last[:, 1], spec["acc_x1"][-1])


def test_offline_recording_is_read_alike_by_independent_readers(offline):
    rec = load(offline)
    from gear_vib_node.contract.topics import sample_topics

    assert set(rec.topics) == {"/" + s.name for s in sample_topics()} | {"/tacho", "/sensor"}
    assert set(rec.pulses) == {"t", "shaft", "pulse"}
    assert "/rotation" in rec.topics
    assert rec.topics["/dte"]["t"].size == int(0.3 * FS)
    assert_same_as_loader(offline, rec, read_with_rosbags(offline))
    assert_same_as_loader(offline, rec, read_with_mcap_ros2(offline))


def test_recording_follows_rosbag2_conventions(offline):
    from mcap.reader import make_reader

    with open(offline, "rb") as fh:
        reader = make_reader(fh)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2"
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg"
        fma = next(s for s in summary.schemas.values()
                   if s.name == "std_msgs/msg/Float64MultiArray").data.decode()
        assert "=" * 80 + "\nMSG: std_msgs/MultiArrayLayout" in fma
        assert "MSG: std_msgs/MultiArrayDimension" in fma
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert "reliability:" in ch.metadata["offered_qos_profiles"]
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert "gear_vib_node" in meta
        assert meta["gear_vib_node"]["model_kind"] == "present"
        # compressed where it pays (record.compress_min_saving): the tachometer's levels
        # and the forces shrink, the DTE and the accelerations by 7 % only
        kinds: dict[str, set[str]] = {}
        for ci in summary.chunk_indexes:
            for cid in ci.message_index_offsets:
                kinds.setdefault(summary.channels[cid].topic, set()).add(ci.compression)
        assert kinds["/tacho"] == kinds["/mesh_force"] == kinds["/rotation"] == {"zstd"}
        assert kinds["/dte"] == kinds["/acceleration"] == {""}
        # read in file order (as replay does), time never steps back a chunk (0.05 s):
        # a batch's chunks of one kind do not span those of the next batch
        latest, back = 0, 0
        for _, _, m in reader.iter_messages(log_time_order=False):
            latest = max(latest, m.log_time)
            back = max(back, latest - m.log_time)
        assert back < 0.05e9
    rec = load(offline)
    assert rec.params is not None and rec.params["operating.speed_rpm"] == 1000.0


def test_mcap_and_npz_give_identical_arrays(tmp_path):
    sets = ("operating.speed_rpm=1300", "surface.ra_um=0.3")
    simulate(tmp_path / "x.mcap", *sets, duration=0.2)
    simulate(tmp_path / "x.npz", *sets, duration=0.2)
    rec = load(tmp_path / "x.mcap")
    npz = np.load(tmp_path / "x.npz")
    n = 0
    for topic, cols in rec.topics.items():
        prefix = "sensor_" if topic == "/sensor" else ""  # its own rate and time column
        for name, arr in cols.items():
            assert np.array_equal(arr, npz[prefix + name]), name
            n += 1
    assert n >= 23 and rec.topics["/sensor"]["t"].size > 0
    for name, arr in rec.condition.items():
        assert np.array_equal(arr, npz[f"condition_{name}"]), name
    assert rec.condition["speed_rpm"].tolist() == [1300.0] * 4


def test_the_files_say_their_rates_and_units(offline, tmp_path):
    """The npz's units_json gives every numeric array its unit, the channel vocabulary's;
    the npz and the MCAP metadata give the sensor's rate beside the model's (which is not
    the sensor's), and the sensor has duration x that rate rows. No sensor, no rate."""
    simulate(tmp_path / "x.npz", duration=0.1)
    simulate(tmp_path / "none.npz", "sensor.locations=", duration=0.05)
    with np.load(tmp_path / "x.npz") as z:
        units = json.loads(str(z["units_json"]))
        numeric = {k for k in z.files if z[k].dtype.kind in "fi"}
        assert set(units) == numeric
        assert all(units[k] == npz_channel(k).unit for k in numeric if npz_channel(k))
        assert (units["dte_loa"], units["sensor_pinion_bearing_y"], units["pulse_t"],
                units["condition_speed_rpm"], units["sensor_rate_hz"]) == (
                    "m", "m/s^2", "s", "rpm", "Hz")
        assert float(z["sample_rate_hz"]) == FS and float(z["sensor_rate_hz"]) == FS / 2
        assert z["sensor_t"].size == 0.1 * FS / 2
    # the indicators take the sensor's columns, not its 0-d rate
    sensors = {k: v[2] for k, v in read_signals(tmp_path / "x.npz", "pinion").signals.items()
               if k.startswith("sensor_")}
    assert sensors == {"sensor_pinion_bearing_y": "m/s^2", "sensor_gear_bearing_y": "m/s^2"}
    meta = load(offline).meta
    assert (meta["sample_rate_hz"], meta["sensor_rate_hz"]) == ("51200.0", "25600.0")
    assert load(offline).topics["/sensor"]["t"].size == 0.3 * FS / 2
    with np.load(tmp_path / "none.npz") as z:
        assert "sensor_rate_hz" not in z.files and "sensor_t" not in z.files
        assert "sensor_rate_hz" not in json.loads(str(z["units_json"]))


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_compressions(tmp_path, compression):
    path = tmp_path / "c.mcap"
    simulate(path, f"record.compression={compression}", duration=0.1)
    # where it pays (the DTE, say, is not worth compressing), or everywhere at 0
    assert set(info(path).compression) == {"", compression} - {"none"}
    simulate(path, f"record.compression={compression}", "record.compress_min_saving=0",
             duration=0.1)
    assert set(info(path).compression) == {"" if compression == "none" else compression}
    assert load(path).topics["/dte"]["t"].size == int(0.1 * FS)


def test_split_set_loads_as_one_series(tmp_path):
    path = tmp_path / "s.mcap"
    simulate(path, "record.split_duration_s=0.1", duration=0.35)
    # the first part keeps the name asked for, the later ones are numbered
    files = [path, *sorted(tmp_path.glob("s_*.mcap"))]
    assert [f.name for f in files] == ["s.mcap", "s_1.mcap", "s_2.mcap", "s_3.mcap"]
    rec = load(path)
    k = np.round(rec.topics["/acceleration"]["t"] * FS).astype(int)
    assert np.array_equal(k, np.arange(k.size)) and k.size == int(0.35 * FS)
    # one file alone is part of the series
    assert load(files[1]).topics["/dte"]["t"][0] == pytest.approx(0.1, abs=0.051)
    # and by size
    simulate(tmp_path / "z.mcap", "record.split_size_mb=1", duration=0.3)
    assert len(list(tmp_path.glob("z_*.mcap"))) >= 2
    assert load(tmp_path / "z.mcap").topics["/dte"]["t"].size == int(0.3 * FS)
    # a part of another run beside them is not taken for one of this run's parts
    simulate(tmp_path / "other.mcap", duration=0.05)
    (tmp_path / "other.mcap").rename(tmp_path / "z_9.mcap")
    assert load(tmp_path / "z.mcap").topics["/dte"]["t"].size == int(0.3 * FS)


def _truncate(src: Path, dst: Path, keep: float) -> None:
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * keep)])


def test_truncated_file_loads_complete_chunks_and_recovers(offline, tmp_path):
    cut = tmp_path / "cut.mcap"
    _truncate(offline, cut, 0.6)
    with pytest.warns(UserWarning, match="clean finish"):
        rec = load(cut)
    full = load(offline)
    t, t_full = rec.topics["/dte"]["t"], full.topics["/dte"]["t"]
    assert 0 < t.size < t_full.size
    assert np.array_equal(t, t_full[: t.size])  # a prefix, nothing garbled
    with pytest.raises(RecordingError, match="clean finish"):
        load(cut, strict=True)
    fixed = tmp_path / "fixed.mcap"
    n, _ = recover(cut, fixed)
    assert n == sum(rec.message_counts.values())
    from mcap.reader import SeekingReader

    with open(fixed, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
        assert summary is not None and summary.statistics.message_count == n
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = load(fixed)
    assert np.array_equal(again.topics["/dte"]["t"], t)
    assert again.params is not None
    assert cut.stat().st_size == int(offline.stat().st_size * 0.6)  # the source is untouched


def test_recover_refuses_to_overwrite(offline, tmp_path):
    dst = tmp_path / "copy.mcap"
    dst.write_bytes(b"keep me")
    with pytest.raises(RecordingError, match="exists"):
        recover(offline, dst)
    assert dst.read_bytes() == b"keep me"


def test_iterator_yields_every_chunk(offline):
    from gear_vib_node.recording.reader import iter_chunks

    msgs = list(iter_chunks(offline, topics=["/dte"]))
    t = np.concatenate([m.columns()["t"] for m in msgs])
    assert np.array_equal(t, load(offline).topics["/dte"]["t"])


def test_cdr_decoder_matches_rclpy():
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="sample", size=3, stride=6),
                      MultiArrayDimension(label="t[s],x[m]", size=2, stride=2)]
    msg.data = [0.0, 1.5, 1.0, -2.5, 2.0, 3.25]
    dims, values = decode_multiarray(serialize_message(msg))
    assert dims == [("sample", 3, 6), ("t[s],x[m]", 2, 2)]
    assert values.tolist() == list(msg.data)


@pytest.mark.parametrize("make,match", [
    (lambda p: p.write_text("this is not mcap\n" * 10), "not an MCAP file"),
    (lambda p: p.write_bytes(b"\x89MC"), "not an MCAP file"),
    (lambda p: p.mkdir(), "no .mcap files"),
    (lambda p: None, "no such file"),
])
def test_bad_inputs_give_clear_errors(tmp_path, make, match):
    bad = tmp_path / "bad.mcap" if match != "no .mcap files" else tmp_path / "emptydir"
    make(bad)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(RecordingError, match=match):
        load(bad)
    res = subprocess.run([sys.executable, "-m", "gear_vib_node", "info", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and str(bad) in res.stderr and "Traceback" not in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written, or lost


def test_unwritable_output_path_is_a_clear_error(tmp_path):
    res = subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration",
                          "0.1", "--out", "/proc/nope/x.mcap", "--quiet"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "/proc/nope" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("name", ["healthy.mcap", "rough.mcap", "cracked.mcap"])
def test_sample_recordings_still_load(name):
    path = ROOT / "recordings" / name
    rec = load(path)
    assert rec.params is not None and rec.topics["/acceleration"]["t"].size > 5000
    assert path.stat().st_size < 5e6
    ra = rec.params["surface.ra_um"]
    assert ra == (0.6 if name == "rough.mcap" else 0.1)
    crack = 1.5 if name == "cracked.mcap" else 0.0
    assert [r["crack_depth_mm"] for r in rec.condition_log] == [crack]
    assert np.all(rec.condition["crack_depth_mm"] == crack)


def _rclpy_multiarray(spec, rows):
    """The same array built as an rclpy message, for comparison."""
    import array

    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from gear_vib_node.contract.topics import layout_dims

    msg = Float64MultiArray()
    for d in layout_dims(spec, rows.shape[0]):
        msg.layout.dim.append(MultiArrayDimension(label=d.label, size=d.size, stride=d.stride))
    msg.data = array.array("d", rows.tobytes())
    return msg


def test_numpy_cdr_encoder_equals_rclpy_serialiser():
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Float64MultiArray

    from gear_vib_node.contract.topics import load_topics
    from gear_vib_node.runtime.pipeline import array_bytes

    rng = np.random.default_rng(5)
    for spec in load_topics().values():
        if not spec.channels:
            continue
        for rows in (1, 3, 2560):
            data = rng.normal(size=(rows, len(spec.channels)))
            ours = array_bytes(spec, data)
            ref = _rclpy_multiarray(spec, data)
            theirs = serialize_message(ref)
            assert len(ours) == len(theirs)
            back = deserialize_message(ours, Float64MultiArray)
            assert back.layout == ref.layout
            assert np.array_equal(np.asarray(back.data), data.ravel())
            # byte for byte where rclpy writes defined bytes (it leaves padding unset)
            d_ours, v_ours = decode_multiarray(ours)
            d_theirs, v_theirs = decode_multiarray(theirs)
            assert d_ours == d_theirs and np.array_equal(v_ours, v_theirs)
            assert ours[-data.size * 8:] == theirs[-data.size * 8:]


def test_samples_written_into_their_message_are_the_encoders_bytes():
    """The stream writes each sample topic's values straight into its message
    (streaming.sample_bytes): the same bytes as encoding the table's columns, which
    rclpy reads back, for a chunk from the solver, one in Fortran order and an empty one."""
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    from gear_vib_node.config.params import Params
    from gear_vib_node.contract.topics import column_indices, sample_topics
    from gear_vib_node.numerics.simulation import Chunk, Simulation
    from gear_vib_node.runtime.pipeline import array_bytes, sample_bytes

    chunk = Simulation(Params.resolve()).run_samples(257)
    fortran = Chunk(chunk.first_index, chunk.t, chunk.states, np.asfortranarray(chunk.values),
                    chunk.params)
    empty = Chunk(0, chunk.t[:0], chunk.states[:0], chunk.values[:0], chunk.params)
    for c in (chunk, fortran, empty):
        for spec in sample_topics():
            cols = column_indices(spec)
            ours = sample_bytes(spec, c, cols)
            assert bytes(ours) == array_bytes(spec, c.table()[:, cols]), spec.name
            back = deserialize_message(bytes(ours), Float64MultiArray)
            assert np.array_equal(np.asarray(back.data).reshape(len(c), cols.size),
                                  c.table()[:, cols])


def test_clock_and_diagnostics_cdr_equal_rclpy():
    """The ROS-free encoders of /clock and /diagnostics against rclpy's serialiser, and
    the ROS-free decoder against both."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock

    from gear_vib_node.contract.wire import (
        Status,
        decode_clock,
        decode_diagnostics,
        encode_clock,
        encode_diagnostics,
    )

    ns = 1_765_596_253_123_456_789
    clock = encode_clock(ns)
    back = deserialize_message(clock, Clock)
    assert back.clock.sec * 10**9 + back.clock.nanosec == ns == decode_clock(clock)
    assert clock == serialize_message(back)
    statuses = [Status("WARN", "gear_vib_node: simulation", "chunks overran", "/t/node",
                       (("sim_time_s", "1.25"), ("last_error", ""), ("ü", "é"))),
                Status("OK", "second", "", "", ())]
    ours = encode_diagnostics(ns, statuses)
    msg = deserialize_message(ours, DiagnosticArray)
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == ns
    assert [(s.name, s.message, s.hardware_id) for s in msg.status] == [
        (s.name, s.message, s.hardware_id) for s in statuses]
    assert msg.status[0].level in (b"\x01", 1) and [(kv.key, kv.value) for kv in
                                                    msg.status[0].values] == list(
        statuses[0].values)
    ref = DiagnosticArray(status=[DiagnosticStatus(
        level=DiagnosticStatus.WARN, name=statuses[0].name, message=statuses[0].message,
        hardware_id=statuses[0].hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in statuses[0].values]),
        DiagnosticStatus(level=DiagnosticStatus.OK, name="second")])
    ref.header.stamp = msg.header.stamp
    assert len(serialize_message(ref)) == len(ours)
    assert decode_diagnostics(serialize_message(ref)) == (ns, statuses)


def test_record_topics_selects_what_is_recorded(tmp_path):
    path = tmp_path / "some.mcap"
    simulate(path, "record.topics=dte,spectrum", duration=0.25)
    rec = load(path)
    assert set(rec.topics) == {"/dte"} and set(rec.spectra) == {"/spectrum"}
    # the ground truth is always recorded: one condition row per chunk
    assert rec.condition["t"].size == 5 and rec.condition_log[0]["speed_rpm"] == 1000.0
    assert rec.topics["/dte"]["t"].size == int(0.25 * FS)


def test_free_disk_guard_stops_recording_cleanly(tmp_path, monkeypatch):
    """Once the disk has less than record.min_free_mb free, the recorder finishes the file
    and refuses more: what was written stays readable, and the reason names the guard."""
    import shutil

    from gear_vib_node.config.params import Params
    from gear_vib_node.config.runmeta import RunMeta
    from gear_vib_node.errors import RecorderError
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.recording.writer import McapRecorder, RecordOptions
    from gear_vib_node.runtime.outlets import absolute, topic_qos
    from gear_vib_node.runtime.pipeline import StreamMessages

    params = Params.resolve(overrides={"record.min_free_mb": 100.0})
    sim = Simulation(params)
    messages = StreamMessages(params)
    real = shutil.disk_usage
    free = {"bytes": 10**12}
    monkeypatch.setattr(shutil, "disk_usage",
                        lambda p: real(p)._replace(free=free["bytes"]))
    path = tmp_path / "guarded.mcap"
    rec = McapRecorder(path, RecordOptions.of(params), RunMeta.of(params),
                       topic_qos(params, "/"))
    written = 0
    with pytest.raises(RecorderError, match="record.min_free_mb"):
        for i in range(200):
            if i == 30:
                free["bytes"] = 50 * 10**6  # the disk fills up
            rec.write_batch([absolute(m, "/") for m in messages.chunk(sim.run_samples(
                params.samples_per_chunk))])
            written += 1
    assert 30 <= written < 60  # it stopped within the check interval
    back = load(path)  # finished cleanly: summary and index, nothing torn
    assert back.truncated == [] and back.message_counts["/dte"] == written
    # and a run that starts below the guard does not record at all
    with pytest.raises(RecorderError, match="MB free"):
        McapRecorder(tmp_path / "never.mcap", RecordOptions.of(params), RunMeta.of(params),
                     topic_qos(params, "/"))
    assert not (tmp_path / "never.mcap").exists()


def test_bag_metadata_lists_every_file_in_bounded_memory(tmp_path):
    """metadata.yaml of a bag of many splits: the true spans and counts of every file and
    the one being written, parsed back by PyYAML; and writing it builds no per-file
    objects (their high-water mark grew the node's memory with every split)."""
    import tracemalloc

    import yaml

    from gear_vib_node.recording.bag import (
        FileStats,
        FileTable,
        TopicMeta,
        bag_info,
        qos_yaml,
        write_metadata,
    )

    topics = {f"/gear/t{i}": TopicMeta("std_msgs/msg/Float64MultiArray",
                                       qos_yaml("reliable", 10), "RIHS01_" + "0" * 64)
              for i in range(30)}
    table = FileTable(lambda i: f"my bag: 1_{i}.mcap")  # a name YAML must quote
    n_files = 2000
    for i in range(n_files):
        stats = FileStats(tmp_path / "x")
        for k, topic in enumerate(topics):
            for _ in range(1 + (i + k) % 3):
                stats.add(topic, 10**18 + i * 10**9 + k, 8)
        table.add(stats)
    current = FileStats(tmp_path / "x")
    current.add("/gear/t0", 10**18 + n_files * 10**9, 8)
    info = bag_info(table, topics, {"gear_vib_node.version": "1"}, current)
    tracemalloc.start()
    write_metadata(tmp_path, info)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 300_000, f"writing metadata.yaml peaked at {peak / 1e3:.0f} kB"
    got = yaml.safe_load((tmp_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert got["relative_file_paths"][-1] == f"my bag: 1_{n_files}.mcap"
    assert len(got["files"]) == n_files + 1
    f7 = got["files"][7]
    assert f7["path"] == "my bag: 1_7.mcap"
    assert f7["starting_time"]["nanoseconds_since_epoch"] == 10**18 + 7 * 10**9
    assert f7["duration"]["nanoseconds"] == 29
    assert f7["message_count"] == sum(1 + (7 + k) % 3 for k in range(30))
    assert got["duration"]["nanoseconds"] == n_files * 10**9
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in got["topics_with_message_count"]}
    assert counts["/gear/t0"] == sum(1 + i % 3 for i in range(n_files)) + 1
    assert got["message_count"] == sum(counts.values()) == sum(
        f["message_count"] for f in got["files"])
    assert got["custom_data"] == {"gear_vib_node.version": "1"}
    assert yaml.safe_load(got["topics_with_message_count"][0]["topic_metadata"][
        "offered_qos_profiles"])[0]["depth"] == 10


class _SlowRecorder:
    """A McapRecorder's interface that takes its time and fails on one batch."""

    def __init__(self, fail_on: str = ""):
        import threading

        self.target = Path("slow.mcap")
        self.written: list[str] = []
        self.threads: list[str] = []
        self.fail_on = fail_on
        self.closed = False
        self._threading = threading

    def write_batch(self, batch):
        import time

        from gear_vib_node.errors import RecorderError

        time.sleep(0.01)
        if batch[0].topic == self.fail_on:
            raise RecorderError(f"{self.target}: disk full")
        self.written.append(batch[0].topic)
        self.threads.append(self._threading.current_thread().name)

    def close(self):
        self.closed = True


def _batch(name: str):
    from gear_vib_node.contract.wire import MULTIARRAY_TYPE, Serialized

    return [Serialized(name, MULTIARRAY_TYPE, b"x", 0)]


def test_inline_batches_are_written_after_the_queued_ones_in_the_callers_thread():
    """A stream at factor 0 writes inline (node._emit): what was queued before goes
    first, then the batch in the caller's own thread, so the file stays in order."""
    import threading

    from gear_vib_node.recording.writer import BackgroundRecorder

    slow = _SlowRecorder()
    rec = BackgroundRecorder(slow)
    for i in range(5):
        rec.write_batch(_batch(f"/q{i}"))
    rec.write_batch(_batch("/inline"), inline=True)
    assert slow.written == [f"/q{i}" for i in range(5)] + ["/inline"]
    assert slow.threads[-1] == threading.current_thread().name
    assert set(slow.threads[:-1]) == {"recorder"}
    rec.write_batch(_batch("/after"))
    rec.close()
    assert slow.written[-1] == "/after" and slow.closed


def test_an_inline_failure_is_raised_at_once_and_later_batches_are_dropped():
    from gear_vib_node.errors import RecorderError
    from gear_vib_node.recording.writer import BackgroundRecorder

    slow = _SlowRecorder(fail_on="/bad")
    rec = BackgroundRecorder(slow)
    rec.write_batch(_batch("/ok"))
    with pytest.raises(RecorderError, match="disk full"):
        rec.write_batch(_batch("/bad"), inline=True)
    with pytest.raises(RecorderError):
        rec.write_batch(_batch("/later"))
    with pytest.raises(RecorderError):
        rec.close()
    assert slow.written == ["/ok"] and slow.closed
