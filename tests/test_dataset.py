"""Labelled datasets: members on Dask, the manifest against the files, resuming, refusing
a changed spec, worker-count independence, random factors, the dry run; and the
indicators table of a dataset."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from ros_support import require_loopback_only

from gear_vib_node.batch.dataset import members_of, read_manifest, run_dataset
from gear_vib_node.batch.dataset_spec import DatasetSpec
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.recording.reader import load

# two fault states x two speeds x two seeds; 0.2 s at 1500 rpm and more: 5 revolutions
SMALL = {
    "base": {"parameters": {"mesh.stiffness_model": "potential_energy",
                            "model.fractal": False}},
    "factors": {"fault.crack_depth_mm": [0.0, 1.5], "operating.speed_rpm": [1500, 1800]},
    "replicates": {"count": 2, "first_seed": 7},
    "duration_s": 0.2,
    "transient_s": 0.05,
    "topics": ["sensor", "rotation", "tacho_pulses"],
}


def _spec(tmp_path: Path, body: dict, name: str = "spec.yaml") -> DatasetSpec:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(body))
    return DatasetSpec.read(path)


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory) -> tuple[DatasetSpec, Path]:
    require_loopback_only()  # a LocalCluster talks TCP on 127.0.0.1
    tmp = tmp_path_factory.mktemp("ds2")
    spec = _spec(tmp, SMALL)
    out = tmp / "data"
    assert run_dataset(spec, out, workers=2) == (8, 0)
    return spec, out


def test_the_manifest_lists_every_member_and_each_file_carries_its_labels(two_workers):
    spec, out = two_workers
    rows = read_manifest(out / "manifest.csv")
    assert [r["member"] for r in rows] == [f"m{i:05d}" for i in range(8)]
    assert {(r["fault"], r["crack_depth_mm"], r["speed_rpm"], r["sensor.seed"])
            for r in rows} == {(f, c, s, seed) for f, c in (("healthy", "0.0"),
                                                           ("crack", "1.5"))
                               for s in ("1500.0", "1800.0") for seed in ("7", "8")}
    assert all(r["status"] == "done" and r["spec_hash"] == spec.digest for r in rows)
    for r in rows:
        rec = load(out / r["file"], strict=True)
        assert set(rec.topics) == {"/sensor", "/rotation"}  # the spec's topics only
        assert rec.condition["crack_depth_mm"][0] == float(r["crack_depth_mm"])
        # the same number: 1500.0 in both, not 1500.0000000000002 in the file
        assert rec.condition["speed_rpm"][0] == float(r["speed_rpm"])
        assert repr(rec.condition_log[0]["speed_rpm"]) == r["speed_rpm"]
        assert rec.params["sensor.seed"] == int(r["sensor.seed"])
        assert rec.params["operating.torque_noise_seed"] == int(r["seed"])
        # each channel group's rate and rows, as the file has them
        assert (r["model_rate_hz"], r["sensor_rate_hz"]) == ("51200.0", "25600.0")
        assert rec.meta["sensor_rate_hz"] == r["sensor_rate_hz"]
        assert int(r["model_samples"]) == int(r["samples"]) == 0.2 * 51200
        assert int(r["sensor_samples"]) == rec.topics["/sensor"]["t"].size == 0.2 * 25600
        assert rec.topics["/rotation"]["t"].size == int(r["model_samples"])
        # the base's keys and where the crack sits, by dotted name
        assert (r["mesh.stiffness_model"], r["model.fractal"]) == ("potential_energy", "False")
        assert (r["fault.crack_gear"], r["fault.crack_tooth"]) == ("pinion", "0")
        assert len(rec.pulses["t"]) >= 4


def test_manifest_json_gives_every_column_its_unit_and_the_spec(two_workers):
    import json

    spec, out = two_workers
    record = json.loads((out / "manifest.json").read_text())
    columns = record["columns"]
    assert list(columns) == list(read_manifest(out / "manifest.csv")[0])  # the CSV's order
    assert all(set(c) == {"unit", "description"} and c["description"]
               for c in columns.values())
    units = {k: c["unit"] for k, c in columns.items()}
    assert (units["speed_rpm"], units["crack_depth_mm"], units["model.fractal"],
            units["sensor_rate_hz"], units["sensor_samples"], units["duration_s"],
            units["bytes"], units["fault"], units["mesh.stiffness_model"],
            units["fault.crack_tooth"]) == ("rpm", "mm", "", "Hz", "1", "s", "B", "",
                                            "", "1")
    assert record["spec"] == spec.raw and record["spec_hash"] == spec.digest


def test_the_manifest_names_where_each_fault_kind_sits(tmp_path):
    """The fixed keys of every fault kind the dataset may hold (a factor's, the base's)
    are label columns, and the base's keys; no other kind's."""
    from gear_vib_node.batch.dataset import label_columns

    spec = _spec(tmp_path, {
        "base": {"parameters": {"supports.bearing_model": "ball",
                                "fault.bearing_location": "outer"}},
        "factors": {"fault.bearing_defect_mm": [0.0, 0.5]}, "duration_s": 0.1})
    columns = label_columns(spec)
    assert {"supports.bearing_model", "fault.bearing_location", "fault.bearing_shaft",
            "bearing_defect_mm"} <= set(columns)
    assert not {"fault.bearing_defect_mm", "fault.crack_tooth"} & set(columns)
    assert len(columns) == len(set(columns))
    assert [m.labels["fault.bearing_shaft"] for m in members_of(spec)] == ["pinion"] * 2


def test_a_rerun_computes_nothing_and_a_changed_spec_is_refused(two_workers, tmp_path):
    spec, out = two_workers
    before = (out / "manifest.csv").read_bytes()
    assert run_dataset(spec, out, workers=0) == (0, 0)
    assert (out / "manifest.csv").read_bytes() == before
    changed = _spec(tmp_path, {**SMALL, "duration_s": 0.25})
    with pytest.raises(UserError, match=r"another spec \(spec.duration_s: 0.2 -> 0.25\)"):
        run_dataset(changed, out, workers=0)


def test_one_worker_gives_the_same_arrays_and_a_lost_member_is_remade(two_workers,
                                                                      tmp_path):
    spec, out = two_workers
    one = tmp_path / "one"
    assert run_dataset(spec, one, workers=1) == (8, 0)
    for r in read_manifest(out / "manifest.csv"):
        a, b = load(out / r["file"]), load(one / r["file"])
        for topic in ("/sensor", "/rotation"):
            for name, x in a.topics[topic].items():
                assert np.array_equal(x, b.topics[topic][name]), (r["member"], name)
    # a member killed before its row was written: the rerun makes it, and only it
    (one / "m00003.mcap").unlink()
    assert run_dataset(spec, one, workers=0) == (1, 0)
    x = load(one / "m00003.mcap").topics["/sensor"]["pinion_bearing_y"]
    assert np.array_equal(x, load(out / "m00003.mcap").topics["/sensor"]["pinion_bearing_y"])


def test_the_indicators_of_a_dataset_carry_its_labels(two_workers, tmp_path):
    from gear_vib_node.batch.features import read_features, write_features
    from gear_vib_node.dsp.envelope import ENVELOPE_INDICATORS
    from gear_vib_node.dsp.indicators import INDICATORS

    _, out = two_workers
    features = tmp_path / "f.csv"
    assert write_features(out, features) == 16  # 8 members x 2 sensors
    rows = read_features(features)
    assert {r["signal"] for r in rows} == {"sensor_pinion_bearing_y", "sensor_gear_bearing_y"}
    assert all(r["unit"] == "m/s^2" and r["fault"] in ("healthy", "crack") for r in rows)
    last = [*INDICATORS, *ENVELOPE_INDICATORS]  # the bearing's envelope lines follow
    assert last == list(rows[0])[-len(last):]
    assert all(np.isfinite(float(r[k])) for r in rows for k in last)
    # the pinion's root crack raises the pinion bearing's FM4 at each speed and seed
    by = {(r["speed_rpm"], r["seed"], r["fault"]): float(r["fm4"]) for r in rows
          if r["signal"] == "sensor_pinion_bearing_y"}
    for speed in ("1500.0", "1800.0"):
        for seed in ("7", "8"):
            assert by[(speed, seed, "crack")] > by[(speed, seed, "healthy")]


def test_random_factors_are_drawn_from_their_seed_within_bounds(tmp_path):
    body = {"factors": {"operating.pinion_torque": {"uniform": [40, 80], "count": 5,
                                                    "seed": 3},
                        "surface.ra_um": {"log_uniform": [0.05, 0.8], "count": 4, "seed": 3},
                        "tacho.pulses_per_rev": {"choice": [1, 60], "count": 3}},
            "replicates": {"seeds": [1, 5]}}
    a = _spec(tmp_path, body, "a.yaml")
    torque, ra, ppr = (f.values for f in a.factors)
    assert len(torque) == 5 and all(40 <= v < 80 for v in torque)
    assert len(ra) == 4 and all(0.05 <= v < 0.8 for v in ra)
    assert set(ppr) <= {1, 60}
    assert len(set(torque)) == 5 and set(torque).isdisjoint(ra)  # each factor its own key
    # the same seeds draw the same values on every read; another seed other values
    assert _spec(tmp_path, body, "b.yaml").factors == a.factors
    body["factors"]["operating.pinion_torque"]["seed"] = 4
    assert _spec(tmp_path, body, "c.yaml").factors[0].values != torque
    assert a.member_count == 5 * 4 * 3 * 2
    assert [m.seed for m in members_of(a)[:4]] == [1, 5, 1, 5]


def test_cases_are_crossed_with_the_factors_and_name_their_members(tmp_path):
    """Three cases by two speeds by two seeds: 12 members, the cases slowest; a case sets
    its own keys and leaves the others at the base's value; the manifest's labels carry
    its name and the keys it sets."""
    from gear_vib_node.batch.dataset import label_columns

    body = {"base": {"parameters": {"supports.bearing_model": "ball"}},
            "cases": {"healthy": {}, "outer_0.356": {"fault": {
                "bearing_location": "outer", "bearing_defect_mm": 0.356}},
                "unbalance": {"fault.pinion_unbalance_g_mm": 60}},
            "factors": {"operating.speed_rpm": [1000, 1800]},
            "replicates": {"count": 2}}
    spec = _spec(tmp_path, body)
    assert spec.member_count == 12
    members = members_of(spec)
    assert [m.labels["case"] for m in members[::4]] == ["healthy", "outer_0.356",
                                                       "unbalance"]
    assert [m.labels["speed_rpm"] for m in members[:4]] == [1000, 1000, 1800, 1800]
    assert [m.labels["fault"] for m in members[::4]] == ["healthy", "bearing_outer",
                                                        "unbalance"]
    outer, unbalanced = members[4].labels, members[8].labels
    assert outer["fault.bearing_location"] == "outer"
    assert outer["bearing_defect_mm"] == 0.356 and outer["pinion_unbalance_g_mm"] == 0.0
    assert unbalanced["fault.bearing_location"] == "none"
    assert unbalanced["pinion_unbalance_g_mm"] == 60.0
    cols = label_columns(spec)
    assert cols[0] == "case" and "fault.bearing_location" in cols
    assert "case" not in label_columns(_spec(tmp_path, SMALL, "plain.yaml"))


@pytest.mark.parametrize("body, match", [
    ({"cases": ["healthy"]}, r"cases: .*allowed a mapping of names to parameters"),
    ({"cases": {"a": {"fault.crack_depth": 1.0}}},
     r"cases\.a: unknown parameter 'fault\.crack_depth'\. Did you mean: fault\.crack_depth_mm"),
    ({"cases": {"a": {"sensor.seed": 3}}}, r"cases\.a\.sensor\.seed: a seed key"),
    ({"cases": {"a": {"operating.speed_rpm": 900}},
      "factors": {"operating.speed_rpm": [1000]}}, r"a factor's key too"),
    ({"cases": {"a": {"operating.speed_rpm": "900"}}}, r"'900' is text"),
    ({"cases": {"a": {"operating.speed_rpm": -1}}}, r"cases\.a\.operating\.speed_rpm: "
                                                    r".*out of range"),
    ({"cases": {"a": {"fault.crack_depth_mm": 1.0}}},
     r"member m00000 \(case a\).*needs mesh.stiffness_model potential_energy"),
    ({"factor": {}}, r"'factor': unknown entry; allowed base, cases, factors"),
    ({"factors": {"operating.speed": [1]}}, r"not a parameter\. Did you mean: "
                                            r"operating\.speed_rpm"),
    ({"factors": {"operating.speed_rpm": [1e9]}}, r"operating\.speed_rpm.*out of range"),
    ({"factors": {"operating.speed_rpm": {"normal": [1, 2], "count": 2}}},
     r"allowed one of uniform, log_uniform, choice"),
    ({"factors": {"operating.speed_rpm": {"uniform": [900, 800], "count": 2}}},
     r"lo < hi"),
    ({"factors": {"operating.speed_rpm": {"uniform": [800, 900], "count": 0}}},
     r"count: 0; allowed an integer in \[1, 10000\]"),
    ({"factors": {"fault.crack_depth_mm": [0.0, 1.0]}},
     r"member m00001 \(fault.crack_depth_mm=1.0\).*needs mesh.stiffness_model "
     r"potential_energy"),
    ({"channels": ["acc_y1"]}, r"channels: applies to format npz"),
    ({"format": "csv"}, r"format: 'csv'; allowed mcap, npz"),
    ({"topics": ["dtee"]}, r"topics: 'dtee' is not a topic"),
    ({"duration_s": 0}, r"duration_s: 0 s is out of range"),
    ({"replicates": {"seeds": [1, 1]}}, r"a seed is given twice"),
    ({"replicates": {"keys": ["sensor.rate"]}}, r"not a seed key"),
])
def test_a_bad_spec_is_refused_naming_the_entry(tmp_path, body, match):
    with pytest.raises(UserError, match=match):
        members_of(_spec(tmp_path, body))


def test_npz_members_keep_the_channels_asked_for(tmp_path):
    body = {"factors": {"operating.speed_rpm": [1500]}, "format": "npz",
            "channels": ["angle_pinion", "sensor_pinion_bearing_y"],
            "duration_s": 0.05, "transient_s": 0.0,
            "base": {"parameters": {"model.fractal": False}}}
    spec = _spec(tmp_path, body)
    out = tmp_path / "npz"
    assert run_dataset(spec, out, workers=0) == (1, 0)
    with np.load(out / "m00000.npz") as z:
        names = set(z.files)
        assert {"t", "angle_pinion", "sensor_t", "sensor_pinion_bearing_y"} <= names
        assert not names & {"dte_loa", "acc_y1", "sensor_gear_bearing_y", "tacho_pinion"}
        assert "condition_crack_depth_mm" in names and "params_json" in names
        assert z["sensor_t"].size == z["sensor_pinion_bearing_y"].size > 0
    with pytest.raises(ParamError, match=r"'acc_q' is not an npz array"):
        members_of(_spec(tmp_path, {**body, "channels": ["acc_q"]}, "bad.yaml"))


def test_the_dry_run_prints_the_members_and_the_totals_and_makes_nothing(tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({**SMALL, "base": {"parameters": {"model.fractal":
                                                                     False}},
                                    "factors": {"operating.speed_rpm": [1500, 1800]}}))
    out = tmp_path / "never"
    res = subprocess.run([sys.executable, "-m", "gear_vib_node", "dataset", "--spec",
                          str(path), "--out", str(out), "--dry-run", "--workers", "2"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    text = res.stdout
    assert "m00000" in text and "m00003" in text
    assert "4 members (4 to do), mcap; 0.25 s simulated each" in text
    assert "1 s in all" in text and "disk: about" in text
    assert "on a local cluster of 2 worker(s), 6 s of it the cluster's start-up" in text
    assert "x real time" in text
    assert not out.exists()


def test_by_default_a_small_dataset_runs_in_this_process(tmp_path, monkeypatch):
    """Without --workers, members whose work is less than a local cluster's start-up
    would save run in this process, and the run says so (two cores assumed: on one, this
    process anyway); the dry run's estimate is the same, and a cluster's includes its
    start-up."""
    from gear_vib_node.batch import cluster, dataset_plan, workload

    monkeypatch.setattr(cluster, "default_workers", lambda: 2)
    monkeypatch.setattr(workload, "default_workers", lambda: 2)
    spec = _spec(tmp_path, {"base": {"parameters": {"model.fractal": False}},
                            "factors": {"operating.speed_rpm": [1500, 1800]},
                            "duration_s": 0.05, "transient_s": 0.0, "format": "npz"})
    said: list[str] = []
    assert run_dataset(spec, tmp_path / "d", announce=said.append) == (2, 0)
    assert said[0].startswith("in this process (about ")
    assert "a local cluster would save less than its start-up, 6 s, costs" in said[0]
    p = dataset_plan.plan(spec, tmp_path / "new")
    assert (p.workers, p.where, p.start_s) == (0, "in this process", 0.0)
    assert p.wall_s == pytest.approx(p.work.total_s)
    on_two = dataset_plan.plan(spec, tmp_path / "new", workers=2)
    assert on_two.wall_s == pytest.approx(6.0 + on_two.work.per_member_s)


def test_a_cluster_is_chosen_where_it_ends_sooner_its_start_up_included(monkeypatch):
    from gear_vib_node.batch import workload
    from gear_vib_node.batch.cluster import CLUSTER_START_S, cluster_pays
    from gear_vib_node.batch.workload import Work, choose

    assert CLUSTER_START_S == 6.0
    assert not cluster_pays(11.9, 4, 2) and cluster_pays(12.1, 4, 2)  # 6 + 6.05 < 12.1
    assert not cluster_pays(100.0, 1, 2) and not cluster_pays(100.0, 8, 1)
    assert not cluster_pays(12.1, 3, 2)  # the busiest worker does 2 of the 3
    monkeypatch.setattr(workload, "default_workers", lambda: 2)
    small, large = Work(4, 0.45, 0.05, 10.0), Work(400, 1.3, 0.05, 10.0)  # 0.4 s, 72 s
    assert choose(small, None, None)[:2] == (0, "in this process")
    assert choose(large, None, None)[:2] == (2, "on a local cluster of 2 workers")
    assert choose(small, 2, None) == (2, "on a local cluster of 2 worker(s)", "")
    assert choose(large, 0, None) == (0, "in this process", "")  # as asked
    assert choose(Work(1, 100.0, 0.0, 1.0), None, None)[0] == 0  # one member


def test_the_manifest_columns_are_documented():
    from gear_vib_node.batch.dataset import MANIFEST_COLUMNS, TRAILING_COLUMNS

    doc = (Path(__file__).resolve().parents[1] / "docs" / "DATASETS.md").read_text()
    for col in (*MANIFEST_COLUMNS, *TRAILING_COLUMNS):
        assert f"`{col}`" in doc, col


def test_the_angle_from_the_keyphasor_gives_the_indicators_of_the_angle_channel(two_workers):
    """Order tracking with one pulse per revolution, linear between pulses, against the
    model's own angle: the same TSA-based indicators, within a few per cent."""
    from gear_vib_node.batch.features import _from_pulses, read_signals
    from gear_vib_node.dsp.indicators import condition_indicators

    _, out = two_workers
    path = out / "m00005.mcap"  # cracked, 1500 rpm
    exact = read_signals(path, "pinion")
    rec = load(path)
    mine = rec.pulses["shaft"] == 0
    keyed = _from_pulses(exact.signals, rec.pulses["t"][mine], rec.pulses["pulse"][mine],
                         rec.params, path, "pinion")
    t, x, _ = exact.signals["sensor_pinion_bearing_y"]
    values = []
    for source in (exact, keyed):
        inside, angle = source.angle_at(t)
        values.append(condition_indicators(x[inside], angle, 23, records=1))
    a, b = values
    for name in ("fm4", "energy_ratio", "sideband_energy_ratio", "fm0"):
        assert b[name] == pytest.approx(a[name], rel=0.05), name


def test_the_commands_make_a_dataset_and_its_features_from_a_file_or_a_manifest(tmp_path):
    """`gear-vib dataset` (in-process, no Dask) and `gear-vib indicators` on one member's
    file and on the manifest: the same numbers for that member."""
    from gear_vib_node.batch.features import read_features
    from gear_vib_node.cli import main

    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({
        "base": {"parameters": {"model.fractal": False}},
        "factors": {"operating.speed_rpm": [1500, 1800]}, "duration_s": 0.3,
        "transient_s": 0.05, "topics": ["sensor", "tacho_pulses"]}))
    out = tmp_path / "d"
    assert main(["dataset", "--spec", str(spec), "--out", str(out), "--workers", "0"]) == 0
    assert main(["indicators", str(out / "manifest.csv"), "--out",
                 str(tmp_path / "all.csv")]) == 0
    assert main(["indicators", str(out / "m00001.mcap"), "--out",
                 str(tmp_path / "one.csv"), "--signals", "sensor_gear_bearing_y"]) == 0
    every = read_features(tmp_path / "all.csv")
    one = read_features(tmp_path / "one.csv")
    assert len(every) == 4 and len(one) == 1  # two members x two sensors; one signal
    match = next(r for r in every if r["member"] == "m00001"
                 and r["signal"] == "sensor_gear_bearing_y")
    assert match["speed_rpm"] == "1800.0" and "speed_rpm" not in one[0]
    assert one[0]["fm4"] == match["fm4"]
    # the angle came from the keyphasor alone: the rotation topic was not recorded
    assert "/rotation" not in load(out / "m00001.mcap").topics
    assert main(["indicators", str(out / "m00001.mcap"), "--out", str(tmp_path / "x.csv"),
                 "--signals", "acc_y1"]) == 2
