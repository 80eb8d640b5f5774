"""Unbalance (model/faults/unbalance.py): the rotating force's size, direction and sense
in the equations of motion, its line at once per revolution in the bearings' vibration,
and the limit that refuses a force the mesh cannot hold."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.model.equations import evaluate, workspace
from gear_vib_node.model.feasibility import check
from gear_vib_node.model.packing import pack
from gear_vib_node.model.slots import N_AUX, N_STATE, P
from gear_vib_node.numerics.simulation import Simulation

U_G_MM = 200.0


def _accelerations(params: Params, t: float, y: np.ndarray) -> np.ndarray:
    m = pack(params)
    dydt, aux = np.zeros(N_STATE), np.zeros(N_AUX)
    evaluate(t, y, m, workspace(), dydt, aux)
    return dydt


@pytest.mark.parametrize("gear", ["pinion", "gear"])
def test_the_force_is_u_omega_squared_along_the_mass(gear):
    """At constant speed the force on the body's centre is U w^2, pointing at the mass:
    the pinion's turns counter-clockwise from its tooth 0 at the phase, the gear's
    clockwise; the other body feels nothing of it."""
    base = Params.resolve(overrides={"model.friction": False, "model.fractal": False})
    faulty = base.updated({f"fault.{gear}_unbalance_g_mm": U_G_MM,
                           f"fault.{gear}_unbalance_phase_deg": 30.0})
    p = pack(base).p
    rng = np.random.default_rng(3)
    y = np.zeros(N_STATE)
    y[:7] = rng.normal(0.0, 1e-6, 7)
    t = 0.0123
    diff = _accelerations(faulty, t, y) - _accelerations(base, t, y)
    w1 = p[P.OMEGA1]
    th1 = w1 * t  # no fluctuation: theta1 = w1 t (from theta1(0) = 0)
    if gear == "pinion":
        w, angle, mass, rows, other = w1, th1 + math.radians(30.0), p[P.M1], (7, 8), (10, 11)
    else:
        th2 = th1 * p[P.RATIO] + y[6] / p[P.R2B]
        w = w1 * p[P.RATIO]  # the gear's vibration speed is zero in this state
        angle, mass, rows, other = math.radians(30.0) - th2, p[P.M2], (10, 11), (7, 8)
    force = U_G_MM * 1e-6 * w * w
    expect = force / mass * np.array([math.cos(angle), math.sin(angle)])
    assert np.allclose(diff[list(rows)], expect, rtol=1e-9, atol=0.0)
    assert np.all(diff[list(other)] == 0.0) and diff[13] == 0.0


def _line_at_1x(params: Params, channel: str, revs: int = 6) -> complex:
    """Complex amplitude (m/s^2) of ``channel`` at once per pinion revolution, over
    whole revolutions after two settling ones."""
    sim = Simulation(params)
    rev = 60.0 / params["operating.speed_rpm"]
    sim.skip(2 * rev)
    x = sim.run_for(revs * rev).channel(channel)
    spec = np.fft.rfft(x - x.mean()) * 2.0 / x.size
    return complex(spec[revs])  # bin k is k / (revs rev): bin revs is 1x


def test_the_1x_line_rises_with_the_unbalance():
    """A vibration analyst's first check: the pinion bearing's line at 1x grows in
    proportion to the unbalance (the supports are linear: the unbalance's part of the
    line, healthy pair's subtracted as a phasor, doubles with it), and it dominates the
    healthy pair's 1x content, as the rotating force's size says it should (the pinion's
    centre follows U w^2 / (k - m w^2) well below the support's resonance)."""
    # tight tolerances: at the defaults the solver's noise in the accelerations (1e-2 of
    # their RMS, bench_accuracy) is near this line
    base = Params.resolve(overrides={"model.kind": "traditional", "model.friction": False,
                                     "model.fractal": False, "model.gravity": False,
                                     "solver.rtol": 1e-9, "solver.atol": 1e-13})
    u = 1000.0  # g mm: 11 N at 1000 rpm
    healthy, one, two = (_line_at_1x(base.updated({"fault.pinion_unbalance_g_mm": v}),
                                     "acc_x1") for v in (0.0, u, 2 * u))
    assert abs(two - healthy) / abs(one - healthy) == pytest.approx(2.0, rel=1e-3)
    assert abs(one - healthy) > 5 * abs(healthy)
    p = pack(base).p
    w = p[P.OMEGA1]
    static = u * 1e-6 * w * w / p[P.KXY]  # m: the centre's excursion, quasi-static
    assert abs(one - healthy) == pytest.approx(static * w * w, rel=0.5)


def test_the_1x_line_grows_with_speed_as_a_rotating_force_does():
    """U w^2: at 1.5 times the speed the force is 2.25 times larger, and the pinion's
    acceleration at 1x, w^2 times its excursion U w^2 / (k - m w^2), 1.5^4 times larger
    but for the approach to the support's resonance (a few per mille here)."""
    base = Params.resolve(overrides={"model.kind": "traditional", "model.friction": False,
                                     "model.fractal": False, "model.gravity": False,
                                     "solver.rtol": 1e-9, "solver.atol": 1e-13})
    lines = {}
    for rpm in (1000.0, 1500.0):
        at = base.updated({"operating.speed_rpm": rpm})
        healthy, faulty = (_line_at_1x(at.updated({"fault.pinion_unbalance_g_mm": v}),
                                       "acc_x1") for v in (0.0, 1000.0))
        lines[rpm] = abs(faulty - healthy)
    p = pack(base).p
    w_n2 = p[P.KXY] / p[P.M1]
    w1, w2 = (rpm * math.pi / 30.0 for rpm in (1000.0, 1500.0))
    expect = (w2 / w1) ** 4 * (w_n2 - w1 * w1) / (w_n2 - w2 * w2)
    assert lines[1500.0] / lines[1000.0] == pytest.approx(expect, rel=0.05), (lines, expect)


def test_a_force_the_mesh_cannot_hold_is_refused():
    params = Params.resolve(overrides={"operating.pinion_torque": 1.0,
                                       "operating.speed_rpm": 6000.0})
    with pytest.raises(ParamError, match=r"fault.pinion_unbalance_g_mm: .*allowed below"):
        check(params.updated({"fault.pinion_unbalance_g_mm": 1e4}))
    check(params.updated({"fault.pinion_unbalance_g_mm": 10.0}))


def test_the_label_and_the_condition_carry_it():
    from gear_vib_node.contract.channels import CONDITION_KEYS
    from gear_vib_node.model import faults

    params = Params.resolve(overrides={"fault.gear_unbalance_g_mm": 50.0})
    assert faults.label(params) == "unbalance"
    assert CONDITION_KEYS["gear_unbalance_g_mm"] == "fault.gear_unbalance_g_mm"


def test_a_speed_up_pulls_back_against_the_turning():
    """While the pinion speeds up, the mass lags: the force gains -U alpha e_perp
    (e_perp = (-sin a, cos a)), the Jeffcott rotor's U (w^2 cos a + alpha sin a, w^2 sin a
    - alpha cos a) of the run-up through a critical speed (as in Ishida & Yamamoto, Linear
    and Nonlinear Rotordynamics)."""
    from gear_vib_node.model.equations import pinion_motion

    over = {"model.friction": False, "model.fractal": False,
            "operating.speed_fluctuation_amplitudes": [0.2],
            "operating.speed_fluctuation_hz": 40.0}
    base = Params.resolve(overrides=over)
    faulty = base.updated({"fault.pinion_unbalance_g_mm": U_G_MM})
    y = np.zeros(N_STATE)
    t = 0.0031  # within the first fluctuation period: the pinion accelerates hard
    th1, w, alpha = pinion_motion(t, pack(base))
    assert abs(alpha) > 0.1 * w * w  # the alpha term is a good part of the force
    diff = _accelerations(faulty, t, y) - _accelerations(base, t, y)
    u, mass = U_G_MM * 1e-6, pack(base).p[P.M1]
    expect = u / mass * np.array([w * w * math.cos(th1) + alpha * math.sin(th1),
                                  w * w * math.sin(th1) - alpha * math.cos(th1)])
    assert np.allclose(diff[[7, 8]], expect, rtol=1e-9, atol=0.0)


def test_the_same_however_the_run_is_cut():
    """The force depends on the time and the state only: chunks of any size give the
    same samples, to the bit."""
    params = Params.resolve(overrides={"fault.pinion_unbalance_g_mm": U_G_MM,
                                       "fault.gear_unbalance_g_mm": 2 * U_G_MM,
                                       "fault.gear_unbalance_phase_deg": 75.0})
    whole = Simulation(params).run_samples(3000).values
    sim = Simulation(params)
    cut = np.concatenate([sim.run_samples(n).values for n in (7, 1500, 493, 1000)])
    assert np.array_equal(whole, cut)
