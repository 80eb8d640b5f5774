"""The bearing and shaft study's parts (docs/DIAGNOSTICS.md, Bearings and shafts): its
spec's members and classes, the separation and the classifier on small tables of known
answers, and the page against the results it was written from."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gear_vib_node.studies import bearing_diagnostics as study

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "figures" / "bearing_diagnostics" / "results.json"


def test_the_spec_has_the_classes_at_three_speeds_and_the_seeds_the_study_splits():
    from gear_vib_node.batch.dataset import members_of
    from gear_vib_node.batch.dataset_spec import DatasetSpec

    spec = DatasetSpec.read(study.SPEC)
    assert spec.member_count == 12 * 3 * 6
    assert sorted(spec.seeds) == sorted(study.TRAIN_SEEDS + study.TEST_SEEDS)
    assert not set(study.TRAIN_SEEDS) & set(study.TEST_SEEDS)
    members = members_of(spec)  # each resolved and checked: the unbalance at 1800 rpm too
    per_class: dict[str, set] = {}
    for m in members:
        per_class.setdefault(m.labels["fault"], set()).add(
            (m.labels["bearing_defect_mm"], m.labels["speed_rpm"]))
    assert set(per_class) == set(study.CLASSES)
    widths = {0.178, 0.356, 0.533}
    speeds = {1000.0, 1500.0, 1800.0}
    for kind in ("bearing_outer", "bearing_inner", "bearing_ball"):
        assert per_class[kind] == {(w, s) for w in widths for s in speeds}
    unbalanced = next(m for m in members if m.labels["fault"] == "unbalance")
    assert unbalanced.labels["pinion_unbalance_g_mm"] == 300.0
    misaligned = next(m for m in members if m.labels["fault"] == "misalignment")
    assert misaligned.labels["misalignment_um"] == 100.0
    assert json.loads(unbalanced.params_json)["supports.bearing_model"] == "ball"


def test_d_and_fisher_s_ratio_give_known_answers():
    assert study.cohen_d(np.array([4.0, 5.0, 6.0]), np.array([1.0, 2.0, 3.0])) == 3.0
    assert study.cohen_d(np.array([2.0, 2.0]), np.array([1.0, 1.0])) == math.inf
    assert study.cohen_d(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == 0.0
    # between: 3 (2 - 1)^2 + 3 (0 - 1)^2 = 6; within: 2 + 2 = 4
    assert study.fisher_ratio(np.array([1.0, 2.0, 3.0, -1.0, 0.0, 1.0]),
                              ["a"] * 3 + ["b"] * 3) == pytest.approx(1.5)


def _table(rng, speeds=(1000.0, 1800.0), seeds=range(6)):
    """Members of every class at each speed and seed: the outer race's bpfo_1x_db 20 dB
    up, the inner race's bpfi_1x_db, the ball's bsf2_1x_db, each line with a noise of 1
    dB; healthy and unbalance drawn alike. The other features are constant (the raw
    statistics 3), so that they carry nothing (a feature of pure noise would be one unit
    after standardising, and enough of them blur any centroid)."""
    cases = {"healthy": "healthy", "outer_a": "bearing_outer", "outer_b": "bearing_outer",
             "inner_a": "bearing_inner", "ball_a": "bearing_ball", "unbalance": "unbalance"}
    up = {"bearing_outer": "bpfo_1x_db", "bearing_inner": "bpfi_1x_db",
          "bearing_ball": "bsf2_1x_db"}
    x, labels = [], []
    for speed in speeds:
        for case, kind in cases.items():
            for seed in seeds:
                row = np.zeros(len(study.FEATURES))
                row[[study.FEATURES.index(f) for f in study.TIME]] = 3.0
                for line in up.values():
                    row[study.FEATURES.index(line)] = rng.normal(0.0, 1.0)
                if kind in up:
                    row[study.FEATURES.index(up[kind])] += 20.0
                x.append(row)
                labels.append({"member": f"m{len(x)}", "class": kind, "case": case,
                               "speed": speed, "seed": seed})
    return np.array(x), labels


def test_separation_sets_each_defect_apart_on_its_own_line():
    x, labels = _table(np.random.default_rng(2))
    sep = study.separation(x, labels)
    assert list(sep) == ["1000", "1800"]
    outer = sep["1000"]["bpfo_1x_db"]["classes"]["bearing_outer"]
    assert outer["n"] == 12 and outer["mean"] == pytest.approx(20.0, abs=1.0)
    assert outer["d"] > 10.0
    assert sep["1000"]["bpfo_1x_db"]["classes"]["healthy"]["d"] is None
    assert abs(sep["1000"]["bpfo_1x_db"]["classes"]["unbalance"]["d"]) < 2.0
    best = study.strongest(sep)
    assert {c: b["feature"] for c, b in best["1800"].items() if c != "unbalance"} == {
        "bearing_outer": "bpfo_1x_db", "bearing_inner": "bpfi_1x_db",
        "bearing_ball": "bsf2_1x_db"}


def test_the_baseline_is_the_healthy_training_members_at_the_same_speed():
    x, labels = _table(np.random.default_rng(3))
    z = study.normalised(x, labels)
    test_row = next(i for i, lab in enumerate(labels) if lab["class"] == "healthy"
                    and lab["seed"] in study.TEST_SEEDS)
    x2 = x.copy()
    x2[test_row] += 50.0  # a held-out member changes nothing but itself
    others = np.arange(len(labels)) != test_row
    assert np.array_equal(study.normalised(x2, labels)[others], z[others])
    base = [i for i, lab in enumerate(labels) if lab["class"] == "healthy"
            and lab["seed"] in study.TRAIN_SEEDS and lab["speed"] == 1800.0]
    k, r = study.FEATURES.index("bpfo_1x_db"), study.FEATURES.index("rms")
    row = next(i for i, lab in enumerate(labels) if lab["speed"] == 1800.0)
    x[:, r] *= 1.0 + 0.1 * np.arange(len(labels))  # an rms that varies
    z = study.normalised(x, labels)
    assert z[row, k] == pytest.approx(x[row, k] - np.median(x[base, k]))  # dB: difference
    assert z[row, r] == pytest.approx(np.log(x[row, r] / np.median(x[base, r])))  # ratio


def test_the_classifier_tells_the_defects_and_not_two_classes_drawn_alike():
    x, labels = _table(np.random.default_rng(4))
    clf = study.classify(x, labels)
    assert clf["classes"] == [c for c in study.CLASSES if c != "misalignment"]
    for variant in ("per_speed", "pooled"):
        m = np.array(clf[variant]["all"]["confusion"])
        assert m.sum() == clf[variant]["all"]["test_rows"] == 2 * 6 * 3
        assert m[1, 1] == 2 * 2 * 3 and m[2, 2] == m[3, 3] == 2 * 3  # every defect right
        assert m[0, 1:4].sum() == m[4, 1:4].sum() == 0  # healthy, unbalance: never a defect
        assert m[0, 0] + m[0, 4] == m[4, 0] + m[4, 4] == 6
    assert set(clf["per_speed"]) == {"1000", "1800", "all"}
    assert clf["per_case"]["outer_b"] == {"1000": 1.0, "1800": 1.0}


def test_a_class_the_list_does_not_know_comes_last():
    labels = [{"class": c} for c in ("misfit", "unbalance", "healthy", "bearing_ball")]
    assert study.classes_of(labels) == ["healthy", "bearing_ball", "unbalance", "misfit"]


def test_the_page_holds_the_tables_of_its_results_and_names_its_command():
    from gear_vib_node.pages.markers import markers

    doc = (ROOT / "docs" / "DIAGNOSTICS.md").read_text()
    begin, end = markers(study.PAGE)
    assert begin in doc and end in doc
    section = doc.split("## Bearings and shafts", 1)[1]
    assert begin in section and "make bearing-diagnostics" in section
    assert study.table(json.loads(RESULTS.read_text())) in doc
    make = (ROOT / "Makefile").read_text()
    assert "bearing-diagnostics:" in make
    assert "gear_vib_node.studies.bearing_diagnostics" in make
