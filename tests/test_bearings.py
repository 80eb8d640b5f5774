"""The ball support model (issue 38): its bearing table and fault frequencies, its Hertz
contact, its chunk invariance, its refusals, and the defects' lines in the envelope
spectrum of the pinion bearing's accelerometer at the catalogue frequencies."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.dsp.envelope import best_band, line_db, squared_envelope_spectrum
from gear_vib_node.errors import ParamError
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.model.bearing import stiffness_at
from gear_vib_node.model.bearing_table import ROWS, TABLE, bearing_of
from gear_vib_node.model.packing import pack
from gear_vib_node.model.slots import HOUSING, LAG, N_STATE_BALL, B
from gear_vib_node.numerics.simulation import Simulation

BALL = {"supports.bearing_model": "ball"}
SPEED_RPM = 1500.0


@pytest.mark.parametrize("designation, bpfi, bpfo, ftf, two_bsf", [
    ("6205", 5.4152, 3.5848, 0.39828, 4.7135),  # CWRU's drive-end table
    ("6203", 4.9469, 3.0530, 0.3817, 3.9874),  # CWRU's fan-end table
])
def test_fault_frequencies_are_cwru_s(designation, bpfi, bpfo, ftf, two_bsf):
    f = TABLE[designation].bearing.frequencies()
    assert f["bpfi"] == pytest.approx(bpfi, abs=2e-4)
    assert f["bpfo"] == pytest.approx(bpfo, abs=2e-4)
    assert f["ftf"] == pytest.approx(ftf, abs=2e-4)
    assert 2 * f["bsf"] == pytest.approx(two_bsf, abs=5e-4)


def test_every_row_is_a_possible_bearing_with_a_source():
    names = [r.designation for r in ROWS]
    for series in ("62", "63"):
        assert all(f"{series}{i:02d}" in names for i in range(11))
    for r in ROWS:
        assert not r.bearing.problem(), r.designation
        assert r.bore_mm < r.bearing.pitch_mm < r.outside_mm
        assert r.source


def test_contact_constant_is_the_two_races_in_series():
    ki, ko, kc = TABLE["6205"].bearing.contact_constants()
    assert kc == pytest.approx((ki ** (-2 / 3) + ko ** (-2 / 3)) ** -1.5)
    assert 5e9 < kc < 2e10  # Harris: of order 1e10 N/m^1.5 for a 8 mm ball
    assert ki < ko  # the convex inner race conforms less: a stiffer point


def test_zero_clearance_bearing_is_hertzian_as_a_whole():
    """Without clearance every ball's deflection is u cos(phi): F grows as u^1.5, so the
    tangent stiffness is 1.5 times the secant one; a clearance makes it stiffen more."""
    params = Params.resolve(overrides={**BALL, "bearing.clearance_um": 0.0})
    row = pack(params).bearings[0]
    secant, tangent = stiffness_at(row, np.array([0.0, -1000.0]))
    assert tangent / secant == pytest.approx(1.5, rel=1e-6)
    loose = pack(params.updated({"bearing.clearance_um": 20.0})).bearings[0]
    secant2, tangent2 = stiffness_at(loose, np.array([0.0, -1000.0]))
    assert tangent2 / secant2 > 1.6 and secant2 < secant


def test_overrides_replace_the_row():
    params = Params.resolve(overrides={**BALL, "bearing.pinion_balls": 12,
                                       "bearing.pinion_ball_mm": 6.0})
    b = bearing_of(params, "pinion")
    assert (b.balls, b.ball_mm, b.pitch_mm) == (12, 6.0, 39.04)


@pytest.mark.parametrize("overrides, message", [
    ({"fault.bearing_location": "outer", "fault.bearing_defect_mm": 0.3},
     "needs supports.bearing_model ball"),
    ({**BALL, "fault.bearing_location": "inner", "fault.bearing_defect_mm": 8.0},
     "as wide as the pinion's balls"),
    ({**BALL, "bearing.gear_balls": 40}, "do not fit"),
    ({**BALL, "bearing.pinion_ball_mm": 30.0}, "smaller than the pitch radius"),
    ({**BALL, "bearing.clearance_um": 300.0}, "allowed \\[0, 200\\] um"),
    ({**BALL, "bearing.gear_journal_kg": 0.0005}, "allowed \\[0.001, 100\\] kg"),
])
def test_bad_bearings_are_refused_naming_the_key(overrides, message):
    with pytest.raises(ParamError, match=message) as err:
        Params.resolve(overrides=overrides)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("extreme", [
    {"bearing.clearance_um": 0.0}, {"bearing.clearance_um": 200.0},
    {"bearing.pinion_journal_kg": 0.001}, {"bearing.gear_journal_kg": 100.0},
    {"bearing.pinion_balls": 60, "bearing.pinion_ball_mm": 2.0},
    {"fault.bearing_location": "outer", "fault.bearing_defect_mm": 7.9,
     "fault.bearing_defect_depth_um": 10000.0, "fault.bearing_slip": 0.1},
])
def test_the_ranges_ends_run(extreme):
    """Each end of the bearing keys' ranges runs, finite (a 500 um clearance, once
    allowed, made the start's Newton step singular and then the solver underflow)."""
    sim = Simulation(Params.resolve(overrides={**BALL, "operating.speed_rpm": SPEED_RPM,
                                               **extreme}))
    chunk = sim.run_for(0.01)
    assert np.all(np.isfinite(chunk.values)) and np.all(np.isfinite(chunk.states))


def test_linear_supports_keep_their_state():
    sim = Simulation(Params.resolve())
    assert sim.state.y.size == 14
    assert sim.run_for(0.001).states.shape[1] == 14


def test_ball_run_is_the_same_however_it_is_cut():
    """Defect, cage slip and housing forces: one chunk against three, to the bit."""
    params = Params.resolve(overrides={
        **BALL, "operating.speed_rpm": SPEED_RPM, "fault.bearing_location": "inner",
        "fault.bearing_defect_mm": 0.356, "fault.bearing_slip": 0.02})
    whole = Simulation(params).run_samples(3000)
    cut = Simulation(params)
    parts = [cut.run_samples(n) for n in (1000, 1, 1999)]
    assert whole.states.shape[1] == N_STATE_BALL + 4
    np.testing.assert_array_equal(whole.states, np.vstack([c.states for c in parts]))
    np.testing.assert_array_equal(whole.values, np.vstack([c.values for c in parts]))
    assert np.any(whole.states[:, LAG] != 0.0)  # the cage slipped


def test_without_slip_the_cage_keeps_its_angle():
    params = Params.resolve(overrides={**BALL, "fault.bearing_slip": 0.0})
    chunk = Simulation(params).run_samples(2000)
    assert np.all(chunk.states[:, LAG:LAG + 2] == 0.0)


def test_static_start_carries_the_load():
    """At rest the bearings carry each body's share of the mesh force and the weights:
    the housing forces at t = 0 balance them (within the start's ringing)."""
    params = Params.resolve(overrides=BALL)
    m = pack(params)
    sim = Simulation(params)
    first = sim.run_samples(1).states[0]
    load = np.hypot(*first[HOUSING:HOUSING + 2])
    weights = 9.80665 * (params["mass.pinion_kg"] + m.bearings[0, B.MJ])
    assert 0.5 * 1862 < load < 1862 + weights + 50  # the nominal mesh force is 1862 N


def _envelope_lines(location: str) -> tuple[np.ndarray, np.ndarray]:
    """The squared-envelope spectrum of the pinion bearing's accelerometer, 1500 rpm, a
    0.356 mm defect (none: healthy), 2 s after a 0.3 s start."""
    over = {**BALL, "operating.speed_rpm": SPEED_RPM, "sensor.locations": [
        "pinion_bearing.y"]}
    if location != "none":
        over.update({"fault.bearing_location": location, "fault.bearing_defect_mm": 0.356})
    params = Params.resolve(overrides=over)
    sim, chain = Simulation(params), SensorChain.of(params)
    start = sim.run_for(0.3)
    chain.process(start.first_index, start.states, start.values)
    chunk = sim.run_for(2.0)
    x = chain.process(chunk.first_index, chunk.states, chunk.values).table[:, 1]
    band = best_band(x, chain.rate_hz, min_hz=2000.0, max_hz=0.4 * chain.rate_hz)
    return squared_envelope_spectrum(x, chain.rate_hz, band)


@pytest.fixture(scope="module")
def healthy():
    return _envelope_lines("none")


@pytest.mark.parametrize("location, order, times, sidebands", [
    ("outer", "bpfo", 1.0, ()),
    ("inner", "bpfi", 1.0, (-1.0, 1.0)),
    ("ball", "bsf", 2.0, ()),  # a ball strikes both races: 2 BSF
])
def test_defect_lines_stand_at_the_catalogue_frequency(location, order, times, sidebands,
                                                       healthy):
    f, a = _envelope_lines(location)
    fh, ah = healthy
    fr = SPEED_RPM / 60.0
    line = times * TABLE["6205"].bearing.frequencies()[order] * fr
    for h in (1, 2):
        db, at = line_db(f, a, h * line)
        assert abs(at - h * line) <= 0.015 * h * line
        assert db > 15.0, (h, db)
    # over the healthy bearing's, which has a ball-pass line of its own
    peak = a[np.argmin(np.abs(f - line))]
    assert peak > 3.0 * ah[np.argmin(np.abs(fh - line))]
    for side in sidebands:
        db, _ = line_db(f, a, line + side * fr)
        assert db > 15.0, (side, db)


def test_bearings_command_prints_the_frequencies():
    out = subprocess.run([sys.executable, "-m", "gear_vib_node", "bearings", "--set",
                          "operating.speed_rpm=1500"], capture_output=True, text=True,
                         check=True).stdout
    assert "BPFO      3.5848     89.62" in out
    assert "6208" in out


def test_bearings_doc_holds_the_table():
    from pathlib import Path

    from gear_vib_node.model.bearing_table import markdown_table

    text = (Path(__file__).resolve().parents[1] / "docs" / "BEARINGS.md").read_text()
    section = text.split("<!-- bearing-table:begin -->\n")[1].split(
        "<!-- bearing-table:end -->")[0]
    assert section.strip() == markdown_table().strip()


@pytest.fixture(scope="module")
def bearing_npz(tmp_path_factory):
    """Two 1.2 s runs at 1500 rpm with the ball supports, after 0.3 s discarded (the
    start's ringing is an impulse too): a healthy pinion bearing and one with a 0.356 mm
    outer-race defect (.npz, every model channel)."""
    from gear_vib_node.cli.main import main

    folder = tmp_path_factory.mktemp("bearing")
    out = {}
    for name, extra in (("healthy", []), ("outer", [
            "--set", "fault.bearing_location=outer", "--set", "fault.bearing_defect_mm=0.356"])):
        path = folder / f"{name}.npz"
        assert main(["simulate", "--duration", "1.2", "--transient", "0.3", "--out",
                     str(path), "--quiet", "--set", "supports.bearing_model=ball", "--set",
                     f"operating.speed_rpm={SPEED_RPM}", *extra]) == 0
        out[name] = path
    return out


def test_indicators_report_the_envelope_lines(bearing_npz, tmp_path):
    from gear_vib_node.batch.features import read_features, write_features
    from gear_vib_node.dsp.envelope import ENVELOPE_INDICATORS

    rows = {}
    for name, path in bearing_npz.items():
        out = tmp_path / f"{name}.csv"
        assert write_features(path, out, "pinion", ["acc_y1"]) == 1
        (rows[name],) = read_features(out)
        assert set(ENVELOPE_INDICATORS) <= set(rows[name])
    outer, healthy = rows["outer"], rows["healthy"]
    assert float(outer["bpfo_1x_db"]) > 15.0
    assert float(outer["bpfo_1x_db"]) > float(healthy["bpfo_1x_db"]) + 3.0
    assert float(outer["spectral_kurtosis"]) > float(healthy["spectral_kurtosis"])
    assert float(outer["envelope_lo_hz"]) >= 2000.0


def test_plot_draws_the_envelope_with_the_lines(bearing_npz, tmp_path):
    from gear_vib_node.plots.files import plot_file

    paths = plot_file(bearing_npz["outer"], "envelope", tmp_path, channels=["acc_y1",
                                                                            "acc_y2"])
    assert [p.name for p in paths] == ["outer_envelope_acc_y1.png",
                                       "outer_envelope_acc_y2.png"]
    assert all(p.stat().st_size > 20_000 for p in paths)


def test_a_scenario_grows_a_defect_and_the_truth_follows(tmp_path):
    """A defect that grows in steps (a scenario's ramp of its width): each chunk's
    condition carries the width in force, and the journal's contact opens only once the
    defect has a width (the housing force departs from the healthy run's)."""
    path = tmp_path / "grow.yaml"
    path.write_text("steps:\n  - at: 0.05\n    ramp: {fault.bearing_defect_mm: 0.356}\n"
                    "    over: 0.1\n")
    base = {**BALL, "operating.speed_rpm": SPEED_RPM, "fault.bearing_location": "outer"}
    grown = Simulation(Params.resolve(overrides={**base, "scenario.file": str(path),
                                                 "scenario.ramp_steps": 4}))
    healthy = Simulation(Params.resolve(overrides=base))
    chunks = [grown.run_for(0.025) for _ in range(8)]
    rows = np.vstack([c.condition_rows() for c in chunks])
    from gear_vib_node.contract.channels import CONDITION

    width = rows[:, list(CONDITION).index("bearing_defect_mm")]
    assert width[0] == 0.0 and width[-1] == pytest.approx(0.356)
    assert np.all(np.diff(width) >= 0.0)
    ref = healthy.run_for(0.2).states[:, HOUSING + 1]
    got = np.concatenate([c.states[:, HOUSING + 1] for c in chunks])
    before = int(0.05 * grown.fs)
    np.testing.assert_array_equal(got[:before], ref[:before])
    assert np.max(np.abs(got[before:] - ref[before:])) > 1.0  # N: the defect's impacts


def test_the_bearing_dataset_example_has_cwru_s_classes(tmp_path, capsys):
    """datasets/bearings.yaml: healthy and the three locations at CWRU's three widths and
    three speeds, each a valid member (the dry run resolves every one)."""
    import itertools
    from pathlib import Path

    import yaml

    from gear_vib_node.cli.main import main
    from gear_vib_node.model import faults

    spec = Path(__file__).resolve().parents[1] / "datasets" / "bearings.yaml"
    assert main(["dataset", "--spec", str(spec), "--out", str(tmp_path / "d"),
                 "--dry-run"]) == 0
    assert "36 members" in capsys.readouterr().out
    doc = yaml.safe_load(spec.read_text())
    keys = list(doc["factors"])
    labels = {faults.label(Params.resolve(overrides={**doc["base"]["parameters"],
                                                     **dict(zip(keys, values, strict=True))}))
              for values in itertools.product(*doc["factors"].values())}
    assert labels == {"healthy", "bearing_outer", "bearing_inner", "bearing_ball"}
