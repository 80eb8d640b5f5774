"""Probability of detection (docs/DIAGNOSTICS.md): the hit/miss fit on data drawn from a
known curve, its bounds and its refusals of degenerate data; ``gear-vib pod`` on a small
hand-made features table; and the page's section. The study itself does not run here."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gear_vib_node.analysis import pod
from gear_vib_node.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
B0, B1 = -1.0, 3.0  # POD = 1 / (1 + exp(-(B0 + B1 ln a))), a in mm


def _draw(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Sizes log-uniform on 0.2-5 mm and hits drawn from the known curve."""
    rng = np.random.default_rng(seed)
    a = np.exp(rng.uniform(math.log(0.2), math.log(5.0), n))
    return a, (rng.random(n) < pod.expit(B0 + B1 * np.log(a))).astype(float)


def test_the_fit_recovers_a_known_curve():
    a, y = _draw(20000, 1)
    fit = pod.fit_hit_miss(a, y)
    assert fit.b0 == pytest.approx(B0, abs=0.08)
    assert fit.b1 == pytest.approx(B1, abs=0.12)
    a50, a90 = math.exp(-B0 / B1), math.exp((math.log(9.0) - B0) / B1)
    assert fit.size_at(0.5) == pytest.approx(a50, rel=0.03)
    assert fit.size_at(0.9) == pytest.approx(a90, rel=0.04)
    # 20000 rows: the bound is close above the fitted a90
    assert fit.size_at(0.9) < fit.lower_size_at(0.9) < 1.1 * fit.size_at(0.9)


def test_the_fisher_standard_errors_match_the_spread_of_refits():
    fits = [pod.fit_hit_miss(*_draw(300, s)) for s in range(120)]
    spread = np.std([f.b1 for f in fits])
    se = np.median([math.sqrt(f.cov[1, 1]) for f in fits])
    assert se == pytest.approx(spread, rel=0.25)


def test_the_lower_bound_lies_below_the_fit_and_a90_95_above_a90():
    a, y = _draw(200, 7)
    s = pod.summary(a, y)
    fit = pod.fit_of(s)
    grid = np.exp(np.linspace(math.log(0.1), math.log(10.0), 50))
    assert np.all(fit.pod_lower(grid) < fit.pod(grid))
    assert s["status"] == "fit" and s["a50"] < s["a90"] < s["a90_95"]
    assert fit.pod_lower(s["a90_95"]) == pytest.approx(0.9, abs=1e-6)


@pytest.mark.parametrize(("sizes", "hits", "kind", "cell"), [
    ([0.5, 1, 2, 4], [1, 1, 1, 1], "all_hits", "< 0.5 (all found)"),
    ([0.5, 1, 2, 4], [0, 0, 0, 0], "all_misses", "not reached (> 4)"),
    ([0.5, 1, 2, 4], [0, 0, 1, 1], "separated", "step 1-2"),
    ([0.5, 1, 1, 4], [0, 0, 1, 1], "separated", "step at 1"),  # quasi-complete
])
def test_degenerate_data_is_said_not_fitted(sizes, hits, kind, cell):
    with pytest.raises(pod.DegenerateError) as err:
        pod.fit_hit_miss(sizes, hits)
    assert err.value.kind == kind
    s = pod.summary(sizes, hits)
    assert s["status"] == kind and s["a90"] is None and s["text"]["a90"] == cell


def test_a_falling_pod_is_not_rising_and_a_weak_bound_is_not_reached():
    s = pod.summary([1, 1, 2, 2, 4, 4], [1, 1, 0, 1, 0, 0])  # separated the wrong way
    assert s["status"] == "not_rising" and s["text"]["a90"] == "not rising"
    s = pod.summary([1, 1, 2, 2, 4, 4], [1, 0, 1, 0, 0, 0])  # a fit, falling
    assert s["status"] == "not_rising" and s["b1"] < 0.0 and s["a90"] is None
    # a few rows only: the lower bound never reaches 90 % within 1000 x a90
    s = pod.summary([1, 1, 1, 2, 2, 2, 4, 4, 4], [0, 0, 1, 0, 1, 1, 0, 1, 1])
    assert s["status"] == "fit" and s["b1"] < 1.645 * s["se_b1"] and s["a90_95"] is None
    assert s["text"]["a90_95"] == "not reached"
    assert s["text"]["a90"].endswith("(> 4, extrapolated)")


def test_the_threshold_is_the_95th_percentile_of_the_healthy_values():
    healthy = np.arange(1.0, 101.0)
    t = pod.threshold(healthy, 0.05)
    assert t == pytest.approx(95.05)
    assert int(np.sum(healthy > t)) == 5
    with pytest.raises(ValueError, match="false_alarm"):
        pod.threshold(healthy, 1.5)


# ---- the command ------------------------------------------------------------------------
HITS_AT = {0.5: 1, 1.0: 2, 2.0: 4, 4.0: 5}  # hits of 5 members at each depth: overlapping


def _table(path: Path, signals: tuple[str, ...] = ("sensor_a",)) -> Path:
    """A features table: 20 healthy rows (fm4 1..20, at two speeds) and 5 cracked rows
    at each depth of HITS_AT, their first HITS_AT[d] far above every healthy value."""
    rows = [{"crack_depth_mm": 0.0, "speed_rpm": 600 + 600 * (i % 2), "fm4": float(i + 1),
             "na4": 3.0} for i in range(20)]
    for d, k in HITS_AT.items():
        rows += [{"crack_depth_mm": d, "speed_rpm": 600 + 600 * (j % 2),
                  "fm4": 50.0 if j < k else 2.0, "na4": 3.0} for j in range(5)]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["signal", *rows[0]])
        w.writeheader()
        for s in signals:
            for r in rows:
                w.writerow({"signal": s, **r})
    return path


def test_the_command_prints_and_writes_the_fit_of_the_hits(tmp_path, capsys):
    src = _table(tmp_path / "f.csv")
    out = tmp_path / "pod.json"
    assert main(["pod", str(src), "--size", "crack_depth_mm", "--indicators", "fm4,na4",
                 "--out", str(out), "--plot", str(tmp_path / "pod.png")]) == 0
    printed = capsys.readouterr().out
    sizes = [d for d, k in HITS_AT.items() for _ in range(5)]
    hits = [1.0 if j < k else 0.0 for k in HITS_AT.values() for j in range(5)]
    want = pod.summary(sizes, hits)
    table = json.loads(out.read_text())
    fm4 = table["indicators"]["fm4"]
    assert fm4["threshold"] == pytest.approx(19.05) and fm4["false_alarms"] == 1
    assert fm4["groups"]["all"]["a90"] == pytest.approx(want["a90"])
    assert f"| fm4 | all | 19.05 | 1/20 | 12/20 | {want['text']['a50']} |" in printed
    assert "| na4 | all |" in printed and "not reached" in printed  # na4 never moves
    assert (tmp_path / "pod.png").stat().st_size > 0


def test_the_command_baseline_per_group(tmp_path, capsys):
    src = _table(tmp_path / "f.csv")
    assert main(["pod", str(src), "--size", "crack_depth_mm", "--indicators", "fm4",
                 "--baseline", "speed_rpm", "--out", str(tmp_path / "p.json")]) == 0
    fm4 = json.loads((tmp_path / "p.json").read_text())["indicators"]["fm4"]
    # each value over its speed's healthy median (10 and 11): the threshold is a ratio
    assert 1.5 < fm4["threshold"] < 2.0


@pytest.mark.parametrize(("extra", "signals", "message"), [
    (["--indicators", "fm5"], ("a",), "indicator 'fm5' is not a column"),
    (["--indicators", "fm4", "--size", "depth"], ("a",), "--size 'depth' is not a column"),
    (["--indicators", "fm4", "--by", "model"], ("a",), "--by 'model' is not a column"),
    (["--indicators", "fm4"], ("a", "b"), "choose one with --signal"),
    (["--indicators", "fm4", "--signal", "c"], ("a", "b"), "--signal 'c' is not in"),
])
def test_the_command_refuses_in_one_line(tmp_path, capsys, extra, signals, message):
    src = _table(tmp_path / "f.csv", signals)
    args = ["pod", str(src), "--size", "crack_depth_mm", *extra]
    if "--size" in extra:
        args = ["pod", str(src), *extra]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_the_command_refuses_a_table_without_healthy_rows(tmp_path, capsys):
    src = tmp_path / "f.csv"
    src.write_text("signal,crack_depth_mm,fm4\na,1.0,3.0\na,2.0,4.0\n")
    assert main(["pod", str(src), "--size", "crack_depth_mm", "--indicators", "fm4"]) == 2
    assert "no healthy rows" in capsys.readouterr().err


# ---- the indicator and the page ---------------------------------------------------------
def test_residual_kurtosis_is_the_kurtosis_of_the_tsa_residual():
    from gear_vib_node.dsp import indicators as ind

    per, revs, z = 256, 8, 19
    angle = np.arange(per * revs + 1) * 2.0 * np.pi / per
    rng = np.random.default_rng(0)
    x = np.sin(z * angle) + 0.1 * rng.standard_normal(angle.size)
    x[::per] += 3.0  # one event per revolution
    out = ind.condition_indicators(x, angle, z)
    tsa = ind.synchronous_average(x, angle)
    assert out["residual_kurtosis"] == pytest.approx(
        ind.kurtosis(ind.residual_signal(tsa, z)))
    assert out["residual_kurtosis"] > 10.0  # the event stands out


def test_the_page_holds_the_pod_section_and_the_command():
    from gear_vib_node.pages.markers import markers
    from gear_vib_node.studies.pod import COMMAND, PAGE, table

    page = (ROOT / "docs" / "DIAGNOSTICS.md").read_text()
    assert "## Probability of detection" in page and "gear-vib pod" in page
    begin, end = markers(PAGE)
    generated = page.split(begin, 1)[1].split(end, 1)[0].strip()
    assert COMMAND in generated
    results = json.loads((ROOT / "docs" / "figures" / "pod" / "results.json").read_text())
    assert generated == table(results), "DIAGNOSTICS.md's POD table is stale: run make pod"
    for name in ("fm4", "na4", "residual_kurtosis", "sideband_energy_ratio"):
        for model in ("fillet", "tian", "chen_shao"):
            assert f"| {name} | {model} |" in generated
    assert (ROOT / "docs" / "figures" / "pod" / "pod.png").exists()
