"""Physics of the model: gradients, static balance, linear modes, stiffness, fractal,
friction, and the present vs traditional comparison."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import run
from scipy.signal import find_peaks

from gear_vib_node.config.params import Params
from gear_vib_node.model.backlash import fractal_waves
from gear_vib_node.model.equations import mesh_projection, workspace
from gear_vib_node.model.friction import BK_LOAD_CONSTANT, line_friction
from gear_vib_node.model.geometry import centre_geometry, geometry_of
from gear_vib_node.model.pe_lines import SIG, W_HI, W_LO

QUIET = {"model.friction": False, "model.fractal": False}


def _projection(s, q, geo, present=True):
    """delta_L, delta_O and their analytic gradients (7-vectors) at coordinates q."""
    dx, dy, dz, u2 = q[0] - q[3], q[1] - q[4], q[2] - q[5], q[6]
    cx0, cy0 = geo.d0 * math.cos(geo.beta0), geo.d0 * math.sin(geo.beta0)
    d, ca, sa, cb, sb = centre_geometry(dx, dy, cx0, cy0, geo.r1b + geo.r2b)
    cosb, sinb = math.cos(geo.beta), math.sin(geo.beta)
    dL, dO, gLx, gLy, gOx, gOy, _, _ = mesh_projection(
        s, dx, dy, dz, u2, d, ca, sa, cb, sb, cosb, sinb, present)
    gL = np.array([gLx, gLy, -sinb, -gLx, -gLy, sinb, -cosb])
    gO = np.array([gOx, gOy, sinb, -gOx, -gOy, -sinb, 0.0])
    return dL, dO, gL, gO


@pytest.mark.parametrize("flank", [1.0, -1.0])
@pytest.mark.parametrize("beta0_deg", [0.0, 35.0])
def test_gradients_match_finite_differences(flank, beta0_deg):
    geo = geometry_of(Params.resolve(overrides={"gear.centre_line_angle_deg": beta0_deg}))
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.normal(scale=3e-4, size=7)
        _, _, gL, gO = _projection(flank, q, geo)
        h = 1e-8
        for i in range(7):
            e = np.zeros(7)
            e[i] = h
            lp, op, _, _ = _projection(flank, q + e, geo)
            lm, om, _, _ = _projection(flank, q - e, geo)
            assert (lp - lm) / (2 * h) == pytest.approx(gL[i], rel=1e-6, abs=1e-9)
            assert (op - om) / (2 * h) == pytest.approx(gO[i], rel=1e-6, abs=1e-9)


def test_radial_mesh_force_pushes_centres_apart():
    """On both flanks the tooth force on the pinion points away from the gear centre."""
    geo = geometry_of(Params.resolve())
    for flank, force in [(1.0, 1000.0), (-1.0, -1000.0)]:
        _, _, gL, _ = _projection(flank, np.zeros(7), geo)
        force_on_pinion_x = -force * gL[0]  # Q = -F grad(delta_L); x runs gear -> pinion
        assert force_on_pinion_x > 0.0


def test_rate_channel_is_derivative_of_dte():
    """The rate comes from grad(delta_L) . q' ; it must be the time derivative of delta_L.
    Sampled finely and solved tightly, so that the central difference itself is accurate."""
    _, c = run({"output.sample_rate_hz": 4e5, "solver.rtol": 1e-10, "solver.atol": 1e-14},
               duration=0.01, transient=0.02)
    dte, rate, t = c.channel("dte_loa"), c.channel("dte_loa_rate"), c.t
    fd = np.gradient(dte, t)
    inner = slice(5, -5)
    err = np.sqrt(np.mean((fd[inner] - rate[inner]) ** 2)) / np.std(rate)
    assert err < 1e-3


def test_static_balance_at_low_speed():
    params = Params.resolve(overrides={**QUIET, "operating.speed_rpm": 30.0})
    geo = geometry_of(params)
    sim, c = run({**QUIET, "operating.speed_rpm": 30.0}, duration=4 * 60 / (30 * 23) * 1,
                 transient=0.3)
    t2 = params["operating.pinion_torque"] * geo.z2 / geo.z1
    f_expected = t2 / (geo.r2b * math.cos(geo.beta))
    fm, k = c.channel("mesh_force"), c.channel("mesh_stiffness")
    assert fm.mean() == pytest.approx(f_expected, rel=2e-3)
    # quasi-static: DTE = backlash + F/k sample by sample, hence also in the mean
    deflection = c.channel("dte_loa") - c.channel("backlash")
    assert deflection.mean() == pytest.approx(np.mean(fm / k), rel=2e-3)
    # the centres separate under load, so the working pressure angle and backlash grow
    d = c.channel("centre_distance")
    assert d.min() > geo.d0
    assert 0.1e-3 < d.mean() - geo.d0 < 0.4e-3  # roughly 0.2 mm for Table 2 (docs/MODEL.md)
    assert c.channel("pressure_angle").min() > geo.alpha_t
    b0 = 0.5 * params["gear.backlash_um"] * 1e-6
    assert c.channel("backlash").min() > b0


def test_linear_free_response_matches_eigenfrequencies():
    """Contact kept, constant stiffness, no friction or damping: the free response's
    spectral peaks sit at the eigenfrequencies of the linearised M, K."""
    fs = 20000.0
    over = {**QUIET, "model.kind": "traditional", "mesh.stiffness_model": "mean",
            "supports.damping_ratio": 0.0, "mesh.damping_ratio": 0.0,
            "output.sample_rate_hz": fs}
    params = Params.resolve(overrides=over)
    sim, _ = run(over, duration=0.0)
    geo = geometry_of(params)
    psi, cb, sb = geo.alpha_t, math.cos(geo.beta), math.sin(geo.beta)
    # the line-of-action projection of a traditional (fixed-geometry) mesh, written afresh
    g = np.array([-math.sin(psi) * cb, -math.cos(psi) * cb, -sb,
                  math.sin(psi) * cb, math.cos(psi) * cb, sb, -cb])
    km = _iso_mean_stiffness(params)
    m1, m2 = params["mass.pinion_kg"], params["mass.gear_kg"]
    mass = np.diag([m1] * 3 + [m2] * 3 + [params["mass.gear_inertia_kgmm2"] * 1e-6 / geo.r2b**2])
    kb, kj = params["supports.bearing_stiffness"], params["supports.shaft_stiffness_xy"]
    kxy, kz = kb * kj / (kb + kj), params["supports.axial_stiffness"]
    stiff = np.diag([kxy, kxy, kz, kxy, kxy, kz, 0.0]) + km * np.outer(g, g)
    freqs = np.sort(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(mass, stiff))))) / (
        2 * math.pi)

    rng = np.random.default_rng(3)
    y0 = sim.state.y.copy()
    y0[7:] += rng.normal(scale=1e-4, size=7)
    sim = sim.fork(y=y0, t=0.0)
    c = sim.run_for(2.0)
    assert np.min(c.channel("dte_loa") - c.channel("backlash")) > 0  # contact maintained
    x = (c.states[:, :7] - c.states[:, :7].mean(axis=0)) @ rng.normal(size=7)
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), 8 * x.size))
    f = np.fft.rfftfreq(8 * x.size, 1 / fs)
    peaks, _ = find_peaks(spec, height=spec.max() * 1e-4)
    for fi in freqs:
        near = peaks[np.abs(f[peaks] - fi) < 0.01 * fi]
        assert near.size, f"no spectral peak near the mode at {fi:.1f} Hz"
        best = near[np.argmax(spec[near])]
        assert f[best] == pytest.approx(fi, rel=2e-3)


def _iso_mean_stiffness(params: Params) -> float:
    """ISO 6336-1 Method B c_gamma_alpha * b, computed here from the standard's text."""
    z1, z2 = params["gear.teeth_pinion"], params["gear.teeth_gear"]
    beta = math.radians(params["gear.helix_angle_deg"])
    an = math.radians(params["gear.pressure_angle_deg"])
    mn, b = params["gear.module_mm"], params["gear.face_width_mm"]
    at = math.atan(math.tan(an) / math.cos(beta))
    bb = math.atan(math.tan(beta) * math.cos(at))
    zn1, zn2 = z1 / (math.cos(bb) ** 2 * math.cos(beta)), z2 / (math.cos(bb) ** 2 * math.cos(beta))
    q = 0.04723 + 0.15551 / zn1 + 0.25791 / zn2
    c_prime = (1 / q) * 0.8 * 1.0 * 0.975 * math.cos(beta)
    # transverse contact ratio from the tip and base circles (mm)
    r1, r2 = mn * z1 / (2 * math.cos(beta)), mn * z2 / (2 * math.cos(beta))
    r1b, r2b = r1 * math.cos(at), r2 * math.cos(at)
    ga = (math.sqrt((r1 + mn) ** 2 - r1b**2) + math.sqrt((r2 + mn) ** 2 - r2b**2)
          - (r1 + r2) * math.sin(at))
    eps_a = ga / (math.pi * mn * math.cos(at) / math.cos(beta))
    c_ga = c_prime * (0.75 * eps_a + 0.25) * (0.9 if eps_a < 1.2 else 1.0)
    return c_ga * b * 1e6  # N/(mm um) * mm -> N/um -> N/m


@pytest.mark.parametrize("preset", ["mo2025_table2", "feng_table1"])
def test_mean_mesh_stiffness_is_iso6336(preset):
    params = Params.resolve(preset, overrides={**QUIET, "model.kind": "traditional"})
    geo = geometry_of(params)
    speed = params["operating.speed_rpm"]
    mesh_period = 60.0 / (speed * geo.z1)
    fs = params["output.sample_rate_hz"]
    n = int(round(10 * mesh_period * fs))
    _, c = run({**QUIET, "model.kind": "traditional"}, duration=n / fs, preset=preset)
    # whole mesh cycles only: trim to the last sample of the tenth cycle
    k = c.channel("mesh_stiffness")[: int(10 * mesh_period * fs)]
    assert k.mean() == pytest.approx(_iso_mean_stiffness(params), rel=5e-3)
    if preset == "mo2025_table2":
        pairs = c.channel("contact_pairs")
        assert pairs.min() >= 2 and pairs.max() <= 3
        assert set(np.unique(pairs)) == {2.0, 3.0}


def test_fractal_mean_deviation_is_ra():
    ra = 0.4
    geo = geometry_of(Params.resolve())
    speed = 1000.0
    fs = 51200.0
    cycles = 20
    duration = cycles * 60.0 / (speed * geo.z1)
    _, c = run({"surface.ra_um": ra}, duration=duration)
    bf = c.channel("fractal_backlash")[: int(cycles * 60.0 / (speed * geo.z1) * fs)]
    assert np.mean(np.abs(bf)) == pytest.approx(ra * 1e-6, rel=0.01)


@pytest.mark.parametrize("over", [{"surface.ra_um": 0.0}, {"model.fractal": False}])
def test_fractal_off_is_zero(over):
    _, c = run(over, duration=0.01)
    assert np.all(c.channel("fractal_backlash") == 0.0)


def test_fractal_waves_are_normalised_and_bounded():
    counts, amps = fractal_waves(1.1, 1.5, 2.0, 0, 6)
    assert counts.max() == 23 and np.all(np.diff(counts) > 0)
    phi = (np.arange(200000) + 0.5) / 200000
    s = np.sin(2 * np.pi * np.outer(phi, counts)) @ amps
    assert np.mean(np.abs(s)) == pytest.approx(1.0, rel=1e-4)
    # a larger fractal dimension shifts weight to the fine waves
    _, amps19 = fractal_waves(1.9, 1.5, 2.0, 0, 6)
    assert amps19[-1] / amps19[0] > amps[-1] / amps[0]


@pytest.mark.parametrize("waves", [(1.1, 1.5, 2.0, 0, 6), (1.9, 1.3, 1.0, 2, 20)])
def test_fractal_table_reads_the_exact_sum(waves):
    """The table the right-hand side reads gives the W-M sum and its phase derivative to
    1e-9 of their peaks, at any phase (cycle ends and far from zero included)."""
    from gear_vib_node.model.backlash import fractal_lookup, fractal_table

    counts, amps = fractal_waves(*waves)
    table = fractal_table(counts, amps)
    rng = np.random.default_rng(3)
    phases = np.concatenate([rng.uniform(-5.0, 5.0, 3000), rng.uniform(1e6, 1e6 + 1, 1000),
                             [0.0, 1.0, 7.0, np.nextafter(3.0, 0.0), -np.nextafter(0.0, 1)]])
    w = 2.0 * np.pi * counts
    frac = phases - np.floor(phases)  # exact in floating point: the sum is periodic
    exact = np.sin(np.outer(frac, w)) @ amps
    exact_d = np.cos(np.outer(frac, w)) @ (amps * w)
    got = np.array([fractal_lookup(x, table) for x in phases])
    assert np.max(np.abs(got[:, 0] - exact)) < 1e-9 * np.max(np.abs(exact))
    assert np.max(np.abs(got[:, 1] - exact_d)) < 2e-9 * np.max(np.abs(exact_d))


def test_friction_in_physical_range_and_reverses(default_run):
    _, c = default_run
    mu = c.channel("mu")
    assert mu.min() > 0.02 and mu.max() < 0.15
    ff = c.channel("friction_force")
    assert ff.min() < -5.0 and ff.max() > 5.0  # reverses within every run of mesh cycles


def test_friction_reverses_across_the_pitch_point():
    """One contact line, wholly before and then wholly after the zero-sliding point."""
    om1, om2, dist = 100.0, 50.0, 0.03
    rho_pitch = om2 * dist / (om1 + om2)
    sig, lo, hi = np.zeros(1), np.zeros(1), np.array([0.01])
    ws = workspace()
    args = (0.0, 0.0, 0.0, 1.0, dist, om1, om2, 0.0, 3e4, BK_LOAD_CONSTANT / 4.0, False,
            ws.share, ws.log_share, 0.014, 0.02, 1.0 / 0.005, 0.0, 0.2, ws.pts)
    sig[0] = rho_pitch - 0.004  # rho1 from rho_pitch - 4 mm, zero helix extent
    before = line_friction(1, sig, lo, hi, *args)
    sig[0] = rho_pitch + 0.004
    after = line_friction(1, sig, lo, hi, *args)
    assert before[0] < 0.0 < after[0]
    assert before[1] < 0.0 < after[1]  # and so does the friction moment on the pinion


def _friction_by_points(lines, shares, rho_a, tan_bb, cos_bb, dist, om1, om2, vo, w_mean,
                        nu0, pref, v_min, v_eps, mu_min, mu_max):
    """Benedict-Kelley friction summed point by point from its definition (MODEL.md 6):
    two pieces per line split where V_s = 0, 2-point Gauss-Legendre on each. Returns
    (F_f, T_f1, T_f2, mu_mean) and how many points had their mu clamped."""
    gauss = (0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0))
    rho_star = (om2 * dist - vo) / (om1 + om2)
    f = t1 = mu_len = length = 0.0
    clamped = 0
    for (sig, lo, hi), r in zip(lines, shares, strict=True):
        base = rho_a + sig
        cut = min(max((rho_star - base) / tan_bb, lo), hi)
        length += (hi - lo) / cos_bb
        for a, b in ((lo, cut), (cut, hi)):
            for g in gauss if b > a else ():
                rho1 = base + (a + g * (b - a)) * tan_bb
                vs = om1 * rho1 - om2 * (dist - rho1) + vo
                vr = om1 * rho1 + om2 * (dist - rho1)
                w = w_mean * r
                mu = mu_min
                if w > 0.0:
                    mu = pref * math.log10(BK_LOAD_CONSTANT * w / (
                        nu0 * max(abs(vs), v_min) * max(vr, 1e-3) ** 2))
                    clamped += not mu_min <= mu <= mu_max
                    mu = min(max(mu, mu_min), mu_max)
                dl = 0.5 * (b - a) / cos_bb
                fd = mu * w * math.tanh(vs / v_eps) * dl
                f += fd
                t1 += fd * rho1
                mu_len += mu * dl
    return (f, t1, dist * f - t1, mu_len / length), clamped


@pytest.mark.parametrize("mu_max, clamped", [(0.2, False), (0.06, True)])
@pytest.mark.parametrize("shares", [(1.0, 1.0), (0.93, 1.08), (0.0, 1.6)])
def test_line_friction_equals_the_point_by_point_sum(shares, mu_max, clamped):
    """Two helical lines, one across the pitch point: the kernel's sums (taken apart from
    the mesh force, and point by point where a mu is clamped) against the definition."""
    om1, om2, dist, vo, w_mean, nu0, pref, v_min, v_eps = (
        104.7, 51.2, 0.0316, 0.03, 3.1e4, 4.0, 0.0145, 0.02, 0.005)
    tan_bb, cos_bb, rho_a = 0.14, 0.99, 0.011
    rho_star = (om2 * dist - vo) / (om1 + om2)
    sig1 = rho_star - rho_a - 0.002
    lines = [(sig1, 0.0, 0.03), (sig1 - 0.0074, 0.01, 0.03)]  # across, then before it
    ws = workspace()
    for j, (sig, lo, hi) in enumerate(lines):
        ws.lines[SIG, j], ws.lines[W_LO, j], ws.lines[W_HI, j] = sig, lo, hi
        ws.share[j] = shares[j]
    by_stiffness = shares != (1.0, 1.0)
    got = line_friction(
        2, ws.lines[SIG], ws.lines[W_LO], ws.lines[W_HI], rho_a, tan_bb, 1.0 / tan_bb,
        1.0 / cos_bb, dist, om1, om2, vo, w_mean, BK_LOAD_CONSTANT / nu0, by_stiffness,
        ws.share, ws.log_share, pref, v_min, 1.0 / v_eps, 0.0, mu_max, ws.pts)
    want, n_clamped = _friction_by_points(lines, shares, rho_a, tan_bb, cos_bb, dist, om1,
                                          om2, vo, w_mean, nu0, pref, v_min, v_eps, 0.0,
                                          mu_max)
    assert (n_clamped > 0) == clamped  # both of the kernel's paths are taken
    scale = (abs(want[0]), abs(want[1]), abs(want[1]), abs(want[3]))
    assert np.allclose(np.array(got) / scale, np.array(want) / scale, rtol=0, atol=1e-12)


@pytest.mark.parametrize("k", [1, 3, 4, 6, 8, 11])
def test_the_points_logarithms_are_the_logarithms(k):
    """Both ways of taking friction's logarithms in place, four at a time (libmvec) and one
    by one, against numpy's within 2 ulp, over the decades friction's arguments span; the
    entries past k, rounded up to a group of four, are left alone."""
    import ctypes.util

    import llvmlite.binding as llvm

    from gear_vib_node.model import vector_math as vm

    if "avx2" in llvm.get_host_cpu_features().flatten() and ctypes.util.find_library("mvec"):
        assert vm.VECTOR_LOG  # the library is there: its absence must not slow us silently
    rng = np.random.default_rng(k)
    x = 10.0 ** rng.uniform(-14.0, 8.0, 12)
    groups = -(-k // 4) * 4
    for way in [vm._logs_one_by_one] + ([vm._logs_by_four] if vm.VECTOR_LOG else []):
        row = x.copy()
        way(row, k)
        ulp = np.abs(row[:k] - np.log(x[:k])) / np.spacing(np.abs(np.log(x[:k])))
        assert np.all(ulp <= 2.0), (way.__name__, ulp)
        assert np.array_equal(row[groups:], x[groups:])


def test_chunked_run_equals_single_run():
    over = {"output.chunk_s": 0.01}
    _, whole = run(over, duration=0.5)
    from gear_vib_node.numerics.simulation import Simulation

    sim = Simulation(Params.resolve(overrides=over))
    parts = [sim.run_for(0.01) for _ in range(50)]
    chunked = np.concatenate([p.channel("dte_loa") for p in parts])
    t = np.concatenate([p.t for p in parts])
    assert np.array_equal(t, whole.t)
    rel = np.max(np.abs(chunked - whole.channel("dte_loa"))) / np.max(np.abs(whole.channel(
        "dte_loa")))
    assert rel < 1e-9


def test_a_state_gone_non_finite_ends_in_a_solver_error_naming_the_time():
    """Every trial step from a NaN state has a NaN error and is quartered, until the step
    underflows: advance stops there and says so, instead of looping or returning NaNs."""
    from gear_vib_node.numerics.dopri5 import STATUS_STEP_UNDERFLOW, SolverError
    from gear_vib_node.numerics.simulation import Simulation

    sim = Simulation(Params.resolve())
    sim.run_for(0.002)
    t_fail = sim.solver_time
    sim.state.y[0] = np.nan
    with pytest.raises(SolverError, match="step size underflow") as info:
        sim.run_for(0.002)
    assert info.value.status == STATUS_STEP_UNDERFLOW
    assert info.value.t == t_fail


# the accuracy stated in README and bench: relative RMS error of dte_loa at the defaults
STATED_ACCURACY = 5e-5


def test_tolerance_convergence():
    base = Params.resolve()
    _, c0 = run(duration=0.1, transient=0.05)
    _, c1 = run({"solver.rtol": base["solver.rtol"] / 10, "solver.atol": base["solver.atol"] / 10},
                duration=0.1, transient=0.05)
    a, b = c0.channel("dte_loa"), c1.channel("dte_loa")
    rel = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2))
    assert rel < STATED_ACCURACY


def _dte_stats(over):
    _, c = run({**over, "operating.speed_rpm": 800.0}, duration=0.1, transient=0.1)
    return c.channel("dte_loa")


def test_present_and_traditional_agree_when_supports_are_rigid():
    rigid = {"supports.bearing_stiffness": 1e10, "supports.shaft_stiffness_xy": 1e10,
             "supports.axial_stiffness": 1e10}
    present = _dte_stats({**rigid, "model.kind": "present"})
    trad = _dte_stats({**rigid, "model.kind": "traditional"})
    assert np.mean(present) == pytest.approx(np.mean(trad), rel=2e-3)
    assert np.std(present) == pytest.approx(np.std(trad), rel=0.05)


def test_present_and_traditional_differ_on_flexible_supports():
    soft = {"supports.shaft_stiffness_xy": 1e6}
    present = _dte_stats({**soft, "model.kind": "present"})
    trad = _dte_stats({**soft, "model.kind": "traditional"})
    assert abs(np.mean(present) - np.mean(trad)) / np.mean(trad) > 0.2


def test_steady_state_criterion_is_met_and_holds():
    sim, _ = run({"model.fractal": False}, duration=0.0)
    report = sim.settle(tol_m=1e-8, max_s=2.0)
    assert report.converged and report.last_difference_m < 1e-8
    assert report.t_end < 2.0
    again = sim.settle(tol_m=1e-8, max_s=0.1)  # already steady: a few cycles suffice
    assert again.converged and again.cycles <= 3
    assert sim.t_next > again.t_end  # output resumes after the settled cycles


def test_steady_state_gives_up_and_says_so():
    sim, _ = run(duration=0.0)
    report = sim.settle(tol_m=1e-15, max_s=0.02)
    assert not report.converged and report.last_difference_m > 1e-15


def test_prescribed_speed_fluctuation_is_consistent():
    over = {"operating.speed_fluctuation_hz": 15.0,
            "operating.speed_fluctuation_amplitudes": [0.1, 0.03],
            "operating.speed_fluctuation_phases": [0.3]}
    sim, c = run(over, duration=0.2)
    t = np.linspace(0.0, 0.2, 4001)
    th, om, al = np.array([sim.pinion_motion(ti) for ti in t]).T
    assert np.allclose(np.gradient(th, t)[2:-2], om[2:-2], rtol=1e-4)
    assert np.allclose(np.gradient(om, t)[2:-2], al[2:-2], rtol=1e-3, atol=1e-2 * al.std())
    omega1 = 2 * math.pi * 1000 / 60
    assert om.max() == pytest.approx(omega1 * 1.13, rel=0.02)
    # the drive has to accelerate the gear too: the drive torque follows the speed ripple
    td = c.channel("drive_torque")
    assert td.std() > run(duration=0.2)[1].channel("drive_torque").std()
