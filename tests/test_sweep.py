"""Sweeps: worker-count independence, resuming, the documented CSV schema, bad input."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_support import require_loopback_only

from gear_vib_node.batch.sweep import COLUMNS, Axis, read_results, run_sweep
from gear_vib_node.config.params import Params

ROOT = Path(__file__).resolve().parents[1]
QUICK = dict(transient_cycles=20, record_cycles=16)


def _base() -> str:
    return Params.resolve(overrides={"model.fractal": False}).to_json()


def _csv_bytes(path: Path) -> bytes:
    return path.read_bytes()


@pytest.fixture(scope="module")
def sequential(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("seq") / "r.csv"
    axes = [Axis.of("operating.speed_rpm", 800, 1100, 100)]
    assert run_sweep(_base(), axes, out, workers=0, **QUICK) == 4
    return out


def test_two_dask_workers_equal_sequential_exactly(sequential, tmp_path):
    require_loopback_only()  # a LocalCluster talks TCP on 127.0.0.1
    out = tmp_path / "r.csv"
    axes = [Axis.of("operating.speed_rpm", 800, 1100, 100)]
    assert run_sweep(_base(), axes, out, workers=2, **QUICK) == 4
    assert _csv_bytes(out) == _csv_bytes(sequential)
    for suffix in ("_poincare.csv", "_spectra.csv"):
        a = sorted(Path(str(out.with_suffix("")) + suffix).read_text().splitlines())
        b = sorted(Path(str(sequential.with_suffix("")) + suffix).read_text().splitlines())
        assert a == b
    s1 = np.load(str(out.with_suffix("")) + "_spectra.npz")
    s2 = np.load(str(sequential.with_suffix("")) + "_spectra.npz")
    assert np.array_equal(s1["amplitude"], s2["amplitude"])


def test_interrupted_sweep_resumes(sequential, tmp_path):
    out = tmp_path / "r.csv"
    first = [Axis.of("operating.speed_rpm", 800, 900, 100)]
    assert run_sweep(_base(), first, out, workers=0, **QUICK) == 2
    # a killed run leaves a partial row count; the full sweep computes only the rest
    full = [Axis.of("operating.speed_rpm", 800, 1100, 100)]
    assert run_sweep(_base(), full, out, workers=0, **QUICK) == 2
    assert _csv_bytes(out) == _csv_bytes(sequential)
    assert run_sweep(_base(), full, out, workers=0, **QUICK) == 0


def test_killed_cli_sweep_resumes(tmp_path):
    out = tmp_path / "k.csv"
    cmd = [sys.executable, "-m", "gear_vib_node", "sweep", "--param", "operating.speed_rpm",
           "--start", "600", "--stop", "1400", "--step", "100", "--transient-cycles", "20",
           "--record-cycles", "16", "--workers", "0", "--out", str(out),
           "--set", "model.fractal=false"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:  # kill after the third point is written
        if line.strip().startswith("3/"):
            proc.kill()
            break
    proc.wait(60)
    partial = read_results(out)
    assert 3 <= len(partial) < 9
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert f"computed {9 - len(partial)} points" in res.stderr
    rows = read_results(out)
    assert [float(r["value"]) for r in rows] == [600.0 + 100 * i for i in range(9)]


def test_csv_schema_is_documented(sequential):
    text = (ROOT / "docs" / "SWEEP.md").read_text()
    table = [ln for ln in text.splitlines() if ln.startswith("| `")]
    documented = [(ln.split("|")[1].strip(" `"), ln.split("|")[2].strip()) for ln in table]
    assert documented == [(k, unit) for k, (unit, _) in COLUMNS.items()]
    with open(sequential, newline="") as fh:
        header = next(csv.reader(fh))
    assert header == list(COLUMNS)
    rows = read_results(sequential)
    for r in rows:
        assert float(r["dte_max"]) >= float(r["dte_min"]) > 0
        assert float(r["mesh_hz"]) == pytest.approx(23 * float(r["value"]) / 60)
        assert int(r["period"]) >= 0 and r["lle"] == ""


def test_two_dimensional_sweep(tmp_path):
    out = tmp_path / "2d.csv"
    axes = [Axis.of("operating.speed_rpm", 900, 1000, 100), Axis.of("surface.ra_um", 0.1,
                                                                   0.3, 0.2)]
    assert run_sweep(_base(), axes, out, workers=0, transient_cycles=10, record_cycles=8) == 4
    rows = read_results(out)
    assert {(float(r["value"]), float(r["value2"])) for r in rows} == {
        (900.0, 0.1), (900.0, 0.3), (1000.0, 0.1), (1000.0, 0.3)}
    assert all(r["param2"] == "surface.ra_um" for r in rows)


@pytest.mark.parametrize("args,match", [
    (["--param", "operating.sped_rpm"], "operating.speed_rpm"),
    (["--param", "model.kind"], "cannot be swept"),
    (["--param", "surface.ra_um", "--start", "0.1", "--stop", "2.0"], "surface.ra_um"),
])
def test_bad_sweep_input(tmp_path, args, match):
    base = {"--param": "operating.speed_rpm", "--start": "800", "--stop": "900",
            "--step": "100"}
    it = iter(args)
    base.update(dict(zip(it, it, strict=True)))
    cmd = [sys.executable, "-m", "gear_vib_node", "sweep", "--out", str(tmp_path / "x.csv"),
           "--workers", "0"]
    for k, v in base.items():
        cmd += [k, v]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and match in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x.csv").exists()


# that a kernel compiled fresh and the same kernel loaded from numba's cache give the same
# bits (or sweep workers disagree) is tests/test_install.py's: its first run compiles, its
# second loads, and the two files' arrays must match
