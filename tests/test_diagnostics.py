"""The diagnostics benchmark's parts: the nearest-centroid classifier, the baseline per
operating point (training seeds only), the monotonic trends, and docs/DIAGNOSTICS.md
against the results it was written from."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gear_vib_node.batch.classifier import NearestCentroid, accuracy, confusion
from gear_vib_node.studies import diagnostics as study

ROOT = Path(__file__).resolve().parents[1]


def test_nearest_centroid_separates_clusters_and_standardises_the_features():
    rng = np.random.default_rng(1)
    n = 200
    # feature 0 carries the class (1 unit apart, spread 0.1); feature 1 is noise a
    # thousand times larger: without standardising it would decide every row
    a = np.column_stack([rng.normal(0.0, 0.1, n), rng.normal(0.0, 100.0, n)])
    b = np.column_stack([rng.normal(1.0, 0.1, n), rng.normal(0.0, 100.0, n)])
    x, y = np.vstack([a, b]), np.array([0] * n + [1] * n)
    clf = NearestCentroid.fit(x[::2], y[::2])
    assert accuracy(y[1::2], clf.predict(x[1::2])) > 0.9
    # two classes drawn from one distribution: no better than a coin
    same = rng.normal(size=(2 * n, 3))
    clf = NearestCentroid.fit(same[::2], y[::2])
    assert 0.35 < accuracy(y[1::2], clf.predict(same[1::2])) < 0.65


def test_confusion_counts_rows_true_columns_predicted():
    m = confusion([0, 0, 1, 2, 2], [0, 1, 1, 2, 0], [0, 1, 2])
    assert m.tolist() == [[1, 1, 0], [0, 1, 0], [1, 0, 1]]
    assert accuracy([0, 0, 1, 2, 2], [0, 1, 1, 2, 0]) == pytest.approx(0.6)
    with pytest.raises(ValueError):
        NearestCentroid.fit(np.array([[np.nan, 1.0], [1.0, 1.0]]), [0, 1])


def _labels(points=((600.0, 50.0), (1200.0, 50.0)), depths=(0.0, 1.0), seeds=range(5)):
    return [{"member": f"m{i}", "point": p, "depth": d, "seed": s}
            for i, (p, d, s) in enumerate((p, d, s) for p in points for d in depths
                                          for s in seeds)]


def test_the_baseline_comes_from_the_healthy_training_members_of_the_same_point():
    labels = _labels()
    width = 2 * len(study.FEATURES)  # two signals
    rng = np.random.default_rng(0)
    x = rng.uniform(1.0, 2.0, (len(labels), width))
    z = study.baseline_normalised(x, labels)
    # a held-out member changes nothing but itself
    x2 = x.copy()
    test_row = next(i for i, lab in enumerate(labels) if lab["seed"] == 4)
    x2[test_row] *= 10.0
    z2 = study.baseline_normalised(x2, labels)
    others = np.arange(len(labels)) != test_row
    assert np.array_equal(z[others], z2[others])
    # a ratio for a positive indicator: the median healthy training member is at 0
    k = study.FEATURES.index("fm4")
    base = [i for i, lab in enumerate(labels) if lab["point"] == (600.0, 50.0)
            and lab["depth"] == 0.0 and lab["seed"] in study.TRAIN_SEEDS]
    med = np.median(x[base, k])
    assert z[base, k][np.argsort(x[base, k])[1]] == pytest.approx(0.0, abs=1e-12)
    assert z[0, k] == pytest.approx(np.log(x[0, k] / med))
    s = study.FEATURES.index("skewness")  # a signed one: a difference
    assert z[0, s] == pytest.approx(x[0, s] - np.median(x[base, s]))


def test_trends_find_the_indicators_that_rise_with_depth():
    from gear_vib_node.dsp.indicators import INDICATORS

    rows = []
    for depth in (0.0, 0.5, 1.0):
        for seed in (0, 1):
            r = {k: "1.0" for k in INDICATORS}
            r.update(fm4=repr(3.0 + depth + 0.01 * seed), na4=repr(3.0 - depth),
                     kurtosis=repr(3.0 + (depth == 0.5)))  # up, down, up and back
            r.update(signal="sensor_a", speed_rpm="600.0", pinion_torque="50.0",
                     crack_depth_mm=repr(depth), member=f"m{len(rows)}", seed=str(seed))
            rows.append(r)
    tr = study.trends(rows)["sensor_a"]["600 rpm, 50 N*m"]
    assert tr["rising"] == ["fm4"]
    assert tr["fm4"][0] == pytest.approx([3.005, 3.505, 4.005])


def test_the_page_holds_the_tables_of_its_results():
    results = json.loads((ROOT / "docs" / "figures" / "diagnostics" / "results.json")
                         .read_text())
    doc = (ROOT / "docs" / "DIAGNOSTICS.md").read_text()
    assert study.table(results) in doc
    for points in results["trends"].values():
        for point, tr in points.items():
            assert tr["rising"], f"no indicator rises with depth at {point}"
