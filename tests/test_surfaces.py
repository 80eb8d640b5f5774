"""Robustness of the newer surfaces (dataset, indicators, stiffness, recover, replay, plot,
sweep), by kind of input: an output that cannot or must not be written, a broken input
file, an out-of-range number; then the cases that gave wrong successes or lost data.

The failure contract is test_robustness's: exit code 2, one line on stderr starting with
``gear-vib: error:``, no traceback, nothing written (``cli_refuses``).
"""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from test_robustness import cli_refuses

from gear_vib_node.cli import main
from gear_vib_node.errors import ParamError

ROOT = Path(__file__).resolve().parents[1]
HEALTHY = ROOT / "recordings" / "healthy.mcap"
LONG = "x" * 300


@pytest.fixture(scope="module")
def npz(tmp_path_factory) -> Path:
    """A short simulate .npz (the sensors and the rotation on)."""
    out = tmp_path_factory.mktemp("npz") / "run.npz"
    assert main(["simulate", "--duration", "0.1", "--transient", "0.05", "--out", str(out),
                 "--quiet"]) == 0
    return out


# ---- outputs: unwritable, a folder, too long a name, the input itself --------------------
def _verbs(tmp: Path, npz: Path) -> dict[str, tuple[list[str], str]]:
    """verb -> (argv before the output, its output flag)."""
    return {
        "indicators": (["indicators", str(npz)], "--out"),
        "stiffness": (["stiffness", "--points", "10"], "--out"),
        "stiffness-plot": (["stiffness", "--points", "10"], "--plot"),
        "recover": (["recover", str(HEALTHY)], "--out"),
        "sweep": (["sweep", "--param", "operating.speed_rpm", "--start", "900", "--stop",
                   "900", "--step", "1", "--workers", "0"], "--out"),
        "simulate": (["simulate", "--duration", "0.01"], "--out"),
    }


BAD_OUTPUTS = {
    "proc": lambda tmp, suffix: f"/proc/gear_vib_test/out{suffix}",
    "folder": lambda tmp, suffix: str(tmp),
    "long name": lambda tmp, suffix: str(tmp / f"{LONG}{suffix}"),
}
SUFFIX = {"indicators": ".csv", "stiffness": ".csv", "stiffness-plot": ".png",
          "recover": ".mcap", "sweep": ".csv", "simulate": ".npz"}


@pytest.mark.parametrize("bad", sorted(BAD_OUTPUTS))
@pytest.mark.parametrize("verb", sorted(SUFFIX))
def test_every_output_that_cannot_be_written_is_one_line(capsys, tmp_path, npz, verb, bad):
    argv, flag = _verbs(tmp_path, npz)[verb]
    target = BAD_OUTPUTS[bad](tmp_path, SUFFIX[verb])
    line, _ = cli_refuses(capsys, [*argv, flag, target], tmp_path)
    assert flag in line


@pytest.mark.parametrize("bad", ["proc", "long name"])
@pytest.mark.parametrize("verb", ["plot", "dataset"])
def test_every_output_folder_that_cannot_be_made_is_one_line(capsys, tmp_path, npz, verb,
                                                             bad):
    argv = (["plot", str(npz)] if verb == "plot"
            else ["dataset", "--spec", str(ROOT / "datasets" / "tiny.yaml"), "--dry-run"])
    line, _ = cli_refuses(capsys, [*argv, "--out", BAD_OUTPUTS[bad](tmp_path, "")], tmp_path)
    assert "--out" in line


def test_an_output_never_overwrites_an_input(capsys, tmp_path):
    victim = tmp_path / "victim.mcap"
    shutil.copy(HEALTHY, victim)
    before = victim.read_bytes()
    cli_refuses(capsys, ["indicators", str(victim), "--out", str(victim)], tmp_path)
    manifest = tmp_path / "m.csv"
    manifest.write_text("member,file,status\nm0,victim.mcap,done\n")
    line, _ = cli_refuses(capsys, ["indicators", str(manifest), "--out", str(manifest)],
                          tmp_path)
    assert "input" in line
    assert victim.read_bytes() == before


def test_a_file_where_a_folder_goes_is_refused(capsys, tmp_path, npz):
    (tmp_path / "f").write_text("not a folder")
    cli_refuses(capsys, ["plot", str(npz), "--out", str(tmp_path / "f")], tmp_path)
    cli_refuses(capsys, ["dataset", "--spec", str(ROOT / "datasets" / "tiny.yaml"),
                         "--out", str(tmp_path / "f"), "--dry-run"], tmp_path)


@pytest.mark.parametrize("argv", [
    ["stiffness", "--plot", "kplot"],          # no extension: it would write kplot.png
    ["stiffness", "--plot", "k.xyz"],          # a format matplotlib has not
    ["stiffness", "--out", "k.mcap"],
    ["sweep", "--param", "operating.speed_rpm", "--start", "900", "--stop", "900", "--step",
     "1", "--out", "r.mcap"],
    ["sweep", "--param", "operating.speed_rpm", "--start", "900", "--stop", "900", "--step",
     "1", "--out", "r.csv", "--plot", "r.xyz"],
])
def test_an_output_of_another_kind_is_refused_before_anything_is_written(capsys, tmp_path,
                                                                         argv):
    argv = [a if not a.startswith(("k", "r.")) else str(tmp_path / a) for a in argv]
    line, _ = cli_refuses(capsys, argv, tmp_path)
    assert "allowed" in line


# ---- broken input files --------------------------------------------------------------
def _broken_npz(kind: str, good: Path, tmp: Path) -> Path:
    path = tmp / f"{kind.replace(' ', '_')}.npz"
    arrays = dict(np.load(good, allow_pickle=False))
    if kind == "empty file":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif kind == "an mcap renamed":
        shutil.copy(HEALTHY, path)
    elif kind == "empty archive":
        with zipfile.ZipFile(path, "w"):
            pass
    elif kind == "no params_json":
        np.savez(path, **{k: v for k, v in arrays.items() if k != "params_json"})
    elif kind == "no t":
        np.savez(path, **{k: v for k, v in arrays.items() if k != "t"})
    elif kind == "no angle or pulses":
        np.savez(path, **{k: v for k, v in arrays.items()
                          if k not in ("angle_pinion", "pulse_t", "pulse_shaft", "pulse_index")})
    elif kind == "lengths differ":
        np.savez(path, **{**arrays, "dte_loa": arrays["dte_loa"][:-7]})
    elif kind == "broken params_json":
        np.savez(path, **{**arrays, "params_json": np.array("{not json")})
    elif kind == "object array":
        np.savez(path, **{**arrays, "junk": np.array([{"a": 1}], dtype=object)})
    return path


BROKEN = ["empty file", "truncated", "an mcap renamed", "empty archive", "no params_json",
          "no t", "no angle or pulses", "lengths differ", "broken params_json",
          "object array"]


@pytest.mark.parametrize("kind", BROKEN)
def test_indicators_on_a_broken_npz_is_one_line(capsys, tmp_path, npz, kind):
    bad = _broken_npz(kind, npz, tmp_path)
    line, _ = cli_refuses(capsys, ["indicators", str(bad), "--out", str(tmp_path / "f.csv")],
                          tmp_path)
    assert bad.name in line


@pytest.mark.parametrize("kind", ["empty file", "truncated", "an mcap renamed",
                                  "empty archive", "no t", "lengths differ", "object array"])
def test_plot_on_a_broken_npz_is_one_line(capsys, tmp_path, npz, kind):
    pytest.importorskip("matplotlib")
    bad = _broken_npz(kind, npz, tmp_path)
    line, _ = cli_refuses(capsys, ["plot", str(bad), "--out", str(tmp_path / "figs")],
                          tmp_path)
    assert bad.name in line


def test_plot_refuses_a_sweep_csv_with_short_rows(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    bad = tmp_path / "sweep.csv"
    bad.write_text("param,value,dte_min,dte_max,dte_rms\noperating.speed_rpm,900,1\n")
    line, _ = cli_refuses(capsys, ["plot", str(bad), "--out", str(tmp_path / "f")], tmp_path)
    assert "line 2 has 3 of the header's 5 columns" in line


def test_indicators_refuses_a_signal_that_is_not_finite(capsys, tmp_path, npz):
    arrays = dict(np.load(npz, allow_pickle=False))
    arrays["acc_y1"] = np.full_like(arrays["acc_y1"], np.nan)
    bad = tmp_path / "nan.npz"
    np.savez(bad, **arrays)
    line, _ = cli_refuses(capsys, ["indicators", str(bad), "--out", str(tmp_path / "f.csv"),
                                   "--signals", "acc_y1"], tmp_path)
    assert "not finite" in line


def test_indicators_reads_a_plain_folder_of_recordings(tmp_path):
    folder = tmp_path / "recs"
    folder.mkdir()
    for name in ("a.npz", "b.mcap"):  # plain names: no split index, no manifest
        assert main(["simulate", "--duration", "0.4", "--transient", "0.05", "--out",
                     str(folder / name), "--quiet"]) == 0
    out = tmp_path / "f.csv"
    assert main(["indicators", str(folder), "--out", str(out)]) == 0
    files = {Path(r["file"]).name for r in csv.DictReader(out.open())}
    assert files == {"a.npz", "b.mcap"}


def test_recover_with_nothing_recoverable_fails(tmp_path, capsys):
    trunc = tmp_path / "trunc.mcap"
    trunc.write_bytes(HEALTHY.read_bytes()[:10])
    rc = main(["recover", str(trunc), "--out", str(tmp_path / "copy.mcap")])
    err = capsys.readouterr().err
    assert rc != 0 and "nothing was recoverable" in err


# ---- numbers out of range -------------------------------------------------------------
@pytest.mark.parametrize("flag,value", [("--rate", "1e-9"), ("--rate", "nan"),
                                        ("--rate", "1e9"), ("--delay", "nan"),
                                        ("--delay", "-1")])
def test_replay_bounds_its_numbers(capsys, tmp_path, flag, value):
    line, _ = cli_refuses(capsys, ["replay", str(HEALTHY), flag, value], tmp_path)
    assert flag in line


@pytest.mark.parametrize("extra", [
    ["--param", "operating.speed_rpm", "--start", "900", "--stop", "1000", "--step", "1e-12"],
    ["--param", "operating.speed_rpm", "--start", "nan", "--stop", "1000", "--step", "1"],
    ["--param", "operating.speed_rpm", "--start", "900", "--stop", "1000", "--step", "50",
     "--param", "operating.speed_rpm", "--start", "900", "--stop", "1000", "--step", "50"],
])
def test_sweep_refuses_endless_or_doubled_axes(capsys, tmp_path, extra):
    cli_refuses(capsys, ["sweep", *extra, "--out", str(tmp_path / "r.csv")], tmp_path)


def test_bad_scheduler_addresses_are_one_line_and_quick(capsys, tmp_path, monkeypatch):
    from gear_vib_node.batch import cluster

    spec = str(ROOT / "datasets" / "tiny.yaml")
    cli_refuses(capsys, ["dataset", "--spec", spec, "--out", str(tmp_path / "d"),
                         "--scheduler", "not a url"], tmp_path)
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 2)  # the wait is the same, shorter
    line, seconds = cli_refuses(capsys, ["dataset", "--spec", spec, "--out",
                                         str(tmp_path / "d"), "--scheduler",
                                         "tcp://127.0.0.1:1"], tmp_path)
    assert "no scheduler answered" in line and seconds < 30


# ---- stiffness: what simulate refuses ----------------------------------------------------
@pytest.mark.parametrize("sets", [
    ["fault.pinion_eccentricity_um=100", "fault.gear_eccentricity_um=100"],
    ["fault.pinion_eccentricity_um=500"],
    ["mesh.stiffness_model=potential_energy", "gear.pinion_bore_mm=2000"],
])
def test_stiffness_refuses_what_simulate_refuses(capsys, tmp_path, sets):
    argv = [x for s in sets for x in ("--set", s)]
    line, _ = cli_refuses(capsys, ["stiffness", *argv], tmp_path)
    cli_refuses(capsys, ["simulate", "--duration", "0.01", "--out",
                         str(tmp_path / "x.npz"), *argv], tmp_path)
    assert sets[-1].split("_")[-2].split(".")[-1] in line  # eccentricity, bore


def test_an_unknown_key_is_suggested_by_meaning(capsys, tmp_path):
    line, _ = cli_refuses(capsys, ["params", "--set", "gear.z1=20"], tmp_path)
    assert "gear.teeth_pinion" in line


def test_a_scenario_of_the_most_steps_allowed_loads(tmp_path, monkeypatch):
    """The YAML reader takes a scenario of MAX_STEPS one-key steps: the step limit is the
    one that applies (10,000 steps were 'more than 10000 values'). The steps' own checks,
    1.7 ms each and tested elsewhere, are left out here."""
    from gear_vib_node.config import scenario
    from gear_vib_node.config.params import Params

    lines = ["steps:"] + [f"  - {{at: {i * 1e-3:.3f}, set: {{operating.speed_rpm: "
                          f"{800 + i % 7}}}}}" for i in range(scenario.MAX_STEPS)]
    path = tmp_path / "long.yaml"
    path.write_text("\n".join(lines) + "\n")
    read = {}
    monkeypatch.setattr(scenario, "parse_scenario",
                        lambda doc, *args: read.setdefault("steps", doc["steps"]))
    scenario.load_scenario(path, Params.resolve())
    assert len(read["steps"]) == scenario.MAX_STEPS
    # beyond the reader's limit (16 values a step) it is the reader that refuses
    too_many = scenario.MAX_STEPS * scenario.NODES_PER_STEP + 1
    path.write_text("steps: [" + ",".join(["0"] * too_many) + "]\n")
    with pytest.raises(ParamError, match=f"more than {too_many - 1} values"):
        scenario.load_scenario(path, Params.resolve())


# ---- datasets: what runs must be what the labels say ---------------------------------
def _spec(tmp: Path, body: dict) -> Path:
    import yaml

    path = tmp / "spec.yaml"
    path.write_text(yaml.safe_dump(body))
    return path


TINY = {"duration_s": 0.05, "transient_s": 0.02, "format": "npz"}


@pytest.mark.parametrize("body,needle", [
    ({}, "empty"),
    ({"factors": {"operating.speed_rpm": ["800"]}, **TINY}, "is text"),
    ({"factors": {"sensor.seed": [11, 12]},
      "replicates": {"count": 2, "keys": ["sensor.seed"]}, **TINY}, "sensor.seed"),
    ({"factors": {"fault.pinion_eccentricity_um": [100]},
      "base": {"parameters": {"fault.gear_eccentricity_um": 100}}, **TINY}, "member m00000"),
    ({"factors": {"fault.crack_depth_mm": [6.0]},
      "base": {"parameters": {"mesh.stiffness_model": "potential_energy"}}, **TINY},
     "member m00000"),
])
def test_the_dry_run_refuses_what_the_run_would(capsys, tmp_path, body, needle):
    spec = _spec(tmp_path, body)
    line, _ = cli_refuses(capsys, ["dataset", "--spec", str(spec), "--out",
                                   str(tmp_path / "d"), "--dry-run"], tmp_path)
    assert needle in line


def test_a_seed_factor_beside_replicates_is_honoured(tmp_path):
    pytest.importorskip("dask")
    spec = _spec(tmp_path, {"factors": {"sensor.seed": [11, 12]},
                            "replicates": {"count": 1}, **TINY})
    out = tmp_path / "d"
    assert main(["dataset", "--spec", str(spec), "--out", str(out), "--workers", "0"]) == 0
    rows = list(csv.DictReader((out / "manifest.csv").open()))
    assert [r["sensor.seed"] for r in rows] == ["11", "12"]
    a, b = (np.load(out / r["file"]) for r in rows)
    assert not np.array_equal(a["sensor_pinion_bearing_y"], b["sensor_pinion_bearing_y"])


def test_resume_redoes_a_member_whose_file_was_damaged(tmp_path):
    pytest.importorskip("dask")
    spec = _spec(tmp_path, {"factors": {"operating.speed_rpm": [800, 900]},
                            **{**TINY, "duration_s": 0.4}})
    out = tmp_path / "d"
    assert main(["dataset", "--spec", str(spec), "--out", str(out), "--workers", "0"]) == 0
    rows = list(csv.DictReader((out / "manifest.csv").open()))
    first = out / rows[0]["file"]
    good = first.read_bytes()
    first.write_bytes(good[: len(good) // 2])
    assert main(["dataset", "--spec", str(spec), "--out", str(out), "--workers", "0"]) == 0
    assert first.read_bytes() == good
    assert main(["indicators", str(out), "--out", str(tmp_path / "f.csv")]) == 0


def test_sigint_stops_a_serial_dataset_after_the_member_in_hand(tmp_path):
    pytest.importorskip("dask")
    spec = _spec(tmp_path, {"factors": {"operating.speed_rpm": list(range(800, 1400, 50))},
                            **TINY})
    out = tmp_path / "d"
    argv = [sys.executable, "-m", "gear_vib_node", "dataset", "--spec", str(spec), "--out",
            str(out), "--workers", "0"]
    proc = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    for line in proc.stderr:
        if "1/12 members" in line:
            proc.send_signal(signal.SIGINT)
            break
    rest = proc.stderr.read()
    assert proc.wait(timeout=120) == 130, rest
    assert "SIGINT: stopped after" in rest
    rows = list(csv.DictReader((out / "manifest.csv").open()))
    assert 1 <= len(rows) < 12 and all(r["status"] == "done" for r in rows)
    assert all(len(r["sha256"]) == 64 for r in rows)
    assert main(["dataset", "--spec", str(spec), "--out", str(out), "--workers", "0"]) == 0
    assert len(list(csv.DictReader((out / "manifest.csv").open()))) == 12


def test_the_last_status_line_gives_the_whole_runs_factor():
    """After Ctrl-C the last window holds no chunk: the last line reports the run's
    factor, not that window's 0.00x."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.runtime.health import Errors, Reporter
    from gear_vib_node.runtime.pipeline import LiveParams, Pipeline

    params = Params.resolve(overrides={"output.chunk_s": 0.02})
    sim = Simulation(params)
    pipeline = Pipeline(sim, LiveParams(params), lambda batch: None, lambda text: None)
    now = [100.0]
    reporter = Reporter(pipeline, Errors(), None, clock=lambda: now[0])
    for _ in range(3):
        pipeline.publish(sim.run_samples(params.samples_per_chunk))
    now[0] += 0.03  # 0.06 s simulated in 0.03 s of wall clock: 2x
    reporter.report()  # the periodic line takes its window
    now[0] += 0.01  # Ctrl-C: a last window without a chunk
    assert "factor   0.00x" in reporter.status_line("n")
    assert "factor   1.50x" in reporter.status_line("n", whole_run=True)
