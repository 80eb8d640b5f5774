"""Gear faults: the keys and their refusals, the stiffness each fault gives (localised,
monotonic, the healthy pair at zero), the signatures in the dynamics, and the ground truth
in every output."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gear_vib_node.analysis.stiffness import stiffness_report
from gear_vib_node.cli import main
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params
from gear_vib_node.dsp import indicators as ind
from gear_vib_node.errors import ParamError
from gear_vib_node.model.feasibility import check
from gear_vib_node.model.packing import mesh_tables
from gear_vib_node.model.pe_tables import NO_PAIR
from gear_vib_node.numerics.simulation import Simulation

PE = {"mesh.stiffness_model": "potential_energy"}
Z1, Z2 = 23, 47
SEVERITY = {"crack": ("fault.crack_depth_mm", 1.0), "spall": ("fault.spall_depth_um", 20.0),
            "pitting": ("fault.pitting_area", 0.2), "breakage": ("fault.tip_loss_mm", 1.0),
            "wear": ("fault.wear_depth_um", 5.0)}


def _params(**over) -> Params:
    return Params.resolve(overrides={**PE, **{k.replace("__", "."): v for k, v in over.items()}})


def _report(over: dict, points: int = 50):
    return stiffness_report(Params.resolve(overrides={**PE, **over}), points)


def _drop(over: dict, what: str = "largest_drop_share") -> float:
    return _report(over).figures["fault"][what]


# ---- keys and refusals ------------------------------------------------------------------
def test_tooth_faults_need_the_tooth_resolved_stiffness():
    for key, value in [("fault.crack_depth_mm", 1.0), ("fault.missing_tooth", True),
                       ("fault.wear_depth_um", 2.0)]:
        with pytest.raises(ParamError, match=rf"{key}: .*potential_energy.*contact_lines"):
            Params.resolve(overrides={key: value})
    # run-out moves centres, which every model knows
    Params.resolve(overrides={"fault.pinion_eccentricity_um": 20.0})


def test_a_faulty_tooth_must_exist():
    with pytest.raises(ParamError, match=r"fault.crack_tooth: 23 .* allowed 0 \.\. 22"):
        Params.resolve(overrides={**PE, "fault.crack_tooth": 23})
    Params.resolve(overrides={**PE, "fault.crack_gear": "gear", "fault.crack_tooth": 46})
    with pytest.raises(ParamError, match=r"fault.pitting_teeth: 24 .* allowed 1 \.\. 23"):
        Params.resolve(overrides={**PE, "fault.pitting_teeth": 24})


def test_a_crack_through_the_tooth_is_refused_with_its_limit():
    with pytest.raises(ParamError) as err:
        check(_params(fault__crack_depth_mm=9.0))
    text = str(err.value)
    assert "fault.crack_depth_mm: 9 mm" in text and "fault.crack_angle_deg 45" in text
    limit = float(text.split("at most about ")[1].split(" mm")[0])
    assert 3.0 < limit < 9.0
    check(_params(fault__crack_depth_mm=0.95 * limit))  # just inside: it runs


def test_runout_that_closes_the_backlash_is_refused():
    with pytest.raises(ParamError, match=r"fault.gear_eccentricity_um: 300 um .* below "
                                         r"17\d um"):
        check(Params.resolve(overrides={"fault.gear_eccentricity_um": 300.0}))
    check(Params.resolve(overrides={"fault.gear_eccentricity_um": 150.0}))


def test_a_file_may_set_faults_whose_model_comes_from_the_command_line(tmp_path):
    f = tmp_path / "crack.yaml"
    f.write_text("fault:\n  crack_depth_mm: 1.0\n  crack_tooth: 4\n")
    p = Params.resolve(files=[f], overrides=PE)
    assert p["fault.crack_depth_mm"] == 1.0 and p["fault.crack_tooth"] == 4


def _extremes():
    """(key, value) at each end of every fault key's range, with its fault switched on."""
    for key, spec in SCHEMA.items():
        if not key.startswith("fault.") or spec.type == "str":
            continue
        if spec.type == "bool":
            yield key, True
            continue
        lo = spec.lo + (1e-6 if spec.lo_open else 0.0)
        yield key, lo
        yield key, spec.hi


@pytest.mark.parametrize("key,value", list(_extremes()))
def test_every_fault_key_runs_at_the_ends_of_its_range(key, value):
    """Every in-range value simulates, or is refused in one clear line naming its key
    (a crack that crosses the tooth, run-out that closes the backlash, a tooth the gear
    does not have): never a traceback, never a non-finite output."""
    kind = key.split(".")[1].split("_")[0]
    over = {**PE, key: value}
    if kind in SEVERITY and SEVERITY[kind][0] != key:
        over[SEVERITY[kind][0]] = SEVERITY[kind][1]
    if kind in ("pinion", "gear") and "phase" in key:  # run-out's and unbalance's phases
        severity = key.replace("_phase_deg", "_um" if "eccentricity" in key else "_g_mm")
        over[severity] = 20.0
    if kind == "tip" or kind == "missing":
        over["fault.breakage_tooth"] = 3
    try:
        params = Params.resolve(overrides=over)
        check(params)
    except ParamError as exc:
        assert key in str(exc) and "\n" not in str(exc)
        assert key in ("fault.crack_depth_mm", "fault.pinion_eccentricity_um",
                       "fault.gear_eccentricity_um", "fault.pinion_unbalance_g_mm",
                       "fault.gear_unbalance_g_mm", "fault.crack_tooth", "fault.spall_tooth",
                       "fault.pitting_tooth", "fault.breakage_tooth", "fault.pitting_teeth")
        return
    chunk = Simulation(params).run_samples(300)
    assert np.all(np.isfinite(chunk.table()))


# ---- the stiffness --------------------------------------------------------------------
def test_zero_severity_is_the_healthy_pair_bit_for_bit():
    """Faults placed but of zero severity (and run-out phases without amplitude) change
    nothing: the same tables, the same samples, for both stiffness models."""
    placed = {"fault.crack_tooth": 5, "fault.crack_angle_deg": 70.0, "fault.crack_extent": 0.4,
              "fault.spall_gear": "gear", "fault.spall_tooth": 9, "fault.spall_width": 0.8,
              "fault.pitting_teeth": 4, "fault.pitting_seed": 77, "fault.breakage_tooth": 2,
              "fault.wear_gear": "gear", "fault.pinion_eccentricity_phase_deg": 30.0,
              "fault.gear_eccentricity_phase_deg": -50.0}
    for model in ("potential_energy", "contact_lines"):
        base = Params.resolve(overrides={"mesh.stiffness_model": model})
        faulty = base.updated(placed)
        if model == "potential_energy":
            assert all(np.array_equal(a, b) for a, b in zip(mesh_tables(base),
                                                             mesh_tables(faulty), strict=True))
        a = Simulation(base).run_samples(1500)
        b = Simulation(faulty).run_samples(1500)
        assert np.array_equal(a.states, b.states) and np.array_equal(a.values, b.values)
    assert stiffness_report(_params(), 20).healthy is None


@pytest.mark.parametrize("helix_deg", [8.0, 0.0])
def test_the_healthy_kernel_and_the_general_one_agree(helix_deg):
    """The hot path reads only the healthy pair's arrays; the general kernel, on the
    same tables, gives the same bits (the pairs, their stiffness, lengths, entries)."""
    from gear_vib_node.model.equations import workspace
    from gear_vib_node.model.pair import pair_geometry
    from gear_vib_node.model.pe_lines import pe_lines, pe_lines_whole
    from gear_vib_node.model.pe_tables import whole_teeth

    params = _params(gear__helix_angle_deg=helix_deg)
    tables, pg = mesh_tables(params), pair_geometry(params)
    assert whole_teeth(tables)
    rng = np.random.default_rng(1)
    for _ in range(300):
        ph, D = rng.uniform(-3.0, 30.0), pg.D0 + rng.uniform(-2e-5, 6e-5)
        rho_lo = D - pg.sq2o
        a, b = workspace(), workspace()
        ra = pe_lines_whole(ph, rho_lo, pg.sq1o, pg.width, pg.p_bt, pg.tan_bb, D,
                            tables.k, tables.grid, a.lines)
        rb = pe_lines(ph, rho_lo, pg.sq1o, pg.width, pg.p_bt, pg.tan_bb, D, 1e-6, *tables,
                      b.lines)
        assert ra == rb[:3] and rb[3] == 0.0 and ra[0] > 0
        assert np.array_equal(a.lines[:, :ra[0]], b.lines[:, :ra[0]])


def _teeth_in_contact(report, gear: str) -> np.ndarray:
    """(points, columns) tooth index of each pair in contact on ``gear`` (-1: none)."""
    z = Z1 if gear == "pinion" else Z2
    return np.where(report.entry != NO_PAIR, report.entry % z, -1)


@pytest.mark.parametrize("over,gear,tooth", [
    ({"fault.crack_depth_mm": 1.0, "fault.crack_tooth": 5}, "pinion", 5),
    ({"fault.spall_depth_um": 20.0, "fault.spall_tooth": 11}, "pinion", 11),
    ({"fault.pitting_area": 0.2, "fault.pitting_tooth": 2}, "pinion", 2),
    ({"fault.tip_loss_mm": 1.0, "fault.breakage_tooth": 17}, "pinion", 17),
    ({"fault.missing_tooth": True, "fault.breakage_tooth": 8}, "pinion", 8),
    ({"fault.spall_depth_um": 20.0, "fault.spall_gear": "gear", "fault.spall_tooth": 30},
     "gear", 30),
])
def test_a_localised_fault_changes_the_stiffness_only_while_its_tooth_is_in_mesh(over, gear,
                                                                                tooth):
    r = _report(over)
    assert r.over == gear and r.phase.size == 50 * (Z1 if gear == "pinion" else Z2)
    in_mesh = np.any(_teeth_in_contact(r, gear) == tooth, axis=1)
    change = np.abs(r.potential_energy - r.healthy) / r.healthy
    assert np.all(change[~in_mesh] < 1e-12), float(change[~in_mesh].max())
    assert change[in_mesh].max() > 1e-3
    assert np.all(r.potential_energy <= r.healthy * (1 + 1e-12))  # damage never stiffens
    f = r.figures["fault"]
    assert f[f"{gear}_tooth"] == tooth


@pytest.mark.parametrize("key,values", [
    ("fault.crack_depth_mm", [0.01, 0.25, 0.5, 1.0, 1.5, 2.0]),
    ("fault.spall_depth_um", [0.5, 1.0, 2.0, 4.0, 8.0]),
    ("fault.pitting_area", [0.05, 0.1, 0.2, 0.4]),
    ("fault.tip_loss_mm", [0.1, 0.25, 0.5, 1.0]),
])
def test_the_drop_grows_monotonically_with_severity(key, values):
    drops = [_drop({key: v}) for v in values]
    assert drops[0] > 0 and np.all(np.diff(drops) > 0), drops


def test_a_vanishing_crack_is_nearly_the_healthy_tooth():
    """The drop is continuous at zero: a 1 um crack changes almost nothing (the straight
    limit line to the top corner would have cut 0.8 % off for any crack at all)."""
    assert _drop({"fault.crack_depth_mm": 0.001}) < 1e-4


def test_a_cracks_depth_changes_the_stiffness_more_than_its_angle():
    """Depth over 0-2 mm at the default angle against the angle over its whole range,
    35-85 deg, at 1 mm (the middle of that depth range)."""
    by_depth = [_drop({"fault.crack_depth_mm": q}) for q in (0.001, 2.0)]
    by_angle = [_drop({"fault.crack_depth_mm": 1.0, "fault.crack_angle_deg": a})
                for a in (35.0, 85.0)]
    assert by_depth[1] - by_depth[0] > by_angle[1] - by_angle[0] > 0


def test_a_missing_tooth_removes_its_pairs_stiffness():
    tooth = 8
    r = _report({"fault.missing_tooth": True, "fault.breakage_tooth": tooth})
    sound = stiffness_report(_params(), 50, revolution=True)
    teeth = _teeth_in_contact(r, "pinion")
    assert np.all(r.pairs[teeth == tooth] == 0.0)
    expected = sound.potential_energy - np.where(teeth == tooth, sound.pairs, 0.0).sum(axis=1)
    assert np.allclose(r.potential_energy, expected, rtol=1e-12, atol=0.0)


def test_wear_lowers_the_mean_stiffness_in_proportion_to_its_depth():
    """Below the teeth's deflection (about 3 um here) every flank point still touches and
    the secant stiffness falls by the mean gap over the deflection: linear in depth."""
    depths = (0.05, 0.1, 0.2)
    per_um = [_drop({"fault.wear_depth_um": d}, "mean_drop_share") / d for d in depths]
    assert per_um[0] > 0.05
    assert np.ptp(per_um) < 0.03 * per_um[0], per_um


@pytest.mark.parametrize("depth_um", [0.4, 5.0])
def test_worn_teeth_integrate_alike_by_interval_and_by_slices(depth_um):
    """Teeth worn alike are integrated exactly over the interval where the wear is below
    the compression; a tooth that differs (here by a 1 um crack, itself 7e-6 of the
    stiffness) goes slice by slice with Gauss points: the two agree."""
    worn = {"fault.wear_depth_um": depth_um}
    a = _report(worn).potential_energy
    b = _report({**worn, "fault.crack_depth_mm": 0.001, "fault.crack_tooth": 3}
                ).potential_energy
    assert np.max(np.abs(a - b) / a) < 1e-4


def test_stiffness_command_shows_the_fault(tmp_path, capsys):
    png, csv_path = tmp_path / "k.png", tmp_path / "k.csv"
    rc = main(["stiffness", "--json", "--points", "40", "--plot", str(png), "--out",
               str(csv_path), "--set", "mesh.stiffness_model=potential_energy", "--set",
               "fault.crack_depth_mm=1.5", "--set", "fault.crack_tooth=6"])
    assert rc == 0
    f = json.loads(capsys.readouterr().out)["fault"]
    assert f["revolution_of"] == "pinion" and f["mesh_periods"] == Z1
    assert f["pinion_tooth"] == 6 and 0.01 < f["largest_drop_share"] < 0.1
    # where it lies: in tooth 6's mesh window, which opens at 6 pitches
    assert 6 * 360 / Z1 - 10 < f["pinion_angle_deg"] < 8 * 360 / Z1
    assert f["faults"] == ["1.5 mm crack on pinion tooth 6"] and not f["secant"]
    assert png.stat().st_size > 10_000
    header = csv_path.read_text().splitlines()[0].split(",")
    assert "k_potential_energy_healthy" in header
    assert len(csv_path.read_text().splitlines()) == 40 * Z1 + 1


def test_a_spall_deeper_than_the_deflection_loses_contact():
    """The secant stiffness at the nominal load: a spall shallower than the deflection
    only unloads its patch a little; one far deeper takes the patch out of contact, and
    any deeper changes nothing more."""
    drops = [_drop({"fault.spall_depth_um": d}) for d in (0.5, 50.0, 400.0)]
    assert drops[0] < 0.5 * drops[1]
    assert drops[2] == pytest.approx(drops[1], rel=1e-9)


# ---- the dynamics ---------------------------------------------------------------------
def _steady(over: dict, revolutions: float, rpm: float = 1000.0, transient: float = 0.2,
            fs: float = 51200.0):
    """A chunk of ``revolutions`` pinion revolutions after the transient."""
    sim = Simulation(Params.resolve(overrides={**over, "operating.speed_rpm": rpm,
                                               "output.sample_rate_hz": fs}))
    sim.skip(transient)
    return sim.run_for(revolutions * 60.0 / rpm)


@pytest.fixture(scope="module")
def cracked():
    """acc_y1 and the pinion angle over 23 revolutions at 1000 rpm, per crack depth."""
    return {q: _steady({**PE, "fault.crack_depth_mm": q}, 23) for q in (0.0, 0.5, 1.0, 1.5)}


def test_a_cracked_pinion_tooth_raises_the_sidebands_with_depth(cracked):
    levels = {}
    healthy = None
    for q, c in cracked.items():
        orders, amp = ind.order_spectrum(c.channel("acc_y1"), c.channel("angle_pinion"))
        bands = ind.sidebands(orders, amp, Z1)
        if q == 0.0:
            healthy = bands
        else:
            assert all(bands[k] > 3.0 * healthy[k] for k in bands), (q, bands, healthy)
        levels[q] = ind.sideband_level(c.channel("acc_y1"), c.channel("angle_pinion"), Z1)
    assert np.all(np.diff(list(levels.values())) > 0), levels


@pytest.mark.parametrize("tooth", [0, 9])
def test_a_cracked_tooth_shows_one_event_per_revolution_at_its_angle(tooth):
    c = _steady({**PE, "fault.crack_depth_mm": 1.0, "fault.crack_tooth": tooth}, 12)
    tsa = ind.synchronous_average(c.channel("dte_loa"), c.channel("angle_pinion"))
    res = ind.residual(tsa, Z1)
    deg = np.arange(tsa.size) * 360.0 / tsa.size
    peak = deg[int(np.argmax(np.abs(res)))]
    # the tooth carries load from its entry (tooth pitch * index, less the overlap) for
    # about two mesh periods
    start = tooth * 360.0 / Z1
    assert start - 5.0 < peak < start + 2.5 * 360.0 / Z1, peak
    near = np.abs((deg - peak + 180.0) % 360.0 - 180.0) < 30.0
    assert np.sum(res[near] ** 2) > 0.5 * np.sum(res**2)  # one event, not many


def test_pinion_runout_modulates_the_dte_once_per_revolution():
    """At 100 rpm the mesh follows the run-out quasi-statically. dte_loa is measured at
    the shafts (docs/FAULTS.md): with the centres fixed (traditional model) its
    once-per-revolution amplitude is the run-out projected on the normal line of action,
    e cos(beta); the present model adds the backlash change of the moving centre."""
    amps = {}
    for kind in ("traditional", "present"):
        for e in (10.0, 20.0):
            c = _steady({"model.kind": kind, "fault.pinion_eccentricity_um": e}, 2, rpm=100.0,
                        transient=0.1, fs=12800.0)
            orders, amp = ind.order_spectrum(c.channel("dte_loa"), c.channel("angle_pinion"))
            amps[kind, e] = amp[int(round(1.0 / orders[1]))] / (e * 1e-6)
    cos_beta = math.cos(math.radians(8.0))
    assert amps["traditional", 20.0] == pytest.approx(cos_beta, rel=0.01)
    assert amps["present", 10.0] == pytest.approx(amps["present", 20.0], rel=0.01)
    assert cos_beta < amps["present", 20.0] < 1.25


def test_runout_phase_turns_the_modulation():
    phases = []
    for phi in (0.0, 90.0):
        c = _steady({"fault.pinion_eccentricity_um": 20.0, "model.kind": "traditional",
                     "fault.pinion_eccentricity_phase_deg": phi}, 2, rpm=100.0,
                    transient=0.1, fs=12800.0)
        rows = ind.revolutions(c.channel("dte_loa"), c.channel("angle_pinion"))
        phases.append(np.angle(np.fft.rfft(rows.mean(axis=0))[1], deg=True))
    assert (phases[1] - phases[0]) % 360.0 == pytest.approx(90.0, abs=1.0)


def test_gear_faults_appear_at_the_gears_rotation_frequency():
    """A cracked gear tooth over one hunting period (47 pinion, 23 gear revolutions):
    its sidebands are those of the gear's order, z2 +- k, while the pinion's, z1 +- k,
    stay as they were."""
    runs = {q: _steady({**PE, "fault.crack_gear": "gear", "fault.crack_depth_mm": q}, 47)
            for q in (0.0, 1.5)}

    def bands(c, angle, mesh_order):
        orders, amp = ind.order_spectrum(c.channel("acc_y1"), c.channel(angle))
        return ind.sidebands(orders, amp, mesh_order)

    gear_h, gear_f = (bands(runs[q], "angle_gear", Z2) for q in (0.0, 1.5))
    pin_h, pin_f = (bands(runs[q], "angle_pinion", Z1) for q in (0.0, 1.5))
    assert all(gear_f[k] > 3.0 * gear_h[k] for k in gear_f), (gear_f, gear_h)
    assert all(pin_f[k] < 1.5 * pin_h[k] + 1e-3 for k in pin_f), (pin_f, pin_h)


# ---- the ground truth in the outputs ---------------------------------------------------
def _live_run(outlet, changes_at: int = 3, chunks: int = 6):
    """Six chunks through ``outlet``; the crack appears at the start of chunk 3."""
    from gear_vib_node.config.runmeta import RunMeta

    params = _params(output__chunk_s=0.02)
    sim = Simulation(params)
    outlet.open(RunMeta.of(params))
    for i in range(chunks):
        if i == changes_at:
            sim.update(sim.params.updated({"fault.crack_depth_mm": 1.2}))
        outlet.write(sim.run_samples(params.samples_per_chunk))
    outlet.close()


def test_npz_condition_table_follows_a_change(tmp_path):
    from gear_vib_node.runtime.outlets import NpzOutlet

    _live_run(NpzOutlet(tmp_path / "x.npz"))
    z = np.load(tmp_path / "x.npz")
    assert z["condition_crack_depth_mm"].tolist() == [0.0] * 3 + [1.2] * 3
    assert np.allclose(z["condition_t"], np.arange(6) * 0.02)
    assert z["condition_speed_rpm"].tolist() == [1000.0] * 6
    k = np.round(z["t"] * 51200.0).astype(np.int64)
    assert np.array_equal(k, np.arange(k.size))  # time stays continuous


def test_mcap_condition_topic_and_metadata_follow_a_change(tmp_path):
    from mcap.reader import make_reader

    from gear_vib_node.recording.reader import load
    from gear_vib_node.runtime.outlets import McapOutlet

    path = tmp_path / "x.mcap"
    _live_run(McapOutlet(path, _params(output__chunk_s=0.02)))
    rec = load(path)
    assert rec.condition["crack_depth_mm"].tolist() == [0.0] * 3 + [1.2] * 3
    assert [(round(r["t"], 9), r["crack_depth_mm"]) for r in rec.condition_log] == [
        (0.0, 0.0), (0.06, 1.2)]
    with open(path, "rb") as fh:
        meta = {m.name: m.metadata for m in make_reader(fh).iter_metadata()}
    assert json.loads(meta["gear_vib_condition"]["channels"])[4] == "crack_depth_mm"


def test_a_faulty_run_is_the_same_however_it_is_cut_into_chunks():
    """Pits drawn from their seed and a crack: one piece or uneven ones, the same bits."""
    over = {"fault.pitting_area": 0.2, "fault.pitting_seed": 3, "fault.crack_depth_mm": 0.8,
            "fault.crack_tooth": 1, "fault.pinion_eccentricity_um": 10.0}
    one = Simulation(_params(**{k.replace(".", "__"): v for k, v in over.items()}))
    cut = Simulation(_params(**{k.replace(".", "__"): v for k, v in over.items()}))
    a = one.run_samples(3000)
    b = [cut.run_samples(n) for n in (1, 999, 1700, 300)]
    assert np.array_equal(a.values, np.concatenate([c.values for c in b]))


def test_a_faulty_run_pickled_mid_way_goes_on_with_the_same_bits():
    """A simulation sent to another process (a sweep's worker, a checkpoint) carries its
    solver's workspace: the pairs the stiffness kernel finds are the ones friction reads,
    so a workspace whose parts came apart in the pickle would change the friction."""
    import pickle

    sim = Simulation(_params(fault__crack_depth_mm=1.0))
    sim.run_samples(700)
    twin = pickle.loads(pickle.dumps(sim))
    a, b = sim.run_samples(1300), twin.run_samples(1300)
    assert np.array_equal(a.states, b.states) and np.array_equal(a.values, b.values)
    assert np.all(a.channel("friction_force") != 0.0)


def test_a_live_change_applies_from_the_last_sample_and_pacing_changes_nothing():
    """The model's new values take over at the last output sample (the solver's step
    that reached past it is not kept), so the next chunk is computed whole with them; a
    change of pacing alone leaves the trajectory untouched."""
    params = _params()
    sim, twin = Simulation(params), Simulation(params)
    a = [sim.run_samples(700)]
    b = [twin.run_samples(700)]
    t_last = 699 / sim.fs
    assert sim.solver_time > t_last
    sim.update(params.updated({"realtime.factor": 7.0}))
    assert sim.solver_time > t_last and sim.params["realtime.factor"] == 7.0
    a.append(sim.run_samples(900))
    b.append(twin.run_samples(900))
    assert np.array_equal(np.concatenate([c.values for c in a]),
                          np.concatenate([c.values for c in b]))
    sim.update(params.updated({"fault.tip_loss_mm": 1.0}))
    assert sim.solver_time == pytest.approx(1599 / sim.fs, abs=1e-15)
    after = sim.run_samples(100)
    assert after.params["fault.tip_loss_mm"] == 1.0 and after.first_index == 1600
