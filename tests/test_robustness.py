"""Robustness: hostile parameter files and values, impossible durations and output paths,
streamed npz output, equilibrium and feasibility refusals, live changes, sweep settings,
windowed loading, the ROS-free reading side, the params listing and the recording epoch.

The CLI runs in-process (``cli.main`` returns the exit code; ``capsys`` reads stderr). The
failure contract of every bad input: exit code 2, exactly one line on stderr starting with
``gear-vib: error:``, no traceback, nothing written.
"""

from __future__ import annotations

import ast
import datetime as dt
import json
import math
import shutil
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import gear_vib_node
from gear_vib_node.batch.sweep import Axis, SweepSettings, read_results, run_sweep
from gear_vib_node.cli import main
from gear_vib_node.config.files import load_yaml
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.channels import CHANNELS
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.host import process as heap
from gear_vib_node.model.equilibrium import NoEquilibriumError
from gear_vib_node.model.feasibility import check as feasibility_check
from gear_vib_node.model.geometry import geometry_of
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.recording.reader import RecordingError, array_message, load
from gear_vib_node.recording.tools import info
from gear_vib_node.runtime import offline
from gear_vib_node.runtime.outlets import NpzOutlet
from gear_vib_node.runtime.pipeline import LiveParams
from gear_vib_node.runtime.resources import MAX_RUN_S

EXIT_USAGE = 2
MAX_LINE = 400
FAST_S = 2.0
PKG = Path(gear_vib_node.__file__).resolve().parent


# --- helpers ------------------------------------------------------------------------------


def listing(root: Path) -> list[str]:
    """Every path under ``root``, relative, sorted (files and folders)."""
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def cli_refuses(capsys, argv: list[str], root: Path, max_line: int = MAX_LINE
                ) -> tuple[str, float]:
    """Run ``gear-vib ARGV`` in-process, check the failure contract, return (line, seconds).

    The line is shorter than ``max_line``; nothing may appear or vanish under ``root``.
    """
    capsys.readouterr()
    before = listing(root)
    t0 = time.perf_counter()
    rc = main(argv)
    elapsed = time.perf_counter() - t0
    out = capsys.readouterr()
    assert rc == EXIT_USAGE, (rc, out.err)
    assert "Traceback" not in out.err, out.err
    lines = out.err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {out.err[:2000]!r}"
    assert lines[0].startswith("gear-vib: error:"), lines[0]
    assert len(lines[0]) < max_line, f"{len(lines[0])} characters: {lines[0][:500]!r}"
    assert out.out == ""
    assert listing(root) == before
    return lines[0], elapsed


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if ``gear-vib simulate`` gets as far as running the simulation."""

    def refuse(*args, **kwargs):
        raise AssertionError("the simulation was started")

    monkeypatch.setattr(offline, "run_offline", refuse)


def simulate_argv(out: Path, *extra: str, duration: str = "0.01") -> list[str]:
    return ["simulate", "--duration", duration, "--out", str(out), *extra]


# --- 1. parameter files --------------------------------------------------------------------

LAUGHS = (  # 9^8 = 43 million "lol"s from 360 bytes
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    + "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n"
              for p, c in zip("abcdefg", "bcdefgh", strict=True))
).encode()
assert len(LAUGHS) < 1000


def _nested(levels: int) -> bytes:
    lines = [("  " * i + f"k{i}:\n").encode() for i in range(levels)]
    return b"".join(lines) + b"  " * levels + b"leaf\n"


BAD_FILES: dict[str, bytes] = {
    "nul_bytes": b"operating:\n  speed_rpm: 1000\x00\x00\n",
    "not_utf8": b"operating:\n  speed_rpm: \xff\xfe\n",
    "over_1_mib": b"# padding\n" * 110_000,
    "int_5000_digits": b"operating:\n  speed_rpm: " + b"7" * 5000 + b"\n",
    "float_5000_digits": b"operating:\n  speed_rpm: 1." + b"3" * 5000 + b"\n",
    "recursive_alias": b"a: &a [*a]\n",
    "billion_laughs": LAUGHS,
    "nested_50_levels": _nested(50),
    "nested_50_flow_lists": b"operating:\n  speed_fluctuation_amplitudes: "
                            + b"[" * 50 + b"]" * 50 + b"\n",
    "duplicate_keys": b"operating:\n  speed_rpm: 1000\n  speed_rpm: 1200\n",
    "nested_and_dotted": b"operating:\n  speed_rpm: 1000\noperating.speed_rpm: 1200\n",
    "long_unknown_key": b"operating:\n  " + b"k" * 1000 + b": 1\n",
}
# a flat list of 300,000 numbers: 600 kB, under the size limit
LIST_BOMB = b"operating:\n  speed_fluctuation_amplitudes: [" + b"0," * 300_000 + b"0]\n"
assert len(LIST_BOMB) < 1 << 20

@pytest.mark.parametrize("name", list(BAD_FILES))
def test_hostile_parameter_file_is_one_short_line_quickly(capsys, tmp_path, name):
    """A hostile parameter file ends within 2 s with exit 2 and one short line; nothing is
    written."""
    f = tmp_path / "p.yaml"
    f.write_bytes(BAD_FILES[name])
    line, elapsed = cli_refuses(
        capsys, simulate_argv(tmp_path / "x.npz", "--params-file", str(f)), tmp_path)
    assert elapsed < FAST_S, f"{elapsed:.2f} s"
    assert ("unknown parameter" if name == "long_unknown_key" else "p.yaml") in line


def test_list_bomb_under_the_size_limit_is_refused_quickly(capsys, tmp_path):
    """A flat list of 300,000 numbers (600 kB, under the 1 MiB limit) is refused within
    2 s with one short line."""
    f = tmp_path / "p.yaml"
    f.write_bytes(LIST_BOMB)
    _, elapsed = cli_refuses(
        capsys, simulate_argv(tmp_path / "x.npz", "--params-file", str(f)), tmp_path)
    assert elapsed < FAST_S, f"{elapsed:.2f} s"


@pytest.mark.parametrize("name", [n for n in BAD_FILES if n != "long_unknown_key"])
def test_load_yaml_refuses_hostile_file_quickly(tmp_path, name):
    """load_yaml itself refuses every hostile file with a ParamError, within 2 s, in a
    message of under 400 characters."""
    f = tmp_path / "p.yaml"
    f.write_bytes(BAD_FILES[name])
    t0 = time.perf_counter()
    with pytest.raises(ParamError) as exc:
        load_yaml(f)
    assert time.perf_counter() - t0 < FAST_S
    assert len(str(exc.value)) < MAX_LINE
    assert "\n" not in str(exc.value)


def test_specific_file_refusals_say_why(capsys, tmp_path):
    """The refusals name what is wrong: NUL byte, UTF-8, size, aliases, depth, the
    duplicate key, the key given nested and dotted."""
    expect = {"nul_bytes": "binary", "not_utf8": "UTF-8", "over_1_mib": "bytes",
              "recursive_alias": "not allowed", "billion_laughs": "not allowed",
              "nested_50_levels": "nesting", "duplicate_keys": "speed_rpm",
              "nested_and_dotted": "operating.speed_rpm"}
    for name, word in expect.items():
        f = tmp_path / f"{name}.yaml"
        f.write_bytes(BAD_FILES[name])
        with pytest.raises(ParamError, match=word):
            load_yaml(f)
        f.unlink()


@pytest.mark.parametrize("text", [
    "operating:\n  speed_rpm: 1200\n  pinion_torque: 60.0\n",
    "/**:\n  ros__parameters:\n    operating.speed_rpm: 1200\n    operating.pinion_torque: 60\n",
])
def test_valid_parameter_file_still_works(capsys, tmp_path, text):
    """A valid nested or ROS-form file runs (exit 0) and its values reach the output."""
    f = tmp_path / "p.yaml"
    f.write_text(text)
    out = tmp_path / "x.npz"
    assert main(simulate_argv(out, "--params-file", str(f), "--quiet")) == 0
    assert capsys.readouterr().err == ""
    with np.load(out) as z:
        p = json.loads(str(z["params_json"]))
    assert p["operating.speed_rpm"] == 1200.0 and p["operating.pinion_torque"] == 60.0


# --- 2. --set values -----------------------------------------------------------------------


@pytest.mark.parametrize("key,value", [
    ("operating.speed_rpm", "1" * 5000),
    ("gear.teeth_pinion", "2" * 5000),
    ("operating.speed_rpm", "1." + "5" * 5000),
    ("model.kind", "x" * 10_000),
    ("mesh.stiffness_model", "y" * 10_000),
    ("operating.speed_fluctuation_amplitudes", "[" + "1" * 5000 + "]"),
])
def test_huge_set_value_is_one_short_line_naming_the_key(capsys, tmp_path, key, value):
    """A 5000-digit number or a 10,000-character string in --set gives one line under 400
    characters that names the key."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz", "--set", f"{key}={value}"),
                          tmp_path)
    assert key in line
    assert "characters" in line  # the value was shortened, with its length said


def test_huge_unknown_set_key_is_shortened(capsys, tmp_path):
    """A 10,000-character unknown key in --set gives one line under 400 characters."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz", "--set", "k" * 10_000 + "=1"),
                          tmp_path)
    assert "unknown parameter" in line


# --- 3. durations and samples --------------------------------------------------------------


@pytest.mark.parametrize("option,value,allowed", [
    ("--duration", "inf", "(0"),
    ("--duration", "nan", "(0"),
    ("--duration", "1e12", "(0"),
    ("--duration", "-1", "(0"),
    ("--duration", "0", "(0"),
    ("--transient", "inf", "[0"),
    ("--transient", "nan", "[0"),
    ("--transient", "-1", "[0"),
    ("--transient", "2e6", "[0"),
])
def test_bad_duration_is_refused_before_simulation(capsys, tmp_path, no_simulation, option,
                                                   value, allowed):
    """Non-finite, negative or too long durations are refused with the option and its
    allowed range, before any simulation."""
    argv = ["simulate", "--duration", "0.01", "--out", str(tmp_path / "x.npz")]
    if option == "--duration":
        argv[2] = value
    else:
        argv += ["--transient", value]
    line, _ = cli_refuses(capsys, argv, tmp_path)
    assert option in line
    assert f"allowed {allowed}, {MAX_RUN_S:g}]" in line


def test_duration_of_zero_samples_is_refused(capsys, tmp_path, no_simulation):
    """--duration 1e-9 at 51.2 kHz gives 0 samples: refused before any simulation."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz", duration="1e-9"),
                          tmp_path)
    assert "--duration" in line and "0 samples" in line


@pytest.mark.parametrize("suffix", ["npz", "mcap"])
def test_run_too_large_for_the_disk_is_refused_with_estimate(capsys, tmp_path, no_simulation,
                                                            suffix):
    """A 1e6 s run cannot fit: refused with the estimate of what it needs and the disk."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / f"x.{suffix}", duration="1e6"),
                          tmp_path)
    assert "disk" in line and "51200000000 samples" in line and "free" in line


def test_disk_check_uses_the_estimate(capsys, tmp_path, no_simulation, monkeypatch):
    """A 10 s npz run (512,000 samples, ~86 MB) with 1 MB free is refused; the message
    says how much is free."""
    real = shutil.disk_usage

    def tiny(path):
        return real(path)._replace(free=1_000_000)

    monkeypatch.setattr(shutil, "disk_usage", tiny)
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz", duration="10"), tmp_path)
    assert "512000 samples" in line and "1 MB is free" in line and "disk" in line


def test_sample_rate_below_twice_mesh_frequency_warns_and_runs(capsys, tmp_path):
    """500 Hz at 1000 rpm and 23 teeth (mesh 383 Hz): one warning line, exit 0, a file."""
    out = tmp_path / "x.npz"
    rc = main(simulate_argv(out, "--quiet", "--set", "output.sample_rate_hz=500",
                            duration="0.1"))
    err = capsys.readouterr().err
    assert rc == 0, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gear-vib: warning:"), err
    assert "output.sample_rate_hz" in lines[0] and "383.333" in lines[0]
    with np.load(out) as z:
        assert z["t"].size == 50


# --- 4. output paths -----------------------------------------------------------------------


def test_out_in_unwritable_system_folder(capsys, tmp_path, no_simulation):
    """--out /sys/x.npz: exit 2, one line naming the path; nothing left in /sys."""
    line, _ = cli_refuses(capsys, simulate_argv(Path("/sys/x.npz")), tmp_path)
    assert "/sys/x.npz" in line
    assert not [p for p in Path("/sys").iterdir() if "x.npz" in p.name]


def test_out_naming_an_existing_directory(capsys, tmp_path, no_simulation):
    """--out naming a directory x.npz: exit 2; the directory stays empty, nothing beside."""
    (tmp_path / "x.npz").mkdir()
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz"), tmp_path)
    assert "directory" in line
    assert list((tmp_path / "x.npz").iterdir()) == []


def test_out_with_unknown_extension(capsys, tmp_path, no_simulation):
    """--out x.txt: exit 2, one line naming the allowed types; nothing written."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.txt"), tmp_path)
    assert ".npz" in line and ".mcap" in line


def test_out_under_a_file_is_refused(capsys, tmp_path, no_simulation):
    """--out afile/x.npz where afile is a file: exit 2, one line; afile untouched."""
    (tmp_path / "afile").write_bytes(b"keep")
    cli_refuses(capsys, simulate_argv(tmp_path / "afile" / "x.npz"), tmp_path)
    assert (tmp_path / "afile").read_bytes() == b"keep"


def test_out_in_missing_folders_creates_them(capsys, tmp_path, monkeypatch):
    """--out tmp/a/b/c/x.npz (relative, folders missing) creates them and a loadable npz;
    no .part file or temporary folder is left beside it."""
    monkeypatch.chdir(tmp_path)
    assert main(simulate_argv(Path("tmp/a/b/c/x.npz"), "--quiet")) == 0
    target = tmp_path / "tmp/a/b/c/x.npz"
    with np.load(target) as z:
        assert {"t", "dte_loa", "params_json", "start_time_ns"} <= set(z.files)
        assert z["t"].size == z["dte_loa"].size == 512
        assert np.all(np.isfinite(z["dte_loa"]))
    assert sorted(p.name for p in target.parent.iterdir()) == ["x.npz"]


@pytest.mark.parametrize("extra,duration", [
    ((), "1e-9"),
    ((), "1e6"),
    (("--set", "operating.pinion_torque=1e5"), "0.01"),
])
def test_refused_run_creates_no_folders(capsys, tmp_path, extra, duration):
    """A run refused with exit 2 (0 samples, too large, no equilibrium) leaves no new
    folders for its --out."""
    # the no-equilibrium explanation is long by design: only the folders are at stake here
    cli_refuses(capsys, simulate_argv(tmp_path / "new" / "dir" / "x.npz", "--quiet", *extra,
                                      duration=duration), tmp_path, max_line=1000)


# --- 5. the npz outlet ---------------------------------------------------------------------


def _direct_chunks(params: Params, duration: float) -> dict[str, np.ndarray]:
    sim = Simulation(params)
    n_total = int(round(duration * sim.fs))
    parts, done = [], 0
    while done < n_total:
        chunk = sim.run_samples(min(params.samples_per_chunk, n_total - done))
        parts.append(chunk.table())
        done += len(chunk)
    table = np.concatenate(parts)
    return {name: table[:, i] for i, name in enumerate(CHANNELS)}


def test_npz_outlet_equals_simulation_bit_for_bit(tmp_path):
    """0.2 s through NpzOutlet and run_offline equals the same run's chunks taken from
    Simulation directly, bit for bit, with the run's metadata."""
    params = Params.resolve()
    out = tmp_path / "x.npz"
    start_ns = 1_767_323_045_000_000_123
    summary = offline.run_offline(params, 0.2, [NpzOutlet(out)], start_ns=start_ns)
    direct = _direct_chunks(params, 0.2)
    assert summary.samples == 10240
    with np.load(out) as z:
        for name in CHANNELS:
            a = z[name]
            assert a.dtype == np.float64 and a.shape == (10240,), name
            assert np.array_equal(a.view(np.uint64), direct[name].view(np.uint64)), name
        assert str(z["params_json"]) == params.to_json()
        assert int(z["start_time_ns"]) == start_ns
        assert float(z["sample_rate_hz"]) == 51200.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.npz"]


class _Boom:
    """An outlet whose second write fails."""

    def __init__(self):
        self.writes = 0
        self.aborted = False
        self.closed = False

    def open(self, meta) -> None:
        pass

    def write(self, chunk) -> None:
        self.writes += 1
        if self.writes == 2:
            raise RuntimeError("disk on fire")

    def close(self) -> None:
        self.closed = True

    def abort(self) -> None:
        self.aborted = True


def test_failed_run_leaves_no_npz_and_no_temporary_files(tmp_path):
    """A run that fails midway aborts every outlet: no npz, no .part, no temporary folder."""
    boom = _Boom()
    with pytest.raises(RuntimeError, match="disk on fire"):
        offline.run_offline(Params.resolve(), 0.2, [NpzOutlet(tmp_path / "x.npz"), boom])
    assert boom.aborted and not boom.closed
    assert listing(tmp_path) == []


def test_solver_failure_in_the_compute_thread_reaches_the_caller(tmp_path, monkeypatch):
    """run_offline computes the next chunk in a thread while it writes the last: a solver
    failure there is raised to the caller, every outlet is aborted, and no thread is left
    running."""
    from gear_vib_node.numerics.dopri5 import SolverError
    from gear_vib_node.numerics.simulation import Simulation

    calls = {"n": 0}
    run_samples = Simulation.run_samples

    def failing(self, n):
        calls["n"] += 1
        if calls["n"] == 3:
            raise SolverError("solver failed at t = 0.1 s (step size underflow)", 0.1, 1)
        return run_samples(self, n)

    monkeypatch.setattr(Simulation, "run_samples", failing)
    before = threading.active_count()
    boom = _Boom()
    boom.write = lambda chunk: None  # this outlet writes fine: the solver fails
    with pytest.raises(SolverError, match="step size underflow"):
        offline.run_offline(Params.resolve(), 0.2, [NpzOutlet(tmp_path / "x.npz"), boom])
    assert boom.aborted and not boom.closed
    assert listing(tmp_path) == []
    assert threading.active_count() == before


def test_channel_statistics_equal_numpys_reductions():
    """The run summary's compiled statistics (min, max, sum, sum of squares per channel,
    folded chunk by chunk) are numpy's reductions of the same chunks, to the bit."""
    from gear_vib_node.numerics.simulation import Simulation

    params = Params.resolve(overrides={"operating.speed_ramp_rpm_per_s": 500.0})
    sim = Simulation(params)
    chunks = [sim.run_samples(n) for n in (2560, 1000, 1)]
    stats = offline.ChannelStats()
    lo, hi = np.full(len(CHANNELS), np.inf), np.full(len(CHANNELS), -np.inf)
    total, squares = np.zeros(len(CHANNELS)), np.zeros(len(CHANNELS))
    for c in chunks:
        stats.add(c)
        table = c.table()
        lo, hi = np.minimum(lo, table.min(axis=0)), np.maximum(hi, table.max(axis=0))
        total += table.sum(axis=0)
        squares += (table * table).sum(axis=0)
    assert stats.n == 3561
    for mine, numpys in ((stats.lo, lo), (stats.hi, hi), (stats.total, total),
                         (stats.squares, squares)):
        assert np.array_equal(mine, numpys)
    assert stats.hi[0] == chunks[-1].t[-1] and stats.lo[0] == 0.0


def test_npz_close_failure_leaves_no_part_or_temporary_files(tmp_path):
    """When the archive cannot be moved into place, close raises and removes the .part file
    and the temporary channel files."""
    target = tmp_path / "x.npz"
    params = Params.resolve()
    outlet = NpzOutlet(target)
    outlet.open(RunMeta.of(params))
    outlet.write(Simulation(params).run_samples(100))
    target.mkdir()
    (target / "blocker").write_bytes(b"")
    with pytest.raises(OSError):
        outlet.close()
    assert listing(tmp_path) == ["x.npz", "x.npz/blocker"]


# --- 6. static equilibrium and feasibility -------------------------------------------------


RISKY = [
    {"operating.pinion_torque": 1050.0},
    {"operating.pinion_torque": 1e5},
    {"supports.shaft_stiffness_xy": 1e5},
    {"supports.shaft_stiffness_xy": 3e5},
    {"gear.module_mm": 0.5},
    {"gear.module_mm": 0.3},
    {"mass.gear_inertia_kgmm2": 1e-3},
    {"mass.gear_inertia_kgmm2": 1e-8},
    {"mass.pinion_kg": 1e-5},
    {"operating.speed_fluctuation_hz": 1000.0, "operating.speed_fluctuation_amplitudes": [0.4]},
]
MASS_KEYS = ("mass.pinion_kg", "mass.gear_kg", "mass.gear_inertia_kgmm2")


@pytest.mark.parametrize("overrides", RISKY, ids=[",".join(f"{k}={v}" for k, v in o.items())
                                                    for o in RISKY])
def test_risky_values_run_or_are_refused_clearly(overrides):
    """Values that used to crash either run (finite output for 0.05 s) or raise a ParamError
    naming a key and saying why; never LinAlgError or RuntimeError."""
    params = Params.resolve(overrides=overrides)
    try:
        sim = Simulation(params)
    except NoEquilibriumError as exc:
        text = str(exc)
        assert text.startswith("operating.pinion_torque:")
        assert "the pair carries" in text and "N*m" in text
        return
    except ParamError as exc:
        text = str(exc)
        assert text.split(":")[0] in MASS_KEYS, text
        assert "MHz" in text
        return
    chunk = sim.run_for(0.05)
    assert len(chunk) == 2560
    for name, values in chunk.channels().items():
        assert np.all(np.isfinite(values)), name


@pytest.mark.parametrize("overrides,word", [
    ({"operating.pinion_torque": 1e5}, "operating.pinion_torque"),
    ({"mass.gear_inertia_kgmm2": 1e-8}, "mass.gear_inertia_kgmm2"),
    ({"mass.pinion_kg": 1e-300}, "mass.pinion_kg"),
    ({"mass.gear_inertia_kgmm2": 5e-324}, "mass.gear_inertia_kgmm2"),
])
def test_impossible_values_are_refused(overrides, word):
    """1e5 N*m on a 2.5 mm module pair, and a 1e-8 kg*mm^2 gear (a GHz mode), are refused;
    so are masses whose modes overflow double precision (1e-300 kg, and an inertia whose
    equivalent mass is zero in doubles), which numpy's eigensolver used to refuse with a
    LinAlgError."""
    with pytest.raises(ParamError, match=word):
        Simulation(Params.resolve(overrides=overrides))


def _static_mesh_force(params: Params) -> float:
    geo = geometry_of(params)
    t2 = params["operating.pinion_torque"] * geo.z2 / geo.z1
    return t2 / (geo.r2b * math.cos(geo.beta))


def test_default_equilibrium_parts_centres_and_carries_the_load():
    """At the defaults the start parts the centres (d > d0) and the mesh force over the
    first mesh cycle averages within 5 % of T2 / (R2b cos beta)."""
    params = Params.resolve()
    sim = Simulation(params)
    per_cycle = int(round(sim.mesh_period * sim.fs))
    chunk = sim.run_samples(per_cycle)
    assert chunk.channel("centre_distance")[0] > geometry_of(params).d0
    force = _static_mesh_force(params)
    assert chunk.channel("mesh_force").mean() == pytest.approx(force, rel=0.05)


def test_time_invariant_mesh_starts_in_static_balance():
    """With the mean mesh stiffness, no friction and no fractal, the first samples' mesh
    force equals T2 / (R2b cos beta) (the start is the static balance)."""
    params = Params.resolve(overrides={"mesh.stiffness_model": "mean", "model.friction": False,
                                       "model.fractal": False})
    chunk = Simulation(params).run_samples(10)
    np.testing.assert_allclose(chunk.channel("mesh_force"), _static_mesh_force(params),
                               rtol=0.01)


# --- 7. live torque sequences ---------------------------------------------------------------


def test_live_torque_sequence_stays_finite_and_follows_the_load():
    """50 -> 720 -> 50 -> 0 -> 720 N*m, 0.2 s each, by Simulation.update: never raises,
    finite output, and the mean mesh force of each stage's last 0.1 s follows its load."""
    params = Params.resolve()
    sim = Simulation(params)
    for torque in (50.0, 720.0, 50.0, 0.0, 720.0):
        params = params.updated({"operating.pinion_torque": torque})
        sim.update(params)
        chunk = sim.run_for(0.2)
        assert len(chunk) == 10240
        for name, values in chunk.channels().items():
            assert np.all(np.isfinite(values)), (torque, name)
        mean_force = chunk.channel("mesh_force")[5120:].mean()
        if torque > 0:
            assert mean_force == pytest.approx(_static_mesh_force(params), rel=0.05), torque
        else:
            assert abs(mean_force) < 0.05 * _static_mesh_force(params.updated(
                {"operating.pinion_torque": 50.0}))


def test_feasibility_check_refuses_what_the_node_must_refuse():
    """feasibility.check refuses 1e5 N*m with a ParamError naming the key, and passes
    720 N*m (which runs)."""
    params = Params.resolve()
    with pytest.raises(ParamError, match="operating.pinion_torque"):
        feasibility_check(params.updated({"operating.pinion_torque": 1e5}))
    feasibility_check(params.updated({"operating.pinion_torque": 720.0}))


# --- 8. LiveParams -------------------------------------------------------------------------


def test_live_params_concurrent_proposals_compose():
    """Threads proposing different live keys while another thread applies: the latest set
    holds every thread's last value and the version counts every proposal."""
    old_interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        live = LiveParams(Params.resolve())
        rounds = 200
        plans = {
            "operating.speed_rpm": [800.0 + i for i in range(rounds)],
            "operating.pinion_torque": [10.0 + i for i in range(rounds)],
            "surface.ra_um": [0.05 + 0.001 * i for i in range(rounds)],
            "surface.fractal_dimension": [1.05 + 0.001 * i for i in range(rounds)],
            "realtime.factor": [1.0 + i for i in range(rounds)],
        }
        start = threading.Barrier(len(plans) + 1)
        done = threading.Event()
        applied: list[int] = []
        errors: list[BaseException] = []

        def proposer(key: str, values: list[float]) -> None:
            try:
                start.wait()
                for v in values:
                    live.propose({key: v})
            except BaseException as exc:  # reported below
                errors.append(exc)

        def applier() -> None:
            version = 0
            start.wait()
            while not done.is_set() or live.newer_than(version) is not None:
                newer = live.newer_than(version)
                if newer is not None:
                    version, _ = newer
                    applied.append(version)

        threads = [threading.Thread(target=proposer, args=kv) for kv in plans.items()]
        app = threading.Thread(target=applier)
        for t in [*threads, app]:
            t.start()
        for t in threads:
            t.join(30)
        done.set()
        app.join(30)
    finally:
        sys.setswitchinterval(old_interval)
    assert not errors, errors
    latest = live.latest
    for key, values in plans.items():
        assert latest[key] == values[-1], key
    total = len(plans) * rounds
    assert live.newer_than(total) is None
    assert live.newer_than(0) == (total, latest)
    assert applied == sorted(set(applied)) and applied[-1] == total


@pytest.mark.parametrize("changes", [
    {"operating.speed_rpm": -5.0},
    {"surface.ra_um": 2.0},
    {"operating.speed_rpm": 1200.0, "operating.pinion_torque": -1.0},
    {"no.such_key": 1.0},
])
def test_live_params_refused_proposal_changes_nothing(changes):
    """A refused proposal raises ParamError and leaves the set and the version as they
    were, even when part of it was valid."""
    live = LiveParams(Params.resolve())
    live.propose({"operating.speed_rpm": 900.0})
    before = live.latest
    with pytest.raises(ParamError):
        live.propose(changes)
    assert live.latest is before
    assert live.newer_than(1) is None


def test_live_params_refused_by_check_changes_nothing():
    """A proposal the check refuses (no equilibrium) raises ParamError and changes nothing."""
    live = LiveParams(Params.resolve())
    before = live.latest
    with pytest.raises(ParamError, match="operating.pinion_torque"):
        live.propose({"operating.pinion_torque": 1e5}, check=feasibility_check)
    assert live.latest is before and live.newer_than(0) is None


# --- 9. sweep settings ---------------------------------------------------------------------

TC, RC = 5, 4
SPEEDS = [Axis.of("operating.speed_rpm", 900, 1000, 100)]


def _sweep_base() -> Params:
    return Params.resolve(overrides={"model.fractal": False})


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "r.csv"
    assert run_sweep(_sweep_base().to_json(), SPEEDS, out, TC, RC, workers=0) == 2
    return out


@pytest.fixture
def sweep_copy(swept, tmp_path) -> Path:
    shutil.copytree(swept.parent, tmp_path / "s")
    return tmp_path / "s" / "r.csv"


@pytest.mark.parametrize("change,word", [
    (dict(params={"operating.pinion_torque": 60.0}), "operating.pinion_torque"),
    (dict(transient_cycles=TC + 1), "transient_cycles"),
    (dict(record_cycles=RC + 1), "record_cycles"),
    (dict(lyapunov=True), "lyapunov"),
    (dict(params={"solver.rtol": 1e-7}), "solver.rtol"),
    (dict(params={"solver.atol": 1e-11}), "solver.atol"),
    (dict(axes=[Axis.of("operating.pinion_torque", 40, 50, 10)]), "swept"),
])
def test_sweep_rerun_with_other_settings_is_refused(sweep_copy, change, word):
    """A rerun into the same file with another parameter, cycles, Lyapunov switch, solver
    tolerance or swept key raises a UserError naming what differs; the files are kept."""
    before = {p.name: p.read_bytes() for p in sweep_copy.parent.iterdir()}
    params = _sweep_base().updated(change.get("params", {}))
    with pytest.raises(UserError, match=word):
        run_sweep(params.to_json(), change.get("axes", SPEEDS), sweep_copy,
                  change.get("transient_cycles", TC), change.get("record_cycles", RC),
                  lyapunov=change.get("lyapunov", False), workers=0)
    assert {p.name: p.read_bytes() for p in sweep_copy.parent.iterdir()} == before


def test_sweep_rerun_with_same_settings_computes_nothing(sweep_copy):
    """An identical rerun computes 0 points and leaves the CSV bytes as they were; so does
    one that differs only in keys that cannot change a row (realtime.factor)."""
    csv_bytes = sweep_copy.read_bytes()
    assert run_sweep(_sweep_base().to_json(), SPEEDS, sweep_copy, TC, RC, workers=0) == 0
    assert sweep_copy.read_bytes() == csv_bytes
    paced = _sweep_base().updated({"realtime.factor": 5.0}).to_json()
    assert run_sweep(paced, SPEEDS, sweep_copy, TC, RC, workers=0) == 0
    assert sweep_copy.read_bytes() == csv_bytes


def test_sweep_rows_carry_the_settings_digest(swept):
    """Every row has the same non-empty settings value: the digest of <stem>_settings.json
    and of the SweepSettings of the run."""
    rows = read_results(swept)
    assert [float(r["value"]) for r in rows] == [900.0, 1000.0]
    digests = {r["settings"] for r in rows}
    stored = json.loads((swept.parent / "r_settings.json").read_text())
    assert digests == {stored["digest"]}
    expected = SweepSettings.of(_sweep_base(), SPEEDS, TC, RC, False).digest
    assert stored["digest"] == expected and len(expected) == 16


# --- 10. load() with topics and a time window ------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "x.mcap"
    assert main(["simulate", "--duration", "0.3", "--out", str(path), "--quiet"]) == 0
    return path


@pytest.fixture(scope="module")
def full(recording):
    return load(recording)


@pytest.mark.parametrize("topics,start,end", [
    (["/dte"], 0.1, 0.2),
    (["/acceleration", "/mesh_force"], 0.123, 0.2011),
    (["/friction_force"], None, 0.05),
    (["/dte"], 0.25, None),
    (None, 0.1, 0.1),
    (None, 0.0, 0.3),
])
def test_load_window_returns_the_slice_of_a_full_load(recording, full, topics, start, end):
    """load(topics, start, end) gives only the topics asked, every t in [start, end], and
    exactly the corresponding samples of a full load."""
    rec = load(recording, topics=topics, start=start, end=end)
    asked = set(topics) if topics else set(full.topics)
    assert set(rec.topics) == asked
    if topics is not None:
        assert set(rec.spectra) <= asked
    lo = -math.inf if start is None else start
    hi = math.inf if end is None else end
    for topic, cols in rec.topics.items():
        t_full = full.topics[topic]["t"]
        keep = (t_full >= lo) & (t_full <= hi)
        assert keep.sum() > 0
        assert np.all((cols["t"] >= lo) & (cols["t"] <= hi))
        assert set(cols) == set(full.topics[topic])
        for name, values in cols.items():
            assert np.array_equal(values, full.topics[topic][name][keep]), (topic, name)


def test_load_window_filters_spectra(recording, full):
    """Spectra returned by a windowed load have their t inside [start, end]."""
    assert full.spectra["/spectrum"]["t"].size == 1
    rec = load(recording, start=0.21, end=0.3)
    for topic, spec in rec.spectra.items():
        assert np.all((spec["t"] >= 0.21) & (spec["t"] <= 0.3)), (topic, spec["t"])


def test_load_window_end_before_start_is_an_error(recording):
    """end < start is a RecordingError."""
    with pytest.raises(RecordingError, match="before"):
        load(recording, start=0.2, end=0.1)


def _returned_bytes(rec) -> int:
    arrays = [a for cols in rec.topics.values() for a in cols.values()]
    arrays += [a for spec in rec.spectra.values() for a in spec.values()]
    return sum(a.nbytes for a in arrays)


def _peak_of_load(*args, **kwargs):
    tracemalloc.start()
    try:
        rec = load(*args, **kwargs)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return rec, peak


def test_full_load_memory_stays_near_what_it_returns(recording):
    """A full load peaks at less than twice the bytes of the arrays it returns plus 8 MB."""
    load(recording)  # imports and caches out of the measurement
    rec, peak = _peak_of_load(recording)
    returned = _returned_bytes(rec)
    assert returned > 2_000_000
    assert peak < 2 * returned + 8_000_000, (peak, returned)


def test_windowed_load_memory_stays_near_what_it_returns(tmp_path):
    """Loading 0.1 s of a 2 s recording peaks at less than twice what it returns plus
    8 MB."""
    path = tmp_path / "long.mcap"
    assert main(["simulate", "--duration", "2", "--out", str(path), "--quiet"]) == 0
    load(path, start=1.0, end=1.1)
    rec, peak = _peak_of_load(path, start=1.0, end=1.1)
    returned = _returned_bytes(rec)
    assert rec.topics["/dte"]["t"].size == 5121
    assert peak < 2 * returned + 8_000_000, (peak, returned)


# --- 11. the reading side needs neither rclpy nor numba -------------------------------------


def test_reading_side_imports_neither_rclpy_nor_numba(recording, tmp_path):
    """load, info and recover in a fresh interpreter import no rclpy and no numba module."""
    code = ("import sys; from gear_vib_node.recording import load; "
            "from gear_vib_node.recording.tools import info, recover; "
            f"r = load({str(recording)!r}); info({str(recording)!r}).render(); "
            f"recover({str(recording)!r}, {str(tmp_path / 'copy.mcap')!r}); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy','numba')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
    assert (tmp_path / "copy.mcap").stat().st_size > 0


ROS_MODULES = {"rclpy", "std_msgs", "diagnostic_msgs", "rosgraph_msgs", "rcl_interfaces",
               "builtin_interfaces"}


def _imported_roots(tree: ast.AST) -> set[str]:
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and getattr(node.func, "attr", getattr(node.func, "id", ""))
              in ("import_module", "__import__")):
            roots.add(node.args[0].value.split(".")[0])
    return roots


def test_no_ros_imports_outside_the_ros_package():
    """No module of gear_vib_node outside gear_vib_node/ros imports rclpy or a ROS message
    package."""
    files = [f for f in PKG.rglob("*.py") if "ros" not in f.relative_to(PKG).parts[:1]]
    assert len(files) > 20
    offenders = {}
    for f in files:
        bad = _imported_roots(ast.parse(f.read_text(), str(f))) & ROS_MODULES
        if bad:
            offenders[str(f.relative_to(PKG))] = sorted(bad)
    assert offenders == {}
    # the scan sees what it looks for
    assert _imported_roots(ast.parse("from std_msgs.msg import X\nimport rclpy.node\n")) == {
        "std_msgs", "rclpy"}


# --- 12. gear-vib params -------------------------------------------------------------------


def test_params_listing_header_and_integer_ranges(capsys):
    """gear-vib params prints a header row first, one row per key, and integer ranges as
    integers."""
    assert main(["params"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["key", "value", "unit", "live", "range", "description"]
    rows = {line.split()[0]: line for line in lines[1:]}
    assert set(rows) == set(SCHEMA)
    assert "[64, 4194304]" in rows["spectrum.length"]
    assert "[4096, 1073741824]" in rows["record.chunk_size"]
    for key, spec in SCHEMA.items():
        if spec.type == "int":
            rng = spec.range_text()
            assert "e+" not in rng and "." not in rng.split()[0], (key, rng)
            assert rng in rows[key], key


# --- 13. the recording epoch ----------------------------------------------------------------

START = "2026-01-02T03:04:05Z"
START_NS = int(dt.datetime(2026, 1, 2, 3, 4, 5, tzinfo=dt.UTC).timestamp()) * 10**9


@pytest.fixture(scope="module")
def dated(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("dated") / "x.mcap"
    assert main(["simulate", "--duration", "0.3", "--start-time", START, "--out", str(path),
                 "--quiet"]) == 0
    return path


def test_start_time_sets_metadata_and_every_log_time(dated):
    """--start-time sets start_time_ns; each sample message's log_time is start +
    round(t * 1e9) of its first sample, a spectrum's that of the last sample of its window."""
    from mcap.reader import make_reader

    rec = load(dated)
    assert rec.start_ns == START_NS and rec.meta["start_time_ns"] == str(START_NS)
    t = rec.topics["/dte"]["t"]
    chunk_ends = {START_NS + int(round(x * 1e9)) for x in t[2559::2560]}
    chunk_starts = {START_NS + int(round(x * 1e9)) for x in t[::2560]}
    n_samples = n_spectra = n_pulses = n_summaries = 0
    with open(dated, "rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages():
            msg = array_message(channel.topic, message.log_time, message.data)
            if msg.rows_label == "frequency":
                assert message.log_time in chunk_ends, channel.topic
                n_spectra += 1
                continue
            if msg.rows_label == "pulse":  # stamped with its chunk, like the samples
                assert message.log_time in chunk_starts, channel.topic
                n_pulses += 1
                continue
            if channel.topic == "/summary":  # statistics of its chunk, stamped with it
                assert message.log_time in chunk_starts
                n_summaries += 1
                continue
            first = float(msg.columns()["t"][0])
            assert message.log_time == START_NS + int(round(first * 1e9)), channel.topic
            n_samples += 1
    from gear_vib_node.contract.topics import sample_topics

    # 6 chunks, each with one message per sample topic, the tachometer, the sensor (its
    # first sample stamped with its own time, checked above; +1: the look-ahead's) and the
    # condition, and a pulse table per chunk with a pulse (1000 rpm: 0.06, 0.12, 0.18, 0.24 s)
    assert n_samples == 6 * (len(sample_topics()) + 3) + 1 and n_spectra == 1 and n_pulses == 4
    assert n_summaries == 6


def test_info_shows_the_date_and_the_sample_span(dated):
    """info().render() shows the start date and t = first .. last sample (the last sample,
    not the last message's first)."""
    t = load(dated).topics["/dte"]["t"]
    text = info(dated).render()
    assert "2026-01-02" in text
    assert f"t = {t[0]:.6f} .. {t[-1]:.6f} s" in text
    assert "0.299980" in text
    assert "2026-01-02T03:04:05.000000Z .. 2026-01-02T03:04:05.299980Z" in text


@pytest.mark.parametrize("bad", ["yesterday", "1969-12-31T23:59:59Z", "-5", "nan", "inf",
                                 "2026-13-01"])
def test_bad_start_time_is_one_line(capsys, tmp_path, no_simulation, bad):
    """A --start-time that is no time (or before 1970) is exit 2, one line naming the
    option; nothing written."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.mcap", "--start-time", bad),
                          tmp_path)
    assert "--start-time" in line


@pytest.mark.parametrize("value,word", [("nonsense", "not a topic"), ("/ns/dte,bogus", "bogus")])
def test_record_topics_must_name_topics(capsys, tmp_path, value, word):
    """record.topics names msgs_doc topics (relative or absolute); anything else is refused
    before a run, naming the allowed topics."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.mcap", "--set",
                                                f"record.topics={value}"), tmp_path)
    assert "record.topics" in line and word in line and "acceleration" in line


@pytest.mark.parametrize("value", ["0.05", "0.0999"])
def test_status_period_is_off_or_at_least_a_tenth(capsys, tmp_path, value):
    """node.status_period_s is 0 (off) or at least 0.1 s: a flood of status lines is not a
    status line."""
    line, _ = cli_refuses(capsys, simulate_argv(tmp_path / "x.npz", "--set",
                                                f"node.status_period_s={value}"), tmp_path)
    assert "node.status_period_s" in line and "0.1" in line


# --- 14. a long-running node's heaps ---------------------------------------------------------


def _rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS in /proc/self/status")


@pytest.mark.skipif(not sys.platform.startswith("linux") or heap._libc() is None,
                    reason="malloc_trim is glibc's")
def test_trim_heaps_returns_the_free_pages_inside_a_fragmented_heap():
    """Blocks freed below a live one stay resident until trim_heaps hands them back: 46 MB
    of 64 kB holes, every eighth block kept, drop by more than 20 MB."""
    page = 4096
    blocks = [bytearray(65536) for _ in range(800)]
    for b in blocks:
        b[::page] = b"\x01" * (len(b) // page)  # touched: resident, whatever calloc did
    kept = blocks[7::8]  # the free ones lie between live ones: not at the top of a heap
    del blocks, b
    before = _rss_bytes()
    assert heap.trim_heaps()
    released = before - _rss_bytes()
    assert released > 20_000_000, released
    assert len(kept) == 100  # the live blocks stayed live through the trim


_HOLD_PROBE = """
import sys
from pathlib import Path
from gear_vib_node.host import process as heap

def rss():
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024

assert heap.hold_mmap_threshold(int(sys.argv[1]))
blocks = [bytearray(200_000) for _ in range(200)]
for b in blocks:
    b[::4096] = b"\\x01" * len(range(0, len(b), 4096))
before = rss()
del blocks[::2], b  # every other block: holes between live ones
print(before - rss())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux") or heap._libc() is None,
                    reason="mallopt is glibc's")
def test_held_mmap_threshold_returns_freed_blocks_at_once():
    """With the threshold held at its 128 kB, 200 kB blocks freed between live ones go
    back to the system at once (20 MB of them); held at 16 MB (as high as glibc raises
    its own after a large block), they stay resident."""
    def released(threshold: int) -> int:
        out = subprocess.run([sys.executable, "-c", _HOLD_PROBE, str(threshold)],
                             check=True, capture_output=True, text=True)
        return int(out.stdout.strip())

    assert released(heap.STREAM_MMAP_THRESHOLD) > 15_000_000
    assert released(16 << 20) < 5_000_000
