"""The potential-energy mesh stiffness: ROSS's golden spur case, each energy term against
an independent evaluation, helical slicing, tooth identity, and the PE model in a run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run
from scipy import integrate

from gear_vib_node.cli import main
from gear_vib_node.config.params import Params
from gear_vib_node.model import tooth as T  # noqa: N812 - the module, short
from gear_vib_node.model.pe_tables import mesh_stiffness_curve

PE = {"mesh.stiffness_model": "potential_energy"}
# ROSS's gear element test (petrobras/ross, ross/tests/test_gear_element.py, 2.3.0)
GOLDEN = {"gear.teeth_pinion": 62, "gear.teeth_gear": 62, "gear.module_mm": 2.0,
          "gear.helix_angle_deg": 0.0, "gear.face_width_mm": 20.0,
          "gear.pinion_bore_mm": 35.0, "gear.gear_bore_mm": 35.0,
          "gear.addendum_factor": 1.0, "gear.dedendum_factor": 1.25}
E, NU = 206e9, 0.3


def _golden_tooth() -> T.ToothGeometry:
    m = 2e-3
    return T.ToothGeometry(62, m, math.radians(20.0), m, 1.25 * m, 0.38 * m, 17.5e-3)


def test_golden_spur_case(capsys):
    """ROSS's numbers: contact ratio to 0.1 %, Hertz to 1 %, the curve's min, max and mean
    to 5 % (docs/MODEL.md explains the 4-5 % by which ours is stiffer)."""
    rc = main(["stiffness", "--json", *(a for k, v in {**GOLDEN, **PE}.items()
                                        for a in ("--set", f"{k}={v}"))])
    assert rc == 0
    f = json.loads(capsys.readouterr().out)
    assert f["contact_ratio"] == pytest.approx(1.7897798668, rel=1e-3)
    assert f["k_hertz"] == pytest.approx(3.5558686e9, rel=1e-2)
    assert f["k_min"] == pytest.approx(2.2932e8, rel=0.05)
    assert f["k_max"] == pytest.approx(4.1957e8, rel=0.05)
    assert f["k_mean"] == pytest.approx(3.7351e8, rel=0.05)
    assert (f["pairs_min"], f["pairs_max"]) == (1, 2)


def test_beam_terms_equal_the_closed_form_of_a_uniform_cantilever():
    """A tooth of constant half thickness H and length L: the bending, shear and axial
    integrals have closed forms."""
    H, L, a1 = 1.5e-3, 4e-3, 0.3
    y = np.linspace(0.0, L, 2001)
    bend, shear, axial = T.beam_compliance(y, np.full(y.size, H), 0.0, L, H, a1, E, NU)
    c, s = math.cos(a1), math.sin(a1)
    inertia, area, g = (2 * H) ** 3 / 12, 2 * H, E / (2 * (1 + NU))
    exact_bend = (c * c * L**3 / 3 - c * s * H * L**2 + s * s * H * H * L) / (E * inertia)
    assert bend[0] == pytest.approx(exact_bend, rel=1e-6)
    assert shear[0] == pytest.approx(1.2 * c * c * L / (g * area), rel=1e-12)
    assert axial[0] == pytest.approx(s * s * L / (E * area), rel=1e-12)


def _independent_half_thickness(geo: T.ToothGeometry):
    """h(y) of the same tooth, derived afresh: the involute from the textbook half-angle
    formula, the fillet as the trochoid of the rack tip's centre offset by its radius,
    parametrised by the normal's angle gamma (the form of Litvin's Gear Geometry)."""
    r, alpha, m, rho = geo.r, geo.alpha, geo.m, geo.rho
    a1 = geo.hf - rho  # the round's centre below the pitch line
    b1 = math.pi * m / 4 + geo.ha * math.tan(alpha) + rho * math.cos(alpha)

    def fillet(gamma):
        phi = (a1 / math.tan(gamma) + b1) / r
        lever = a1 / math.sin(gamma) + rho
        return (r * math.cos(phi) - lever * math.sin(gamma - phi),
                r * math.sin(phi) - lever * math.cos(gamma - phi))

    def involute(radius):
        psi = math.pi / (2 * geo.z) + T.involute(alpha) - T.involute(math.acos(geo.rb / radius))
        return radius * math.cos(psi), radius * math.sin(psi)

    return fillet, involute


def _quad_energies(geo, y_c: float, h_c: float, a1: float) -> np.ndarray:
    """Bending, shear and axial compliance by scipy quad over the fresh profile."""
    fillet, involute = _independent_half_thickness(geo)
    g_mod = E / (2 * (1 + NU))
    c, s = math.cos(a1), math.sin(a1)

    def terms(y, h):
        return np.array([((y_c - y) * c - h_c * s) ** 2 / (E * (2 * h) ** 3 / 12),
                         1.2 * c * c / (g_mod * 2 * h), s * s / (E * 2 * h)])

    def over_fillet(gamma, k):
        eps = 1e-6
        y, h = fillet(gamma)
        dy = (fillet(gamma + eps)[0] - fillet(gamma - eps)[0]) / (2 * eps)
        return -terms(y, h)[k] * dy  # y rises as gamma falls from pi/2 to alpha

    def over_involute(radius, k):
        eps = 1e-9
        y, h = involute(radius)
        dy = (involute(radius + eps)[0] - involute(radius - eps)[0]) / (2 * eps)
        return terms(y, h)[k] * dy

    r_c = math.hypot(y_c, h_c)
    return np.array([
        integrate.quad(over_fillet, geo.alpha, math.pi / 2, args=(k,), epsabs=0,
                       epsrel=1e-6, limit=200)[0]
        + integrate.quad(over_involute, geo.form_radius, r_c, args=(k,), epsabs=0,
                         epsrel=1e-9)[0] for k in range(3)])


def test_tooth_energies_against_scipy_quad():
    """Bending, shear and axial compliance of the golden tooth at three contact points,
    against scipy quad over the independently derived profile (the fillet by its own
    parameter, the involute by radius)."""
    geo = _golden_tooth()
    roll = np.array([17e-3, 21e-3, 26e-3])  # within the active path (15.9 .. 26.5 mm)
    ours = T.compliance(geo, roll, E, NU)
    _, y_cs, h_cs, a1s = T.contact_point(geo, roll)
    for i in range(roll.size):
        bend, shear, axial = _quad_energies(geo, y_cs[i], h_cs[i], a1s[i])
        assert ours.bending[i] == pytest.approx(bend, rel=2e-3)
        assert ours.shear[i] == pytest.approx(shear, rel=2e-3)
        assert ours.axial[i] == pytest.approx(axial, rel=2e-3)


def test_fillet_joins_the_root_circle_and_the_involute():
    geo = _golden_tooth()
    radius, theta = geo.fillet(200)
    assert radius[-1] == pytest.approx(geo.rf, rel=1e-12)  # it starts on the root circle
    assert radius[0] == pytest.approx(geo.form_radius)
    assert theta[0] == pytest.approx(float(geo.half_angle(geo.form_radius)), rel=1e-9)
    assert np.all(np.diff(radius) < 0)  # one smooth arc, root to form circle


def test_foundation_and_hertz_against_their_formulas():
    """Sainsot's foundation term and Hertz, evaluated here from the papers' formulas."""
    geo = _golden_tooth()
    roll = np.array([18e-3, 24e-3])
    ours = T.compliance(geo, roll, E, NU).foundation
    # Sainsot et al. (2004), Table 1, written out again
    coef = {"L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
            "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
            "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
            "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904)}
    th, hf = geo.root_half_angle, geo.rf / 17.5e-3
    x = {k: a / th**2 + b * hf**2 + c * hf / th + d / th + e * hf + f
         for k, (a, b, c, d, e, f) in coef.items()}
    assert 6.82 <= x["L"] <= 6.94 and 1.08 <= x["M"] <= 3.29  # Sainsot's fitted ranges
    for i, r in enumerate(roll):
        r_c = math.hypot(geo.rb, r)
        a1 = math.acos(geo.rb / r_c) - float(geo.half_angle(r_c))
        u = (geo.rb / math.cos(a1) - geo.rf) / (2 * geo.rf * th)
        expect = math.cos(a1) ** 2 / E * (x["L"] * u * u + x["M"] * u
                                          + x["P"] * (1 + x["Q"] * math.tan(a1) ** 2))
        assert ours[i] == pytest.approx(expect, rel=1e-9)
    assert T.hertz_stiffness(0.02, (E, E), (NU, NU)) == pytest.approx(
        math.pi * E * 0.02 / (4 * (1 - NU**2)), rel=1e-12)
    # two materials: the compliances add
    steel_alu = T.hertz_stiffness(1.0, (E, 70e9), (NU, 0.33))
    assert 1 / steel_alu == pytest.approx(2 * ((1 - NU**2) / E + (1 - 0.33**2) / 70e9)
                                          / math.pi, rel=1e-12)


def test_helical_pe_stiffness_against_iso_and_ripple_with_overlap():
    """Table 2: the PE mean is the same order as ISO 6336-1's c_gamma_alpha L; the ripple
    is smallest where the overlap ratio eps_beta is near an integer."""
    from gear_vib_node.analysis.stiffness import stiffness_report

    rep = stiffness_report(Params.resolve(overrides=PE), 200)
    ratio = rep.figures["pe_over_iso"]
    assert 0.8 < ratio < 1.3, ratio
    ripples = {}
    for eps_beta in (0.5, 0.75, 1.0):
        # eps_beta = L sin(beta) / (pi m_n): the face width that gives it
        width = eps_beta * math.pi * 2.5 / math.sin(math.radians(8.0))
        r = stiffness_report(Params.resolve(overrides={**PE, "gear.face_width_mm": width}),
                             200)
        assert r.figures["overlap_ratio"] == pytest.approx(eps_beta, rel=1e-6)
        ripples[eps_beta] = r.figures["ripple"]
    assert ripples[1.0] < 0.3 * ripples[0.75] < 0.3 * ripples[0.5], ripples


def test_tooth_identity_over_the_hunting_period():
    """Every tooth meets the mesh in order, as often as the revolutions say, and the
    pairs of teeth repeat after the hunting period z1 z2 / gcd mesh cycles, not before."""
    over = {**PE, "gear.teeth_pinion": 9, "gear.teeth_gear": 12, "operating.speed_rpm": 1000.0,
            "model.fractal": False, "model.friction": False}
    sim, _ = run(over, duration=0.0)
    z1, z2 = 9, 12
    hunting = z1 * z2 // math.gcd(z1, z2)  # 36 mesh cycles
    tm = sim.mesh_period
    # one sample per mesh cycle, a tenth of a cycle after each tooth enters
    t = (np.arange(3 * hunting) + 0.1) * tm
    _, values = sim.sample(t)
    from gear_vib_node.model.outputs import OUTPUTS

    pin = values[:, OUTPUTS.index("tooth_pinion")].astype(int)
    gear = values[:, OUTPUTS.index("tooth_gear")].astype(int)
    cycles = np.arange(t.size)
    # the leading pair entered first: with eps < 2 it is the one before the newest
    lead = cycles - (cycles - pin) % z1
    assert np.all((lead - pin) % z1 == 0)
    assert np.array_equal(np.diff(pin) % z1, np.ones(t.size - 1, int))  # in order
    assert np.array_equal(np.diff(gear) % z2, np.ones(t.size - 1, int))
    counts = np.bincount(pin, minlength=z1)
    assert np.all(counts == 3 * hunting // z1)  # each pinion tooth once per revolution
    assert np.all(np.bincount(gear, minlength=z2) == 3 * hunting // z2)
    pairs = list(zip(pin, gear, strict=True))
    assert pairs[:hunting] == pairs[hunting:2 * hunting]
    assert all(pairs[:k] != pairs[k:2 * k] for k in range(1, hunting) if hunting % k == 0)
    # tooth 0 of each leads the pair that entered at t = 0 (phase 0)
    first = mesh_stiffness_curve(Params.resolve(overrides=over), 10)["pinion_tooth"]
    assert first[0] in (0, z1 - 1)  # tooth 0, or the pair before it still in contact


def test_pe_run_is_chunk_invariant_and_balances_the_torque():
    over = {**PE, "output.chunk_s": 0.01}
    _, whole = run(over, duration=0.2)
    from gear_vib_node.numerics.simulation import Simulation

    sim = Simulation(Params.resolve(overrides=over))
    parts = [sim.run_for(0.01) for _ in range(20)]
    assert np.array_equal(np.concatenate([p.values for p in parts]), whole.values)
    # quasi-static: the mean mesh force carries the load torque
    slow = {**PE, "model.friction": False, "model.fractal": False,
            "operating.speed_rpm": 30.0}
    params = Params.resolve(overrides=slow)
    from gear_vib_node.model.geometry import geometry_of

    geo = geometry_of(params)
    _, c = run(slow, duration=4 * 60 / (30 * 23), transient=0.3)
    f_expected = params["operating.pinion_torque"] * geo.z2 / geo.z1 / (geo.r2b *
                                                                       math.cos(geo.beta))
    assert c.channel("mesh_force").mean() == pytest.approx(f_expected, rel=2e-3)
    deflection = c.channel("dte_loa") - c.channel("backlash")
    assert deflection.mean() == pytest.approx(np.mean(c.channel("mesh_force")
                                                      / c.channel("mesh_stiffness")), rel=2e-3)
