"""The root crack's models (model/faults/crack.py, issue 39): Tian's and Chen & Shao's
sections against their definitions, the drops' order and growth on the spur analog, the
default's drops unchanged, the depth profiles, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.model.faults.crack import (
    SECTIONS,
    beam_root,
    crack_thinning,
    depth_across,
    max_crack,
)
from gear_vib_node.model.feasibility import check
from gear_vib_node.model.pair import pair_geometry
from gear_vib_node.studies.crack_models import SPUR, min_stiffness_drop

NU = math.radians(45.0)


@pytest.fixture(scope="module")
def tooth():
    return pair_geometry(Params.resolve(overrides=SPUR)).pinion


def test_tian_keeps_the_tips_distance_in_every_wider_section(tooth):
    """Tian: from the base circle (this pinion's root circle lies below it) every section
    wider than h_q = h0 - q sin(nu) keeps h_q, whether below or above the crack's tip;
    narrower ones and those below the crack's root are whole."""
    y, h = tooth.profile
    h0, y0 = beam_root(tooth)
    assert math.hypot(h0, y0) == pytest.approx(tooth.rb, rel=1e-6) and tooth.rf < tooth.rb
    q = 1.5e-3
    h_q = h0 - q * math.sin(NU)
    kept = SECTIONS["tian"](tooth, q, NU)
    above = y >= y0
    assert np.array_equal(kept[~above], h[~above])
    assert np.allclose(kept[above], np.minimum(h[above], h_q), rtol=0, atol=0)
    y_q = y0 + q * math.cos(NU)
    assert np.any(kept[y > y_q] == h_q)  # above the tip too: the horizontal line


def test_chen_shao_keeps_the_crack_then_the_line_to_the_tip_corner(tooth):
    y, h = tooth.profile
    h0, y0 = beam_root(tooth)
    q = 3.0e-3  # a tip nearer the centreline than the tooth's tip corner: the line rises
    h_q, y_q = h0 - q * math.sin(NU), y0 + q * math.cos(NU)
    assert h_q < h[-1]
    kept = SECTIONS["chen_shao"](tooth, q, NU)
    below = (y >= y0) & (y <= y_q)
    assert np.allclose(kept[below], np.minimum(h[below], h0 - (y[below] - y0)), atol=1e-15)
    top = y > y_q
    line = h_q + (h[-1] - h_q) * (y[top] - y_q) / (y[-1] - y_q)
    assert np.allclose(kept[top], np.minimum(h[top], line), atol=1e-15)
    assert np.all(kept >= SECTIONS["tian"](tooth, q, NU))  # it only gives material back


def test_the_default_drops_are_unchanged():
    """The fillet model with the parabolic profile, as before the models were selectable
    (issue 39: 0.29, 0.65, 1.05, 1.55 % at 0.5-2 mm, 9adc240)."""
    got = [min_stiffness_drop({"fault.crack_depth_mm": q}) for q in (0.5, 1.0, 1.5, 2.0)]
    assert np.allclose(got, [0.291, 0.654, 1.049, 1.547], atol=5e-4), got


def test_tian_grows_with_depth_and_chen_shao_stays_below_it():
    depths = (0.25, 1.0, 2.0, 3.0)
    tian = [min_stiffness_drop({"fault.crack_depth_mm": q, "fault.crack_model": "tian"})
            for q in depths]
    chen = [min_stiffness_drop({"fault.crack_depth_mm": q, "fault.crack_model": "chen_shao"})
            for q in depths]
    assert all(np.diff(tian) > 0), tian
    assert all(c < t for c, t in zip(chen, tian, strict=True)), (chen, tian)
    # continuous at zero: a 10 um crack is nearly the healthy tooth in every model
    for model in ("tian", "chen_shao", "fillet"):
        assert min_stiffness_drop({"fault.crack_depth_mm": 0.01,
                                   "fault.crack_model": model}) < 0.01


def test_profiles_across_the_face():
    q = depth_across(1e-3, 0.5, 20e-3, 10, "uniform")
    assert np.array_equal(q, [1e-3] * 5 + [0.0] * 5)
    p = depth_across(1e-3, 1.0, 20e-3, 10, "parabolic")
    assert p[0] < 1e-3 and np.all(np.diff(p) < 0) and p[-1] > 0
    # the uniform crack takes at least what the parabolic one does, slice by slice
    thin_u = crack_thinning(pair_geometry(Params.resolve(overrides=SPUR)).pinion, 1e-3, NU,
                            1.0, 20e-3, 10, "tian", "uniform")
    thin_p = crack_thinning(pair_geometry(Params.resolve(overrides=SPUR)).pinion, 1e-3, NU,
                            1.0, 20e-3, 10, "tian", "parabolic")
    assert np.all(thin_u >= thin_p) and np.any(thin_u > thin_p)


@pytest.mark.parametrize("model", ["tian", "chen_shao"])
def test_a_crack_past_the_centreline_is_refused_with_its_limit(model, tooth):
    limit = max_crack(tooth, NU, model)
    h0, _ = beam_root(tooth)
    assert limit == pytest.approx(h0 / math.sin(NU), abs=2e-6)
    over = {**SPUR, "fault.crack_model": model}
    with pytest.raises(ParamError, match=rf"fault.crack_depth_mm: 3.3 mm .*{model}.*at most "
                                         rf"about {limit * 1e3:.2f} mm"):
        check(Params.resolve(overrides={**over, "fault.crack_depth_mm": 3.3}))
    check(Params.resolve(overrides={**over, "fault.crack_depth_mm": 0.99 * limit * 1e3}))


def test_the_report_names_the_model_and_the_profile():
    from gear_vib_node.analysis.stiffness import stiffness_report

    f = stiffness_report(Params.resolve(overrides={
        **SPUR, "fault.crack_depth_mm": 1.0, "fault.crack_model": "chen_shao",
        "fault.crack_profile": "uniform"}), 50).figures["fault"]
    assert (f["crack_model"], f["crack_profile"]) == ("chen_shao", "uniform")


def test_an_unknown_model_is_refused():
    with pytest.raises(ParamError, match="fault.crack_model.*fillet, tian, chen_shao"):
        Params.resolve(overrides={**SPUR, "fault.crack_model": "paris"})


def test_on_a_rigid_base_tian_drops_five_to_ten_times_the_default(tooth):
    """mesh.fillet_foundation false (Tian's and Wu's rigid base) leaves out the largest
    compliance, which no crack touches: Tian's uniform drops at 1 and 2 mm are then the 5
    to 10 times the default's (0.65 and 1.55 %) that issue 39 quotes of an independent
    implementation of Tian's model, where on the foundation they are under 3 times."""
    from gear_vib_node.model.tooth import compliance

    roll = np.linspace(0.005, 0.01, 5)
    rigid = compliance(tooth, roll, 206e9, 0.3, foundation=False)
    found = compliance(tooth, roll, 206e9, 0.3)
    assert np.all(rigid.foundation == 0.0) and np.all(found.foundation > found.bending)
    np.testing.assert_array_equal(rigid.bending, found.bending)
    for q, default in ((1.0, 0.65), (2.0, 1.55)):
        tian = {"fault.crack_depth_mm": q, "fault.crack_model": "tian",
                "fault.crack_profile": "uniform"}
        on_base = min_stiffness_drop({**tian, "mesh.fillet_foundation": False})
        assert 5.0 < on_base / default < 10.0, (q, on_base)
        assert min_stiffness_drop(tian) / default < 3.0
