"""gear-vib export (docs/DATASETS.md, Export): each format read back with its own library
alone gives every member's samples, labels, rates and units; holdout splits hold and no
member is in two splits; bad arguments are one line; the loading recipes of the doc run.

One tiny dataset (4 npz members of 0.2 s with two sensors) and one of 2 MCAP members are
made once for the module, in-process, and exported once per format. The reference is the
member files themselves (np.load, the recording reader), the units the channel
vocabulary's and the rates each member's own parameters.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from scipy.io import loadmat
from scipy.signal import resample_poly

from gear_vib_node.cli import main
from gear_vib_node.contract.channels import CONDITION, SENSOR

ROOT = Path(__file__).resolve().parents[1]
SENSORS = ["pinion_bearing.y", "gear_bearing.y"]
CHANNELS = ["sensor_pinion_bearing_y", "sensor_gear_bearing_y"]
TINY = {"base": {"parameters": {"mesh.stiffness_model": "potential_energy",
                                "sensor.locations": SENSORS}},
        "factors": {"fault.crack_depth_mm": [0.0, 1.0], "operating.speed_rpm": [1500, 1800]},
        "duration_s": 0.2, "transient_s": 0.02, "format": "npz"}
MCAP = {"base": {"parameters": {"sensor.locations": SENSORS}},
        "factors": {"operating.speed_rpm": [800, 1200]}, "duration_s": 0.05,
        "transient_s": 0.02, "format": "mcap", "topics": ["sensor", "rotation"]}
HOLD = ["--holdout", "speed_rpm=1800"]
WINDOW, HOP = 0.05, 0.025  # s, tiny-windows


def cli(*argv: str) -> None:
    """``gear-vib ARGV`` in this process; it must succeed."""
    assert main(list(argv)) == 0, argv


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    """The folder of docs/DATASETS.md's recipes: tiny, its exports and features.csv."""
    tmp = tmp_path_factory.mktemp("export")
    for name, spec in (("tiny", TINY), ("mcap", MCAP)):
        (tmp / f"{name}.yaml").write_text(yaml.safe_dump(spec))
        cli("dataset", "--spec", str(tmp / f"{name}.yaml"), "--out", str(tmp / name),
            "--workers", "0")
    with contextlib.chdir(tmp):
        for fmt in ("parquet", "hdf5", "cwru"):
            cli("export", "tiny", "--format", fmt, "--out", f"tiny-{fmt}", *HOLD)
        cli("export", "tiny", "--format", "parquet", "--out", "tiny-windows", "--window-s",
            str(WINDOW), "--hop-s", str(HOP), *HOLD)
        cli("export", "mcap", "--format", "parquet", "--out", "mcap-parquet",
            "--holdout", "speed_rpm=1200", "--dtype", "float64")
        cli("indicators", "tiny", "--out", "features.csv")
    return tmp


def manifest(folder: Path) -> dict[str, dict[str, str]]:
    with open(folder / "manifest.csv", newline="") as fh:
        return {r["member"]: r for r in csv.DictReader(fh)}


def member(work: Path, mid: str) -> tuple[dict, dict]:
    """A tiny member's arrays and parameters, straight from its npz."""
    with np.load(work / "tiny" / f"{mid}.npz") as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(str(arrays["params_json"]))


def sensor_rate(params: dict) -> float:
    return params["output.sample_rate_hz"] / params["sensor.decimation"]


def unit(channel: str) -> str:
    return SENSOR[channel.removeprefix("sensor_")].unit


def held_out(row: dict[str, str]) -> bool:
    return float(row["speed_rpm"]) == 1800.0


# ---- each format, read back with its own library -----------------------------------------
def test_parquet_gives_each_members_samples_labels_rates_and_units(work):
    table = pq.read_table(work / "tiny-parquet")
    rows = manifest(work / "tiny")
    assert table.num_rows == len(rows) == 4
    meta = json.loads(table.schema.metadata[b"gear_vib_node"])
    for r in table.to_pylist():
        arrays, params = member(work, r["member"])
        for c in CHANNELS:
            x = np.asarray(r[c], dtype=np.float32)
            np.testing.assert_allclose(x, arrays[c], rtol=2**-23, atol=0)
            field = table.schema.field(c)
            assert str(field.type.value_type) == "float"
            assert field.metadata[b"unit"].decode() == unit(c)
            assert float(field.metadata[b"sample_rate_hz"]) == sensor_rate(params)
            assert meta["channels"][c] == {"unit": unit(c), "sample_rate_hz": sensor_rate(params)}
        src = rows[r["member"]]
        assert r["fault"] == src["fault"] and r["speed_rpm"] == float(src["speed_rpm"])
        assert r["crack_depth_mm"] == float(src["crack_depth_mm"])
        assert r["start_s"] == arrays["sensor_t"][0] and r["window"] == 0
        assert r["split"] == ("test" if held_out(src) else "train")
    assert table.schema.field("speed_rpm").metadata[b"unit"].decode() == CONDITION[
        "speed_rpm"].unit
    assert meta["spec"]["factors"] == TINY["factors"]
    assert meta["parameters"]["mesh.stiffness_model"] == "potential_energy"
    assert "operating.speed_rpm" in meta["varying_parameters"]


def test_parquet_windows_are_the_members_samples_at_their_hop(work):
    table = pq.read_table(work / "tiny-windows")
    for mid in manifest(work / "tiny"):
        arrays, params = member(work, mid)
        rate = sensor_rate(params)
        n, h = round(WINDOW * rate), round(HOP * rate)
        mine = [r for r in table.to_pylist() if r["member"] == mid]
        x = arrays["sensor_gear_bearing_y"]
        assert len(mine) == (x.size - n) // h + 1 > 1
        for r in mine:
            k = r["window"]
            np.testing.assert_array_equal(np.asarray(r["sensor_gear_bearing_y"]),
                                          x[k * h:k * h + n].astype(np.float32))
            assert math.isclose(r["start_s"], arrays["sensor_t"][k * h], rel_tol=1e-12)


def test_parts_end_at_a_members_end_and_the_folder_reads_whole(work, tmp_path):
    out = tmp_path / "parts"
    whole = pq.read_table(work / "tiny-windows")
    per_member = whole.num_rows // len(set(whole["member"].to_pylist()))
    # a part closes at the member that reaches its rows: two members a part
    cli("export", str(work / "tiny"), "--format", "parquet", "--out", str(out), "--window-s",
        str(WINDOW), "--hop-s", str(HOP), "--rows-per-file", str(2 * per_member - 1), *HOLD)
    with open(out / "_manifest.csv", newline="") as fh:
        part_of = {r["member"]: r["export_file"] for r in csv.DictReader(fh)}
    parts = sorted(p.name for p in out.glob("*.parquet"))
    assert parts == ["part-00000.parquet", "part-00001.parquet"]
    assert sorted(set(part_of.values())) == parts
    for part in parts:
        members = set(pq.read_table(out / part)["member"].to_pylist())
        assert members == {m for m, p in part_of.items() if p == part} and len(members) == 2
    assert pq.read_table(out).equals(pq.read_table(work / "tiny-windows"))


def test_an_mcap_members_export_is_what_the_reader_loads(work):
    from gear_vib_node.recording.reader import load

    table = pq.read_table(work / "mcap-parquet")
    assert str(table.schema.field("sensor_pinion_bearing_y").type.value_type) == "double"
    for r in table.to_pylist():
        rec = load(work / "mcap" / f"{r['member']}.mcap")
        for c in CHANNELS:
            np.testing.assert_array_equal(np.asarray(r[c]),
                                          rec.topics["/sensor"][c.removeprefix("sensor_")])
            assert rec.units["/sensor"][c.removeprefix("sensor_")] == unit(c)
        assert r["split"] == ("test" if r["speed_rpm"] == 1200.0 else "train")


def test_hdf5_gives_each_members_samples_labels_rates_and_units(work):
    rows = manifest(work / "tiny")
    with h5py.File(work / "tiny-hdf5" / "dataset.h5", "r") as f:
        assert list(f["members"]) == list(rows)
        for mid, src in rows.items():
            g = f["members"][mid]
            arrays, params = member(work, mid)
            assert list(g) == CHANNELS
            for c in CHANNELS:
                d = g[c]
                assert d.dtype == np.float32 and d.chunks and d.compression == "gzip"
                np.testing.assert_array_equal(d[:], arrays[c].astype(np.float32))
                assert d.attrs["unit"] == unit(c)
                assert d.attrs["sample_rate_hz"] == sensor_rate(params)
                assert d.attrs["t0_s"] == arrays["sensor_t"][0]
            assert g.attrs["fault"] == src["fault"]
            assert g.attrs["crack_depth_mm"] == float(src["crack_depth_mm"])
            assert g.attrs["split"] == ("test" if held_out(src) else "train")
            assert json.loads(g.attrs["parameters"]) == params
        table = f["manifest"]
        assert list(table["member"].asstr()[:]) == list(rows)
        assert list(table["speed_rpm"][:]) == [float(r["speed_rpm"]) for r in rows.values()]
        assert table["speed_rpm"].attrs["unit"] == "rpm"
        assert json.loads(f.attrs["gear_vib_node"])["channels"]["sensor_gear_bearing_y"][
            "unit"] == unit("sensor_gear_bearing_y")


def test_cwru_files_are_the_sensors_resampled_in_cwrus_layout(work):
    rows = manifest(work / "tiny")
    with open(work / "tiny-cwru" / "_index.csv", newline="") as fh:
        index = {r["member"]: r for r in csv.DictReader(fh)}
    for i, (mid, src) in enumerate(rows.items()):
        arrays, params = member(work, mid)
        ident = f"{i:03d}"
        mat = loadmat(work / "tiny-cwru" / f"{ident}.mat")
        assert {k for k in mat if not k.startswith("__")} == {
            f"X{ident}_DE_time", f"X{ident}_FE_time", f"X{ident}RPM"}
        assert mat[f"X{ident}RPM"].shape == (1, 1)
        assert mat[f"X{ident}RPM"].item() == float(src["speed_rpm"])
        assert sensor_rate(params) * 15 / 32 == 12000.0
        for end, c in (("DE", CHANNELS[0]), ("FE", CHANNELS[1])):
            col = mat[f"X{ident}_{end}_time"]
            assert col.shape == (math.ceil(arrays[c].size * 15 / 32), 1)
            assert col.dtype == np.float64
            np.testing.assert_allclose(col[:, 0], resample_poly(arrays[c], 15, 32),
                                       rtol=1e-12, atol=1e-9)
        assert index[mid]["cwru_id"] == ident and index[mid]["file"] == f"{ident}.mat"
        assert index[mid]["unit"] == unit(CHANNELS[0]) and index[mid]["rate_hz"] == "12000.0"
        assert index[mid]["fault"] == src["fault"]


def test_the_resampling_filters_out_what_would_alias(tmp_path):
    """A tone above 6 kHz (the 12 kHz file's Nyquist) is gone, one below is kept."""
    from gear_vib_node.batch.export.cwru import resampled
    from gear_vib_node.batch.export.members import Stream

    t = np.arange(25600) / 25600
    for f_hz, kept in ((1000.0, True), (9000.0, False)):
        y = resampled(Stream("x", np.sin(2 * np.pi * f_hz * t), "m/s^2", 25600.0, 0.0), 12000)
        rms = np.sqrt(np.mean(y[200:-200] ** 2))
        assert (rms > 0.65) if kept else (rms < 0.01), (f_hz, rms)


# ---- splits ------------------------------------------------------------------------------
@pytest.mark.parametrize("export", ["tiny-parquet", "tiny-hdf5", "tiny-cwru", "tiny-windows"])
def test_the_holdout_holds_and_no_member_is_in_two_splits(work, export):
    rows = manifest(work / "tiny")
    with open(work / export / "_manifest.csv", newline="") as fh:
        beside = {r["member"]: r["split"] for r in csv.DictReader(fh)}
    if export == "tiny-hdf5":
        with h5py.File(work / export / "dataset.h5", "r") as f:
            inside = [(m, f["members"][m].attrs["split"]) for m in f["members"]]
    elif export == "tiny-cwru":
        with open(work / export / "_index.csv", newline="") as fh:
            inside = [(r["member"], r["split"]) for r in csv.DictReader(fh)]
    else:
        t = pq.read_table(work / export, columns=["member", "split"])
        inside = list(zip(t["member"].to_pylist(), t["split"].to_pylist(), strict=True))
    splits: dict[str, set[str]] = {}
    for m, s in inside:
        splits.setdefault(m, set()).add(s)
    assert set(splits) == set(rows) == set(beside)
    for m, found in splits.items():
        assert found == {beside[m]}, m  # one split per member, the same in and beside
        assert beside[m] == ("test" if held_out(rows[m]) else "train")


def _source(rows: list[dict[str, str]]):
    from gear_vib_node.batch.export.source import Source

    spec = {"factors": {"operating.speed_rpm": [1, 2], "fault.crack_depth_mm": [0, 1]}}
    return Source(Path("."), {"spec": spec}, rows, ["speed_rpm", "seed"])


def test_the_split_by_seed_and_validation_are_disjoint_and_repeat():
    from gear_vib_node.batch.export.splits import assign, parse_holdout

    rows = [{"member": f"m{i:05d}", "speed_rpm": str(800.0 + 400 * (i // 10)),
             "crack_depth_mm": "0.0", "seed": str(i % 5)} for i in range(20)]
    split = assign(_source(rows), [], val=0.25)
    assert {m for m, s in split.items() if s == "test"} == {
        r["member"] for r in rows if r["seed"] == "4"}  # the last of 5 seeds: 0.2 of them
    assert sum(s == "val" for s in split.values()) == 4  # a quarter of the other 16
    assert split == assign(_source(rows), [], val=0.25)
    held = parse_holdout("operating.speed_rpm=1200", _source(rows))
    by_speed = assign(_source(rows), [held], val=0.5)
    assert {m for m, s in by_speed.items() if s == "test"} == {
        r["member"] for r in rows if r["speed_rpm"] == "1200.0"}
    assert sum(s == "val" for s in by_speed.values()) == 5


# ---- bad arguments: one line, exit 2 ------------------------------------------------------
BAD = [
    (["--format", "csv"], "--format 'csv': unknown; allowed parquet, hdf5, cwru"),
    (["--format", "parquet", "--window-s", "1"], "--window-s 1: longer than member m00000"),
    (["--format", "parquet", "--holdout", "ra_um=0.1"], "--holdout 'ra_um': not a factor"),
    (["--format", "parquet", "--holdout", "speed_rpm=1000"], "no member has that value"),
    (["--format", "parquet", "--rate", "12000"], "--rate: not an option of --format parquet"),
    (["--format", "hdf5", "--window-s", "0.05"], "--window-s: not an option of --format hdf5"),
    (["--format", "cwru", "--rate", "44100"], "--rate 44100: allowed 12000 or 48000"),
    (["--format", "parquet", "--hop-s", "0.01"], "--hop-s: needs --window-s"),
    (["--format", "parquet", "--dtype", "int8"], "--dtype 'int8': allowed float32 or float64"),
    (["--format", "parquet", "--val", "1"], "--val: 1 is out of range"),
    (["--format", "parquet", "--channels", "nope"], "has no channel nope"),
]


def _one_line_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gear-vib: error: "), err
    return err[0]


@pytest.mark.parametrize(("args", "said"), BAD, ids=[b[1][:30] for b in BAD])
def test_a_bad_argument_is_one_line(work, capsys, tmp_path, args, said):
    line = _one_line_error(capsys, ["export", str(work / "tiny"), "--out",
                                    str(tmp_path / "x"), *args])
    assert said in line
    assert not (tmp_path / "x").exists()


def test_an_existing_output_is_refused_and_force_replaces_only_an_export(work, capsys,
                                                                         tmp_path):
    out = str(work / "tiny-parquet")
    args = ["export", str(work / "tiny"), "--format", "hdf5", *HOLD]
    assert "exists; choose another name or pass --force" in _one_line_error(
        capsys, [*args, "--out", out])
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    assert "is not an export" in _one_line_error(capsys, [*args, "--out", str(other),
                                                         "--force"])
    assert (other / "notes.txt").read_text() == "keep"
    redo = tmp_path / "redo"
    cli(*args, "--out", str(redo))
    cli(*args, "--out", str(redo), "--force")
    assert sorted(p.name for p in redo.iterdir()) == ["_export.json", "_manifest.csv",
                                                     "dataset.h5"]


def test_failed_members_are_refused_or_skipped_with_a_warning(work, capsys, tmp_path):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(work / "tiny", broken)
    text = (broken / "manifest.csv").read_text().splitlines()
    text[2] = text[2].replace(",done,", ",failed,")  # m00001
    (broken / "manifest.csv").write_text("\n".join(text) + "\n")
    args = ["export", str(broken), "--format", "parquet", *HOLD]
    line = _one_line_error(capsys, [*args, "--out", str(tmp_path / "a")])
    assert "1 of 4 members are not done (m00001)" in line and "--skip-failed" in line
    cli(*args, "--out", str(tmp_path / "b"), "--skip-failed")
    assert "leaving out 1 members not done (m00001)" in capsys.readouterr().err
    assert pq.read_table(tmp_path / "b")["member"].to_pylist() == [
        "m00000", "m00002", "m00003"]


def test_members_without_sensors_export_the_model_and_cwru_says_what_is_missing(
        work, capsys, tmp_path):
    import shutil

    bare = tmp_path / "bare"
    shutil.copytree(work / "tiny", bare)
    for f in bare.glob("*.npz"):
        with np.load(f) as z:
            kept = {k: z[k] for k in z.files if not k.startswith("sensor_")}
        np.savez(f, **kept)
    line = _one_line_error(capsys, ["export", str(bare), "--format", "cwru", "--out",
                                    str(tmp_path / "c"), *HOLD])
    assert ("member m00000 has no accelerometer at pinion_bearing.y (DE) and "
            "gear_bearing.y (FE)") in line
    cli("export", str(bare), "--format", "hdf5", "--out", str(tmp_path / "h"), *HOLD)
    with h5py.File(tmp_path / "h" / "dataset.h5", "r") as f:
        d = f["members/m00000/acc_y1"]
        assert d.attrs["unit"] == "m/s^2" and d.attrs["sample_rate_hz"] == 51200.0
        assert "dte_loa" in f["members/m00000"] and "sensor_t" not in f["members/m00000"]


def test_columns_the_manifest_gains_are_carried_as_labels(work, tmp_path):
    """A manifest with more columns (base parameters, rates) exports them, typed."""
    import shutil

    data = tmp_path / "data"
    shutil.copytree(work / "tiny", data)
    rows = list(manifest(data).values())
    with open(data / "manifest.csv", "w", newline="") as fh:
        columns = [*rows[0], "mesh.stiffness_model", "sensor_rate_hz"]
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows({**r, "mesh.stiffness_model": "potential_energy",
                     "sensor_rate_hz": "25600.0"} for r in rows)
    cli("export", str(data), "--format", "parquet", "--out", str(tmp_path / "p"), *HOLD)
    table = pq.read_table(tmp_path / "p")
    assert table["mesh.stiffness_model"].to_pylist() == ["potential_energy"] * 4
    assert table["sensor_rate_hz"].to_pylist() == [25600.0] * 4
    assert "sha256" not in table.column_names and "file" not in table.column_names


def test_a_broken_member_is_one_line_and_leaves_nothing(work, capsys, tmp_path):
    """A truncated member is refused before writing; a member that lacks a channel the
    first has is found while writing, and the half-made export is removed."""
    import shutil

    data = tmp_path / "data"
    shutil.copytree(work / "tiny", data)
    with np.load(data / "m00003.npz") as z:
        np.savez(data / "m00003.npz", **{k: z[k] for k in z.files if k != CHANNELS[1]})
    line = _one_line_error(capsys, ["export", str(data), "--format", "parquet", "--out",
                                    str(tmp_path / "out"), *HOLD])
    assert f"member m00003: has no channel {CHANNELS[1]}" in line
    blob = (data / "m00002.npz").read_bytes()
    (data / "m00002.npz").write_bytes(blob[: len(blob) // 2])
    line = _one_line_error(capsys, ["export", str(data), "--format", "hdf5", "--out",
                                    str(tmp_path / "out"), *HOLD])
    assert "m00002.npz" in line and "truncated" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data"]  # no out, no .part


def test_the_export_imports_no_numba(work, tmp_path):
    """The export's import graph, run in a fresh interpreter, holds no numba or rclpy."""
    code = ("import sys; from gear_vib_node.batch.export.runner import export; "
            "from gear_vib_node.batch.export.kind import Settings\n"
            f"for fmt in ('parquet', 'hdf5', 'cwru'):\n"
            f"    export({str(work / 'tiny')!r}, fmt, {str(tmp_path)!r} + '/' + fmt, "
            "Settings(), ['speed_rpm=1800'])\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy','numba')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


# ---- the doc's recipes ------------------------------------------------------------------
def recipes() -> dict[str, str]:
    """docs/DATASETS.md's python blocks that start ``# recipe: NAME``."""
    text = (ROOT / "docs" / "DATASETS.md").read_text()
    blocks = re.findall(r"```python\n# recipe: ([\w-]+)\n(.*?)```", text, re.S)
    return dict(blocks)


OPTIONAL = {"pandas": "pandas", "polars": "polars", "huggingface": "datasets",
            "sklearn": "sklearn"}


def _check_recipe(name: str, ns: dict, work: Path) -> None:
    """What each recipe must have found."""
    first, _ = member(work, "m00000")
    if name == "pyarrow":
        assert ns["rate_hz"] == 25600.0 and ns["unit"] == unit("sensor_pinion_bearing_y")
        np.testing.assert_array_equal(ns["x"], first["sensor_pinion_bearing_y"]
                                      .astype(np.float32))
    elif name == "pandas":
        assert set(ns["labels"]["speed_rpm"]) == {1800.0}
    elif name == "polars":
        assert dict(zip(*ns["counts"].sort("split").to_dict(as_series=False).values(),
                        strict=True)) == {"test": 2, "train": 2}
    elif name == "huggingface":
        assert len(ns["x"]) == round(WINDOW * 25600)
    elif name == "torch-dataset":
        assert ns["x"].shape == (2, round(WINDOW * 25600)) and ns["x"].dtype == np.float32
        assert ns["train"].classes == ["crack", "healthy"] and len(ns["train"]) > 4
    elif name in ("sklearn", "numpy-indicators"):
        assert len(ns["predicted"]) == 2  # the two members at 1800 rpm
    elif name == "h5py":
        np.testing.assert_array_equal(ns["x"], first["sensor_pinion_bearing_y"]
                                      .astype(np.float32))
        assert ns["rate_hz"] == 25600.0 and ns["labels"]["split"] == "train"
        assert len(ns["manifest"]["member"]) == 4
    elif name == "cwru":
        de, fe, rpm, fault, split = ns["data"]["000.mat"]
        assert rpm == 1500.0 and fault == "healthy" and split == "train"
        assert de.size == fe.size == math.ceil(first["sensor_t"].size * 15 / 32)
    else:
        raise AssertionError(f"no check for recipe {name}")


def test_every_recipe_is_checked():
    assert set(recipes()) == {"pyarrow", "pandas", "polars", "huggingface", "torch-dataset",
                              "sklearn", "numpy-indicators", "h5py", "cwru"}


@pytest.mark.parametrize("name", sorted(recipes()))
def test_the_recipe_runs(work, name, monkeypatch, tmp_path):
    if name == "huggingface":
        # its parquet builder reads local files: no hub, and its cache in the test's folder
        monkeypatch.setenv("HF_HOME", str(tmp_path / "hf"))
        monkeypatch.setenv("HF_DATASETS_OFFLINE", "1")
        monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    if name in OPTIONAL:
        mod = pytest.importorskip(OPTIONAL[name])
        if name == "huggingface" and not hasattr(mod, "load_dataset"):
            pytest.skip("`datasets` here is not Hugging Face's")
    ns: dict = {}
    with contextlib.chdir(work):
        exec(compile(recipes()[name], f"DATASETS.md:{name}", "exec"), ns)
    _check_recipe(name, ns, work)
