"""Gear condition indicators: the known values of the statistics, of the TSA and the signals
Lebold names, and of FM0, FM4, M6A, M8A, NA4, the energy ratio and the sideband energy
ratio; the one entry point's keys and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_vib_node.dsp import indicators as ind

Z = 23  # pinion teeth: the mesh order on the pinion's shaft
PER_REV = 512


def _angle(revs: int, per_rev: int = PER_REV) -> np.ndarray:
    """A constant-speed unwrapped angle (rad) over ``revs`` whole revolutions, sampled
    ``per_rev`` times per revolution (both ends included)."""
    return 2.0 * np.pi * np.arange(revs * per_rev + 1) / per_rev


def _one_rev(per_rev: int = PER_REV) -> np.ndarray:
    return 2.0 * np.pi * np.arange(per_rev) / per_rev


def _locked(theta: np.ndarray) -> np.ndarray:
    """Shaft orders 1, 2, the mesh order and its 2nd harmonic, and their first sidebands:
    all that a healthy gear, locked to its shaft, makes."""
    return (0.3 * np.cos(theta + 0.4) + 0.1 * np.sin(2 * theta)
            + np.cos(Z * theta) + 0.4 * np.cos(2 * Z * theta + 1.0)
            + 0.05 * np.cos((Z - 1) * theta) + 0.04 * np.sin((Z + 1) * theta)
            + 0.03 * np.cos((2 * Z + 1) * theta - 0.3))


def _pulse(per_rev: int, at: int, width: int, height: float) -> np.ndarray:
    """One local event per revolution: a Hann pulse of ``width`` samples."""
    out = np.zeros(per_rev)
    out[at:at + width] = height * np.hanning(width)
    return out


# --- statistics ---------------------------------------------------------------------------

def test_a_sine_over_whole_periods_has_kurtosis_1_5_crest_sqrt2_and_rms_a_over_sqrt2():
    a = 3.0
    x = a * np.sin(2 * np.pi * 7 * np.arange(7000) / 7000)
    assert ind.kurtosis(x) == pytest.approx(1.5, abs=1e-3)
    assert ind.rms(x) == pytest.approx(a / math.sqrt(2), rel=1e-9)
    assert ind.crest_factor(x) == pytest.approx(math.sqrt(2), rel=1e-9)
    assert ind.peak(x) == pytest.approx(a, rel=1e-12)
    assert ind.peak_to_peak(x) == pytest.approx(2 * a, rel=1e-12)
    assert abs(ind.skewness(x)) < 1e-9


def test_gaussian_noise_has_kurtosis_3_and_no_skew_an_exponential_sample_skewness_2():
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 2.0, 200_000)
    assert ind.kurtosis(noise) == pytest.approx(3.0, abs=0.1)  # not the excess (0)
    assert abs(ind.skewness(noise)) < 0.03
    assert ind.skewness(rng.exponential(1.0, 200_000)) == pytest.approx(2.0, abs=0.15)


def test_a_constant_has_no_shape():
    assert math.isnan(ind.kurtosis(np.ones(100)))
    assert math.isnan(ind.crest_factor(np.zeros(100)))


# --- TSA and the signals of one revolution ------------------------------------------------

def test_the_tsa_keeps_the_locked_signal_and_its_noise_falls_as_one_over_sqrt_n():
    rng = np.random.default_rng(2)
    sigma = 0.5
    clean = _locked(_one_rev())
    left = {}
    for n in (16, 64):
        theta = _angle(n)
        assert np.max(np.abs(ind.synchronous_average(_locked(theta), theta) - clean)) < 1e-9
        x = _locked(theta) + rng.normal(0.0, sigma, theta.size)
        left[n] = ind.rms(ind.synchronous_average(x, theta) - clean)
        assert left[n] == pytest.approx(sigma / math.sqrt(n), rel=0.15)
    assert left[16] / left[64] == pytest.approx(2.0, rel=0.2)


def test_difference_regular_and_residual_signals_split_the_tsa_as_lebold_defines_them():
    theta = _one_rev()
    regular = (0.3 * np.cos(theta + 0.4) + 0.1 * np.sin(2 * theta)
               + np.cos(Z * theta) + 0.4 * np.cos(2 * Z * theta + 1.0))
    bands = _locked(theta) - regular
    other = 0.02 * np.cos(7 * theta)  # neither meshing, nor shaft, nor a first sideband
    tsa = _locked(theta) + other + 0.7  # and an offset, which no signal keeps
    assert np.max(np.abs(ind.regular_signal(tsa, Z) - regular)) < 1e-12
    assert np.max(np.abs(ind.difference_signal(tsa, Z) - other)) < 1e-12
    assert np.max(np.abs(ind.residual_signal(tsa, Z) - (bands + other))) < 1e-12
    # the older residual drops the sidebands but keeps the shaft orders
    shaft = 0.3 * np.cos(theta + 0.4) + 0.1 * np.sin(2 * theta)
    assert np.max(np.abs(ind.residual(tsa, Z) - (shaft + other))) < 1e-12


def test_the_difference_signal_of_healthy_meshing_is_zero_and_a_local_impulse_raises_fm4():
    per = 4096
    theta = _one_rev(per)
    healthy = _locked(theta)
    assert np.max(np.abs(ind.difference_signal(healthy, Z))) < 1e-12
    noise = np.random.default_rng(3).normal(0.0, 0.05, per)
    assert ind.fm4(ind.difference_signal(healthy + noise, Z)) == pytest.approx(3.0, abs=0.3)
    faulty = healthy + noise + _pulse(per, 1000, 24, 1.0)
    assert ind.fm4(ind.difference_signal(faulty, Z)) > 10.0


# --- FM0, FM4, M6A, M8A, energy ratio, SER ------------------------------------------------

def test_fm4_m6a_m8a_of_gaussian_noise_are_the_normal_moments_3_15_105():
    rng = np.random.default_rng(4)
    tsa = rng.normal(0.0, 1.0, (4, 2**17)).mean(axis=0)  # a noise TSA is Gaussian noise
    d = ind.difference_signal(tsa, Z)
    assert ind.fm4(d) == pytest.approx(3.0, abs=0.1)
    assert ind.m6a(d) == pytest.approx(15.0, abs=1.5)
    assert ind.m8a(d) == pytest.approx(105.0, abs=20.0)


def test_fm0_of_a_pure_mesh_tone_is_its_peak_to_peak_over_its_amplitude_2():
    theta = _one_rev()
    assert ind.fm0(2.5 * np.cos(Z * theta + 0.3), Z) == pytest.approx(2.0, rel=1e-3)
    # a shaft order adds to the peak-to-peak, not to the mesh amplitudes
    tsa = 2.5 * np.cos(Z * theta) + 0.5 * np.cos(theta)
    assert ind.fm0(tsa, Z) == pytest.approx(ind.peak_to_peak(tsa) / 2.5, rel=1e-9)


def test_energy_ratio_is_the_difference_rms_over_the_regular_rms():
    theta = _one_rev()
    regular = 1.0 * np.cos(Z * theta) + 0.5 * np.cos(2 * Z * theta) + 0.2 * np.cos(theta)
    tsa = regular + 0.3 * np.cos((Z + 1) * theta) + 0.1 * np.cos(5 * theta)
    expected = 0.1 / math.sqrt(1.0 + 0.25 + 0.04)  # the sideband is in neither
    assert ind.energy_ratio(tsa, Z) == pytest.approx(expected, rel=1e-9)


def test_sideband_energy_ratio_sums_six_sidebands_each_side_over_the_mesh():
    theta = _angle(8)
    x = np.cos(Z * theta) + 0.3 * np.cos(theta)
    for k in range(1, 7):
        x = x + 0.05 * np.cos((Z + k) * theta) + 0.05 * np.cos((Z - k) * theta + k)
    x = x + 0.5 * np.cos((Z + 7) * theta)  # the 7th is not counted
    assert ind.sideband_energy_ratio(x, theta, Z) == pytest.approx(0.6, rel=1e-6)
    assert ind.sideband_energy_ratio(x, theta, Z, count=2) == pytest.approx(0.2, rel=1e-6)
    with pytest.raises(ValueError, match="count"):
        ind.sideband_energy_ratio(x, theta, Z, count=Z)


# --- NA4 ----------------------------------------------------------------------------------

def test_na4_of_records_of_equal_noise_is_3_and_an_impulse_in_the_last_raises_it():
    rng = np.random.default_rng(5)
    records = list(rng.normal(0.0, 1.0, (5, 16384)))
    assert np.allclose(ind.na4(records), 3.0, atol=0.3)
    records[-1] = records[-1] + _pulse(16384, 2000, 16, 12.0)
    values = ind.na4(records)
    assert values.shape == (5,)
    assert values[-1] > 4.0 and values[-1] > values[-2] + 1.0


def test_na4_normalises_by_the_running_mean_variance_not_the_records_own():
    rng = np.random.default_rng(6)
    records = list(rng.normal(0.0, 1.0, (4, 16384)))
    records[-1] = 2.0 * records[-1]
    n, m = 16384, 4
    r = records[-1] - records[-1].mean()
    mean_var = sum(np.sum((q - q.mean()) ** 2) for q in records) / m
    by_hand = n * np.sum(r**4) / mean_var**2
    got = ind.na4(records)[-1]
    assert got == pytest.approx(by_hand, rel=1e-12)
    # the doubled record's own kurtosis stays 3; its variance 4 against the mean 7/4 does not
    assert got == pytest.approx(3.0 * (4.0 / (7.0 / 4.0)) ** 2, rel=0.1)
    assert ind.na4(records[:1])[0] == pytest.approx(ind.kurtosis(records[0]), rel=1e-12)


# --- the entry point ----------------------------------------------------------------------

def test_condition_indicators_gives_every_indicator_finite_in_order():
    theta = _angle(16, 1024)
    x = _locked(theta) + np.random.default_rng(7).normal(0.0, 0.1, theta.size)
    out = ind.condition_indicators(x, theta, Z)
    assert list(out) == list(ind.INDICATORS)
    assert all(math.isfinite(v) for v in out.values())
    assert out["revolutions"] == 16
    assert out["fm4"] == pytest.approx(3.0, abs=0.6)  # the TSA's noise is Gaussian
    assert all(unit in ("x", "1") for unit, _ in ind.INDICATORS.values())


def test_condition_indicators_refuses_too_few_revolutions():
    theta = 2.0 * np.pi * np.linspace(0.0, 0.6, 300)
    with pytest.raises(ValueError, match="revolution"):
        ind.condition_indicators(np.sin(Z * theta), theta, Z)
    theta = _angle(3, 256)
    with pytest.raises(ValueError, match="records"):
        ind.condition_indicators(np.sin(Z * theta), theta, Z, records=4)


def test_order_amplitudes_read_the_shafts_1x_and_2x():
    """A signal of 0.3 at once and 0.05 at twice per revolution, under a mesh tone and
    noise: order_1x and order_2x give those amplitudes, whatever their phases."""
    rng = np.random.default_rng(2)
    per_rev, revs = 512, 20
    angle = np.arange(per_rev * revs) * 2 * np.pi / per_rev
    x = (0.3 * np.cos(angle + 0.4) + 0.05 * np.sin(2 * angle - 1.0)
         + np.sin(23 * angle) + rng.normal(0.0, 0.2, angle.size))
    out = ind.condition_indicators(x, angle, 23)
    assert out["order_1x"] == pytest.approx(0.3, rel=0.03)
    assert out["order_2x"] == pytest.approx(0.05, rel=0.15)
    with pytest.raises(ValueError, match="order 0"):
        ind.order_amplitude(np.zeros(64), 0)
