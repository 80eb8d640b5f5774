"""Scenarios, speed and load profiles, the random load, the tachometer and order tracking."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_vib_node.cli import main
from gear_vib_node.config.params import Params
from gear_vib_node.config.scenario import load_scenario, parse_scenario
from gear_vib_node.dsp import indicators as ind
from gear_vib_node.errors import ParamError
from gear_vib_node.measurement.tacho import Tacho, speed_from_pulses
from gear_vib_node.numerics.profiles import RandomLoad
from gear_vib_node.numerics.simulation import Simulation

Z1, Z2 = 23, 47
RUNUP = """
end: hold
steps:
  - at: 0.0
    set: {operating.speed_rpm: 600}
  - at: 0.5
    ramp: {operating.speed_rpm: 1800}
    over: 20.0
"""


def _write(tmp_path, text: str, name: str = "s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _params(**over) -> Params:
    return Params.resolve(overrides={k.replace("__", "."): v for k, v in over.items()})


@pytest.fixture(scope="module")
def runup(tmp_path_factory):
    """A run-up 600 -> 1800 rpm over 20 s with a tachometer of 2 pulses per revolution
    on both shafts, at 12.8 kHz, cut into 0.05 s chunks: (chunks, tacho pulses)."""
    path = _write(tmp_path_factory.mktemp("runup"), RUNUP)
    params = _params(scenario__file=str(path), output__sample_rate_hz=12800.0,
                     tacho__pulses_per_rev=2, tacho__shafts="both")
    sim = Simulation(params)
    tacho = Tacho.of(params)
    chunks, pulses = [], []
    for _ in range(int(21.0 / 0.05)):
        c = sim.run_samples(640)
        chunks.append(c)
        pulses.append(tacho.pulses(c.channels()))
    return chunks, np.vstack(pulses)


def _joined(chunks, name: str) -> np.ndarray:
    return np.concatenate([c.channel(name) for c in chunks])


def test_a_runup_speed_from_the_tacho_follows_the_ramp(runup):
    chunks, pulses = runup
    t = pulses[pulses[:, 1] == 0, 0]
    mid, rpm = speed_from_pulses(t, 2)
    expected = np.clip(600.0 + 60.0 * (mid - 0.5), 600.0, 1800.0)
    assert np.max(np.abs(rpm / expected - 1.0)) < 1e-3
    # the pulse count: whole revolutions x pulses per revolution
    angle = _joined(chunks, "angle_pinion")
    assert t.size == math.floor(angle[-1] / (2 * math.pi) * 2) - math.floor(
        angle[0] / (2 * math.pi) * 2)
    gear = pulses[pulses[:, 1] == 1]
    angle2 = _joined(chunks, "angle_gear")
    assert gear.shape[0] == math.floor(angle2[-1] / math.pi) - math.floor(angle2[0] / math.pi)
    assert np.all(np.diff(pulses[pulses[:, 1] == 0, 2]) == 1)  # every pulse, in order


def test_the_angle_is_continuous_at_every_chunk_boundary(runup):
    chunks, _ = runup
    angle, speed = _joined(chunks, "angle_pinion"), _joined(chunks, "speed_pinion")
    fs = 12800.0
    # the angle's step is the mean of the speeds at its ends (a linear ramp: exactly)
    step = np.diff(angle) - 0.5 * (speed[1:] + speed[:-1]) / fs
    assert np.max(np.abs(step)) < 1e-9
    edges = np.cumsum([len(c) for c in chunks])[:-1] - 1
    assert np.max(np.abs(step[edges])) < 1e-9


def test_the_order_spectrum_of_a_runup_is_sharp_where_the_spectrum_smears(runup):
    chunks, _ = runup
    x, angle = _joined(chunks, "acc_y1"), _joined(chunks, "angle_pinion")
    keep = _joined(chunks, "t") > 1.0
    orders, amp = ind.order_spectrum(x[keep], angle[keep])
    band = (orders > 18) & (orders < 28)
    # the largest peak of the whole order spectrum sits at the mesh order (to a few bins
    # of 1/400 order: the response's amplitude and phase move through the resonances)
    assert abs(orders[np.argmax(np.where(orders > 0.5, amp, 0))] - Z1) < 0.02
    near = band & (np.abs(orders - Z1) <= 0.5)
    assert np.sum(amp[near] ** 2) > 0.9 * np.sum(amp[band] ** 2)
    # the same signal's plain spectrum: the mesh smeared over 240 .. 690 Hz
    spec = np.abs(np.fft.rfft(x[keep] - x[keep].mean()))
    freq = np.fft.rfftfreq(int(keep.sum()), 1 / 12800.0)
    mesh = (freq > 240) & (freq < 690)
    width = 0.5 * 1200.0 / 60.0  # half an order at the mean speed, Hz
    peak = freq[mesh][np.argmax(spec[mesh])]
    assert np.sum(spec[mesh & (np.abs(freq - peak) <= width)] ** 2) < 0.2 * np.sum(
        spec[mesh] ** 2)


def test_order_map_of_a_runup_keeps_the_mesh_on_its_order(runup, tmp_path):
    chunks, _ = runup
    rpm, orders, amp = ind.order_map(_joined(chunks, "acc_y1"), _joined(chunks, "angle_pinion"),
                                     _joined(chunks, "speed_pinion"), revs=8)
    assert rpm[0] < 700 and rpm[-1] > 1700 and np.all(np.diff(rpm) >= 0)
    near = (orders > 18) & (orders < 28)
    peaks = orders[near][np.argmax(amp[:, near], axis=1)]
    assert np.all(peaks == Z1)


def test_a_scenario_run_is_the_same_however_it_is_cut(tmp_path):
    """Ramps of speed, torque and roughness, a random load: chunks of 0.01 s and of
    0.2 s give the same samples and the same ground truth."""
    path = _write(tmp_path, """
end: loop
steps:
  - at: 0.0
    set: {operating.speed_rpm: 900}
  - at: 0.05
    ramp: {operating.speed_rpm: 1300, operating.pinion_torque: 80, surface.ra_um: 0.3}
    over: 0.2
  - at: 0.33
    set: {operating.pinion_torque: 40}
""")
    params = _params(scenario__file=str(path), operating__torque_noise_nm=3.0,
                     operating__torque_noise_time_s=0.01)

    def cut(seconds: float):
        sim = Simulation(params)
        n = int(round(seconds * sim.fs))
        return [sim.run_samples(n) for _ in range(int(round(0.8 / seconds)))]

    small, large = cut(0.01), cut(0.2)
    assert np.array_equal(np.concatenate([c.values for c in small]),
                          np.concatenate([c.values for c in large]))
    rows_small = np.vstack([c.condition_rows() for c in small])
    rows_large = np.vstack([c.condition_rows() for c in large])
    changes = rows_large[1:][np.any(np.diff(rows_large[:, 1:], axis=0) != 0, axis=1)]
    assert all(any(np.array_equal(r, s) for s in rows_small) for r in changes)
    # the loop: the steps come again after the timeline's length (0.33 s)
    speed = np.concatenate([c.channel("speed_pinion") for c in large]) * 60 / (2 * math.pi)
    t = np.concatenate([c.t for c in large])
    assert speed[np.searchsorted(t, 0.34)] == pytest.approx(900.0, abs=0.5)
    assert speed[np.searchsorted(t, 0.60)] == pytest.approx(1300.0, abs=0.5)


def test_the_torque_balances_on_average_with_the_random_load():
    """At 30 rpm, quasi-static: the mean mesh force carries the mean load, random part
    included, as the kernel interpolates it."""
    params = _params(operating__speed_rpm=30.0, model__friction=False, model__fractal=False,
                     operating__torque_noise_nm=5.0, operating__torque_noise_time_s=0.05)
    sim = Simulation(params)
    sim.skip(0.3)
    c = sim.run_for(2.0)
    noise = RandomLoad.of(params).at(c.t)
    from gear_vib_node.model.geometry import geometry_of

    geo = geometry_of(params)
    load = (params["operating.pinion_torque"] + noise) * Z2 / Z1
    f_expected = load / (geo.r2b * math.cos(geo.beta))
    assert c.channel("mesh_force").mean() == pytest.approx(f_expected.mean(), rel=2e-3)
    assert np.std(noise) > 2.0  # the random load is really there
    # and it is the same process however it is sampled
    other = RandomLoad.of(params)
    assert np.array_equal(other.at(c.t[::7]), noise[::7])


def test_a_live_speed_change_ramps_at_its_rate():
    params = _params(operating__speed_ramp_rpm_per_s=2000.0)
    sim = Simulation(params)
    sim.run_for(0.1)
    sim.update(params.updated({"operating.speed_rpm": 1400.0}))
    c = sim.run_for(0.3)
    rpm = c.channel("speed_pinion") * 60 / (2 * math.pi)
    t = c.t - c.t[0]
    assert rpm[np.searchsorted(t, 0.1)] == pytest.approx(1000.0 + 2000.0 * 0.1, rel=1e-3)
    assert rpm[-1] == pytest.approx(1400.0)
    rows = c.condition_rows()
    assert rows[0, 1] == pytest.approx(1000.0, abs=0.1)  # in force, not the target


def test_the_condition_carries_a_held_speed_and_torque_as_given():
    """Held, the speed and the torque in force are the keys' values to the bit, not their
    round trip through rad/s and the gear side (800 rpm came back 800.0000000000001, 16
    N*m 16.000000000000004): the condition prints what the manifest prints. After a ramp
    ends, its target likewise; in its course, the ramp's value."""
    params = _params(operating__speed_rpm=800.0, operating__pinion_torque=16.0,
                     operating__speed_ramp_rpm_per_s=20000.0, model__fractal=False)
    sim = Simulation(params)
    first = sim.run_for(0.01).condition_rows()
    assert (first[0, 1], first[0, 2]) == (800.0, 16.0)
    sim.update(params.updated({"operating.speed_rpm": 7.0 + 800.0,
                               "operating.pinion_torque": 32.0}))
    during = sim.run_for(0.0002).condition_rows()  # a 0.35 ms ramp: still in its course
    assert 800.0 < during[-1, 1] < 807.0
    sim.run_for(0.01)
    after = sim.run_for(0.01).condition_rows()  # a chunk's row is at its start
    assert (after[0, 1], after[0, 2]) == (807.0, 32.0)


def test_a_stepped_ramp_of_another_key_lands_on_its_steps(tmp_path):
    path = _write(tmp_path, """
steps:
  - at: 0.1
    ramp: {surface.ra_um: 0.5}
    over: 0.2
""")
    sim = Simulation(_params(scenario__file=str(path), scenario__ramp_steps=4))
    rows = np.vstack([sim.run_for(0.05).condition_rows() for _ in range(8)])
    ra = {round(t, 6): r for t, r in zip(rows[:, 0], rows[:, 3], strict=True)}
    assert [ra[t] for t in (0.15, 0.2, 0.25, 0.3)] == pytest.approx([0.2, 0.3, 0.4, 0.5])


@pytest.mark.parametrize("text,words", [
    ("steps:\n  - at: 0\n    set: {operating.sped_rpm: 900}\n", "step 1: unknown parameter"),
    ("steps:\n  - at: 1\n    set: {operating.speed_rpm: 900}\n"
     "  - at: 0.5\n    set: {operating.speed_rpm: 800}\n", "step 2: at 0.5 s is before"),
    ("steps:\n  - at: 0\n    set: {operating.speed_rpm: -5}\n",
     "step 1: operating.speed_rpm: -5"),
    ("steps:\n  - at: 0\n    set: {gear.teeth_pinion: 30}\n",
     "step 1: gear.teeth_pinion is read-only"),
    ("steps:\n  - at: 0\n    ramp: {model.friction: false}\n    over: 1\n",
     "step 1: model.friction is a bool"),
    ("steps:\n  - at: 0\n    ramp: {operating.speed_rpm: 900}\n", "step 1: over"),
    ("end: later\nsteps:\n  - at: 0\n    hold: true\n", "end: 'later'; allowed: hold"),
    ("steps:\n  - at: 0\n    set: {fault.crack_depth_mm: 1}\n",
     "step 1: fault.crack_depth_mm: 1.0 needs mesh.stiffness_model potential_energy"),
])
def test_a_bad_scenario_is_refused_naming_the_entry(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(ParamError) as err:
        load_scenario(path, _params())
    assert words in str(err.value) and str(path) in str(err.value)


def test_a_bad_scenario_is_refused_before_the_run(tmp_path, capsys):
    path = _write(tmp_path, "steps:\n  - at: 0\n    set: {gear.module_mm: 3}\n")
    out = tmp_path / "x.npz"
    rc = main(["simulate", "--duration", "0.1", "--scenario", str(path), "--out", str(out)])
    assert rc == 2 and not out.exists()
    assert "step 1: gear.module_mm is read-only" in capsys.readouterr().err


def test_the_end_stop_ends_a_simulate_run(tmp_path):
    path = _write(tmp_path, "end: stop\nsteps:\n  - at: 0.2\n    hold: true\n")
    out = tmp_path / "x.npz"
    assert main(["simulate", "--duration", "1", "--scenario", str(path), "--out", str(out),
                 "--quiet"]) == 0
    z = np.load(out)
    assert z["t"][-1] < 0.2 <= z["t"][-1] + 2 / 51200.0
    assert "end: stop" in str(z["scenario"])


def test_loop_repeats_the_actions():
    sc = parse_scenario({"end": "loop", "steps": [
        {"at": 0.0, "set": {"surface.ra_um": 0.2}},
        {"at": 1.0, "ramp": {"surface.ra_um": 0.4}, "over": 1.0}]}, _params())
    times = [a.t for a in sc.actions_between(0.0, 6.5)]
    assert times == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


def test_tacho_levels_duty_and_pulses_are_chunk_invariant():
    params = _params(tacho__pulses_per_rev=4, tacho__duty=0.25, tacho__high_v=12.0,
                     tacho__angle_deg=30.0)
    chunk = Simulation(params).run_for(0.3)
    levels = Tacho.of(params).levels(chunk.channels())["tacho_pinion"]
    assert set(np.unique(levels)) == {0.0, 12.0}
    assert np.mean(levels == 12.0) == pytest.approx(0.25, abs=0.01)
    assert not np.any(Tacho.of(params).levels(chunk.channels())["tacho_gear"])
    whole = Tacho.of(params).pulses(chunk.channels())
    tacho = Tacho.of(params)
    parts = []
    for a, b in ((0, 1), (1, 999), (999, 5000), (5000, chunk.t.size)):
        cut = {k: v[a:b] for k, v in chunk.channels().items()}
        parts.append(tacho.pulses(cut))
    assert np.array_equal(np.vstack(parts), whole)
    # the first rise at 30 deg: 1/12 revolution after t = 0 at 1000 rpm
    assert whole[0, 0] == pytest.approx(30.0 / 360.0 * 0.06, rel=1e-9)
    assert whole.shape[0] == math.floor((chunk.channel("angle_pinion")[-1] - math.radians(30))
                                        / (2 * math.pi) * 4) + 1


def test_outputs_carry_the_tacho_and_the_scenario(tmp_path):
    path = _write(tmp_path, RUNUP)
    from gear_vib_node.recording.reader import load

    for suffix in ("npz", "mcap"):
        out = tmp_path / f"x.{suffix}"
        assert main(["simulate", "--duration", "0.6", "--scenario", str(path), "--out",
                     str(out), "--quiet"]) == 0
        if suffix == "npz":
            z = np.load(out)
            t_pulses, tacho = z["pulse_t"], z["tacho_pinion"]
            speed = z["condition_speed_rpm"]
            text = str(z["scenario"])
        else:
            rec = load(out)
            t_pulses, tacho = rec.pulses["t"], rec.topics["/tacho"]["tacho_pinion"]
            speed = rec.condition["speed_rpm"]
            text = rec.meta["scenario"]
        assert t_pulses.size == 6 and tacho.max() == 5.0  # 600 rpm: a pulse per 0.1 s
        assert speed[0] == 600.0 and speed[-1] > 600.0  # the ramp from 0.5 s
        assert "ramp: {operating.speed_rpm: 1800}" in text


def test_a_change_inside_a_chunk_is_one_entry_of_the_condition_metadata(tmp_path):
    """A speed set at 0.03 s, inside the second 0.02 s chunk: that chunk's condition message
    has two rows (its start, the change), and the file's ground truth lists the start and the
    change, nothing else, each with its own time."""
    from gear_vib_node.recording.reader import load

    path = _write(tmp_path, "steps:\n  - at: 0.03\n    set: {operating.speed_rpm: 1200}\n")
    out = tmp_path / "x.mcap"
    assert main(["simulate", "--duration", "0.1", "--scenario", str(path), "--out", str(out),
                 "--quiet", "--set", "output.chunk_s=0.02"]) == 0
    rec = load(out)
    assert [(round(r["t"], 9), r["speed_rpm"]) for r in rec.condition_log] == [
        (0.0, 1000.0), (0.03, 1200.0)]
    assert np.round(rec.condition["t"], 9).tolist() == [0.0, 0.02, 0.03, 0.04, 0.06, 0.08]


def test_plot_draws_an_order_map(tmp_path):
    path = _write(tmp_path, """
steps:
  - at: 0.0
    ramp: {operating.speed_rpm: 1600}
    over: 2.0
""")
    out = tmp_path / "r.mcap"
    assert main(["simulate", "--duration", "2", "--scenario", str(path), "--out", str(out),
                 "--quiet", "--set", "output.sample_rate_hz=12800"]) == 0
    pytest.importorskip("matplotlib")
    from gear_vib_node.plots.files import plot_file

    pngs = plot_file(out, "orders", tmp_path, channels=["acc_y1"])
    assert [p.name for p in pngs] == ["r_orders.png"] and pngs[0].stat().st_size > 10_000


def test_order_tracking_from_the_pulse_times_alone(runup):
    """The angle rebuilt from the tachometer's pulse times (2 per revolution) tracks the
    run-up as well as the angle channel does: the mesh order stays sharp."""
    from gear_vib_node.measurement.tacho import angle_from_pulses

    chunks, pulses = runup
    t, x = _joined(chunks, "t"), _joined(chunks, "acc_y1")
    times = pulses[pulses[:, 1] == 0, 0]
    inside = (t > times[0]) & (t < times[-1])
    angle = angle_from_pulses(t[inside], times, 2, angle0=2 * math.pi * pulses[0, 2] / 2)
    orders, amp = ind.order_spectrum(x[inside], angle)
    band = (orders > 18) & (orders < 28)
    near = band & (np.abs(orders - Z1) <= 0.5)
    assert np.sum(amp[near] ** 2) > 0.9 * np.sum(amp[band] ** 2)


def test_a_sweep_runs_its_points_through_the_scenario(tmp_path):
    """Each point runs the scenario, and the rows' settings carry its text: a changed
    scenario is a changed sweep."""
    from gear_vib_node.batch.sweep import Axis, read_results, run_sweep
    from gear_vib_node.errors import UserError

    path = _write(tmp_path, "steps:\n  - at: 0.0\n    set: {surface.ra_um: 0.4}\n")
    params = _params(scenario__file=str(path), model__fractal=False).to_json()
    out = tmp_path / "r.csv"
    axes = [Axis.of("operating.speed_rpm", 900, 1000, 100)]
    assert run_sweep(params, axes, out, 10, 8, workers=0) == 2
    plain = tmp_path / "plain.csv"
    run_sweep(_params(model__fractal=False).to_json(), axes, plain, 10, 8, workers=0)
    rough = [float(r["dte_rms"]) for r in read_results(out)]
    smooth = [float(r["dte_rms"]) for r in read_results(plain)]
    assert rough != smooth  # the scenario's roughness was in force
    path.write_text("steps:\n  - at: 0.0\n    set: {surface.ra_um: 0.5}\n")
    with pytest.raises(UserError, match="scenario"):
        run_sweep(params, axes, out, 10, 8, workers=0)


def test_a_live_change_keeps_what_the_scenario_set(tmp_path):
    """The node's parameters do not hold the scenario's values: a live change of one key
    (a fault) applies that key alone, and the scenario's speed stays."""
    path = _write(tmp_path, "steps:\n  - at: 0.0\n    set: {operating.speed_rpm: 600}\n"
                            "  - at: 0.05\n    set: {surface.ra_um: 0.3}\n")
    given = _params(scenario__file=str(path))
    sim = Simulation(given)
    sim.run_for(0.1)
    sim.update(given.updated({"fault.pinion_eccentricity_um": 5.0}))
    c = sim.run_for(0.05)
    assert sim.params["operating.speed_rpm"] == 600.0 and sim.params["surface.ra_um"] == 0.3
    assert c.params["fault.pinion_eccentricity_um"] == 5.0
    assert np.allclose(c.channel("speed_pinion"), 600.0 * 2 * math.pi / 60)
