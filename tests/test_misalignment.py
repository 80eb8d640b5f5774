"""Misalignment (model/faults/misalignment.py): the coupling's 2x force in the equations of
motion, its line at twice per revolution in the pinion's vibration and, through the
helical mesh, in its axial acceleration; the start left the aligned pair's; the limits
that refuse what the model cannot hold."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.model.equations import evaluate, pinion_motion, workspace
from gear_vib_node.model.equilibrium import static_equilibrium
from gear_vib_node.model.feasibility import check
from gear_vib_node.model.packing import pack
from gear_vib_node.model.slots import N_AUX, N_STATE_BALL, P, state_size
from gear_vib_node.numerics.simulation import Simulation

COUPLING = {"fault.coupling_radial_stiffness_n_per_mm": 3000.0,
            "fault.coupling_bending_stiffness_nm_per_deg": 8.0,
            "fault.coupling_anisotropy": 0.3, "fault.coupling_distance_mm": 150.0}
FLUCTUATION = {"operating.speed_fluctuation_amplitudes": [0.2],
               "operating.speed_fluctuation_hz": 40.0}
# the traditional model, without friction, fractal backlash and gravity: the lines a
# vibration analyst reads, on a quiet pair; tolerances tight as in tests/test_unbalance.py
QUIET = {"model.kind": "traditional", "model.friction": False, "model.fractal": False,
         "model.gravity": False, "solver.rtol": 1e-9, "solver.atol": 1e-13}


def _accelerations(params: Params, t: float, y: np.ndarray) -> np.ndarray:
    m = pack(params)
    dydt, aux = np.zeros(y.size), np.zeros(N_AUX)
    evaluate(t, y, m, workspace(), dydt, aux)
    return dydt


@pytest.mark.parametrize("bearing_model", ["linear", "ball"])
def test_the_force_turns_at_twice_the_pinions_angle(bearing_model):
    """The force on the pinion's centre is A e^{i (2 theta1 - phi)}, A = eps (k_r Delta +
    k_b alpha / L), theta1 the pinion's angle with its speed fluctuation; the gear, the
    axial rows and the gear's rotation feel nothing of it."""
    base = Params.resolve(overrides={"model.friction": False, "model.fractal": False,
                                     "supports.bearing_model": bearing_model,
                                     **FLUCTUATION, **COUPLING})
    faulty = base.updated({"fault.misalignment_um": 100.0, "fault.misalignment_deg": 0.5,
                           "fault.misalignment_phase_deg": 30.0})
    m = pack(base)
    rng = np.random.default_rng(5)
    y = np.zeros(state_size(m.p))
    y[:7] = rng.normal(0.0, 1e-6, 7)
    if y.size == N_STATE_BALL:
        y[14:18] = rng.normal(0.0, 1e-6, 4)  # the journals
    t = 0.0173
    diff = _accelerations(faulty, t, y) - _accelerations(base, t, y)
    th1 = float(pinion_motion(t, m)[0])
    assert abs(th1 - m.p[P.OMEGA1] * t) > 0.01  # the fluctuation moves the angle
    amplitude = 0.3 * (3000e3 * 100e-6 + 8.0 * 0.5 / 0.150)  # N: 98 N
    a = 2.0 * th1 - math.radians(30.0)
    expect = amplitude / m.p[P.M1] * np.array([math.cos(a), math.sin(a)])
    assert np.allclose(diff[[7, 8]], expect, rtol=1e-9, atol=0.0)
    unchanged = [i for i in range(7, y.size) if i not in (7, 8)]
    assert np.all(diff[unchanged] == 0.0) and np.all(diff[:7] == 0.0)


def test_the_start_is_the_aligned_pairs():
    """The steady part of the coupling's force is left out: the static equilibrium, and
    the ball supports' start, are the aligned pair's, bit for bit."""
    for model in ("linear", "ball"):
        base = Params.resolve(overrides={"supports.bearing_model": model})
        faulty = base.updated({"fault.misalignment_um": 300.0, "fault.misalignment_deg": 1.0})
        assert np.array_equal(static_equilibrium(pack(base)),
                              static_equilibrium(pack(faulty)))


def test_a_coupling_without_misalignment_changes_nothing():
    """The coupling's keys and a phase without offset or angle are the aligned pair, bit
    for bit (no slot set, not even floating-point order changed)."""
    base = Params.resolve()
    placed = base.updated({**COUPLING, "fault.misalignment_phase_deg": 45.0})
    assert np.array_equal(pack(base).p, pack(placed).p)
    a, b = (Simulation(p).run_samples(1500) for p in (base, placed))
    assert np.array_equal(a.states, b.states) and np.array_equal(a.values, b.values)


def _lines(params: Params, revs: int = 6) -> dict[str, tuple[complex, complex]]:
    """The (1x, 2x) complex amplitudes of the pinion's accelerations (m/s^2) and its
    bearing's force (N, the linear support's k y + c y'), over whole revolutions after
    four settling ones (the coupling's force starts at t = 0 from the aligned pair's
    rest; the gear's lateral mode rings down from that start)."""
    sim = Simulation(params)
    rev = 60.0 / params["operating.speed_rpm"]
    sim.skip(4 * rev)
    chunk = sim.run_for(revs * rev)
    p = pack(params).p
    signals = {name: chunk.channel(name) for name in ("acc_x1", "acc_y1", "acc_z1")}
    signals["force_x1"] = p[P.KXY] * chunk.states[:, 0] + p[P.CXY1] * chunk.states[:, 7]
    signals["force_y1"] = p[P.KXY] * chunk.states[:, 1] + p[P.CXY1] * chunk.states[:, 8]
    out = {}
    for name, x in signals.items():
        spec = np.fft.rfft(x - x.mean()) * 2.0 / x.size
        out[name] = (complex(spec[revs]), complex(spec[2 * revs]))  # bin k: k / (revs rev)
    return out


def test_the_2x_line_rises_with_the_misalignment():
    """A vibration analyst's expectation of parallel misalignment: a line at 2x in the
    pinion's lateral vibration and its bearing's force, the misalignment's part of it
    (the aligned pair's subtracted as a phasor) doubling with the offset, the size the
    force says (well below the support's resonance the centre follows A / k_xy), and no
    1x of its own; the angle's part adds alike."""
    base = Params.resolve(overrides=QUIET)
    aligned, one, two = (_lines(base.updated({"fault.misalignment_um": v}))
                         for v in (0.0, 50.0, 100.0))
    p = pack(base).p
    amplitude = 0.5 * 2000e3 * 50e-6  # N: 50 N at the default coupling
    w2 = 2.0 * p[P.OMEGA1]
    for name in ("acc_x1", "acc_y1", "force_x1", "force_y1"):
        gain1, gain2 = (abs(run[name][1] - aligned[name][1]) for run in (one, two))
        assert gain2 / gain1 == pytest.approx(2.0, rel=1e-3), name
        assert gain1 > 1e3 * abs(aligned[name][1]), name
        for run in (one, two):  # the 1x line stays the aligned pair's
            assert abs(run[name][0] - aligned[name][0]) < 1e-4 * gain1, name
        size = amplitude * (w2 * w2 / p[P.KXY] if name.startswith("acc") else 1.0)
        assert gain1 == pytest.approx(size, rel=0.05), name
    # 0.5 deg through the default coupling's bending: eps k_b alpha / L = 12.5 N, a
    # quarter of the 50 um offset's force
    angled = _lines(base.updated({"fault.misalignment_deg": 0.5}))
    gain = abs(angled["force_x1"][1] - aligned["force_x1"][1])
    assert gain / abs(one["force_x1"][1] - aligned["force_x1"][1]) == pytest.approx(
        0.25, rel=1e-3)


def test_the_helical_mesh_carries_a_2x_line_into_the_axial_acceleration():
    """The radial 2x motion modulates the mesh force at 2x, and its axial part F sin beta
    puts a 2x line into acc_z1 that rises in proportion to the misalignment (small: the
    axial support is stiff); a spur pair's mesh has no axial part, and no such line."""
    base = Params.resolve(overrides=QUIET)
    aligned, one, two = (_lines(base.updated({"fault.misalignment_um": v}))["acc_z1"][1]
                         for v in (0.0, 500.0, 1000.0))
    assert abs(two - aligned) / abs(one - aligned) == pytest.approx(2.0, rel=0.03)
    assert abs(one - aligned) > 5 * abs(aligned)
    spur = Params.resolve(overrides={**QUIET, "gear.helix_angle_deg": 0.0,
                                     "fault.misalignment_um": 1000.0})
    assert abs(_lines(spur)["acc_z1"][1]) < 0.01 * abs(one - aligned)


@pytest.mark.parametrize("over", [{"fault.misalignment_um": 1000.0},
                                  {"fault.misalignment_deg": 2.0},
                                  {"fault.misalignment_um": 1000.0, "fault.misalignment_deg": 2.0,
                                   "supports.bearing_model": "ball"}])
def test_the_ends_of_the_ranges_run(over):
    """Each severity's largest value (its smallest is the aligned pair) simulates, with
    finite outputs."""
    params = Params.resolve(overrides=over)
    check(params)
    assert np.all(np.isfinite(Simulation(params).run_for(0.05).table()))


def test_out_of_range_and_what_the_mesh_cannot_hold_are_refused():
    for key, value in (("fault.misalignment_um", 1001.0), ("fault.misalignment_deg", 2.5),
                       ("fault.coupling_anisotropy", 1.5), ("fault.coupling_distance_mm", 0.0)):
        with pytest.raises(ParamError) as err:
            Params.resolve(overrides={key: value})
        assert str(err.value).startswith(f"{key}: ") and "\n" not in str(err.value)
    light = {"operating.pinion_torque": 1.0}  # a mesh force of 37 N: 45 N with the weight
    with pytest.raises(ParamError) as err:
        check(Params.resolve(overrides={**light, "fault.misalignment_um": 100.0}))
    text = str(err.value)
    assert text.startswith("fault.misalignment_um: 100 um pulls with 100 N") and "\n" not in text
    allowed = float(text.split("allowed below ")[1].split(" um")[0])
    assert 40.0 < allowed < 50.0
    check(Params.resolve(overrides={**light, "fault.misalignment_um": 0.99 * allowed}))
    with pytest.raises(ParamError, match=r"^fault.misalignment_deg: 2 deg pulls with 50 N"):
        check(Params.resolve(overrides={**light, "fault.misalignment_deg": 2.0}))


def test_the_label_and_the_condition_carry_it():
    from gear_vib_node.contract.channels import CONDITION_KEYS
    from gear_vib_node.model import faults

    params = Params.resolve(overrides={"fault.misalignment_deg": 0.3})
    assert faults.label(params) == "misalignment"
    assert CONDITION_KEYS["misalignment_um"] == "fault.misalignment_um"
    assert CONDITION_KEYS["misalignment_deg"] == "fault.misalignment_deg"
    assert faults.faulty_gears(params) == []  # not a tooth fault


def test_the_same_however_the_run_is_cut():
    """The force depends on the time only: a 0.06 s run in one chunk and in three give
    the same samples, to the bit."""
    params = Params.resolve(overrides={"fault.misalignment_um": 200.0,
                                       "fault.misalignment_deg": 0.5,
                                       "fault.misalignment_phase_deg": -40.0, **FLUCTUATION})
    whole = Simulation(params).run_for(0.06)
    sim = Simulation(params)
    n = len(whole)
    cut = [sim.run_samples(k).values for k in (7, n // 2, n - 7 - n // 2)]
    assert np.array_equal(whole.values, np.concatenate(cut))
