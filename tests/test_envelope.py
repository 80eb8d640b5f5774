"""Envelope analysis (dsp/envelope.py) on signals with known content: the kurtogram's
grid, its kurtosis of noise, tones and impulses, and the squared-envelope spectrum's line
at the rate of impulses that ring a resonance under a strong tone."""

from __future__ import annotations

import numpy as np
import pytest

from gear_vib_node.dsp.envelope import (
    best_band,
    kurtogram,
    kurtogram_bands,
    line_db,
    spectral_kurtosis,
    squared_envelope_spectrum,
)

FS = 51200.0


def test_the_grid_is_antonis_one_third_binary_tree():
    bands = kurtogram_bands(FS, 3)
    levels = sorted({round(level, 3) for level, _, _ in bands})
    assert levels == [0.0, 1.0, 1.585, 2.0, 2.585, 3.0]
    for level in levels:
        row = [(lo, hi) for lv, lo, hi in bands if round(lv, 3) == level]
        assert row[0][0] == 0.0 and row[-1][1] == FS / 2  # each level covers the band
        assert len(row) == round(2**level)


def test_noise_is_zero_a_tone_minus_one():
    rng = np.random.default_rng(0)
    noise = rng.normal(size=1 << 16)
    assert abs(spectral_kurtosis(np.fft.ifft(np.fft.fft(noise) * (np.arange(noise.size)
                                                                    < noise.size // 2)))) < 0.05
    t = np.arange(1 << 14) / FS
    tone = np.exp(2j * np.pi * 1000.0 * t)
    assert spectral_kurtosis(tone) == pytest.approx(-1.0, abs=1e-9)


def _bearing_like(rate_hz: float, seconds: float = 1.0, seed: int = 1) -> np.ndarray:
    """Impulses at ``rate_hz`` (a little jitter, as a slipping cage gives) ringing an
    8 kHz resonance, in noise, under a mesh tone 20 times louder than the impulses' RMS."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    t = np.arange(n) / FS
    x = np.zeros(n)
    ring = np.exp(-np.arange(400) / FS / 3e-4) * np.sin(2 * np.pi * 8000.0 * np.arange(400) / FS)
    period = FS / rate_hz
    for k in range(int(n / period)):
        i = int(k * period + rng.normal(0.0, 0.005 * period))
        if 0 <= i < n - ring.size:
            x[i:i + ring.size] += ring
    impulses_rms = np.sqrt(np.mean(x**2))
    mesh = 20 * impulses_rms * np.sqrt(2) * np.sin(2 * np.pi * 1150.0 * t)
    return x + mesh + rng.normal(0.0, 0.5 * impulses_rms, n)


def test_the_kurtogram_finds_the_ringing_band_and_the_envelope_the_rate():
    rate = 97.3
    x = _bearing_like(rate)
    band = best_band(x, FS, levels=6)
    assert band.lo_hz <= 8000.0 <= band.hi_hz and band.kurtosis > 1.0
    freq, amp = squared_envelope_spectrum(x, FS, band)
    for harmonic in (1, 2, 3):
        db, at = line_db(freq, amp, harmonic * rate)
        assert db > 15.0, (harmonic, db)
        assert at == pytest.approx(harmonic * rate, rel=0.015)


def test_without_impulses_the_envelope_has_no_line():
    rng = np.random.default_rng(4)
    x = rng.normal(size=int(FS)) + 5 * np.sin(2 * np.pi * 1150.0 * np.arange(int(FS)) / FS)
    bands = kurtogram(x, FS, levels=5)
    assert max(b.kurtosis for b in bands if b.hi_hz - b.lo_hz < 2000) < 0.5
    band = max(bands, key=lambda b: b.kurtosis)
    freq, amp = squared_envelope_spectrum(x, FS, band)
    assert line_db(freq, amp, 97.3)[0] < 10.0


def test_the_record_s_ends_are_no_impulse():
    """The FFT takes a record as periodic: where its last sample does not meet its first
    (a tone that does not fit a whole number of periods, a slow drift), that jump is an
    impulse in every band. Noise under such a tone and drift is not impulsive anywhere
    above the tone, and shows no line."""
    rng = np.random.default_rng(5)
    n = int(FS)
    t = np.arange(n) / FS
    x = rng.normal(size=n) + 50 * np.sin(2 * np.pi * 383.3 * t + 0.4) + 30 * t
    bands = [b for b in kurtogram(x, FS, levels=6) if b.lo_hz >= 2000.0]
    assert max(b.kurtosis for b in bands) < 1.0  # 113 from the jump, untapered
    band = best_band(x, FS, min_hz=2000.0)
    freq, amp = squared_envelope_spectrum(x, FS, band)
    assert line_db(freq, amp, 97.3)[0] < 10.0


def test_the_decimated_envelopes_give_the_full_rate_kurtosis():
    """Each band's envelope comes back at four times its width's rate, not the signal's,
    and its kurtosis is taken between the window's ramps: within a few per cent of the
    full rate's there."""
    from gear_vib_node.dsp.envelope import TAPER, band_envelope, tapered

    x = _bearing_like(97.3, 0.5)
    ramp = int(0.5 * TAPER * x.size)
    bands = kurtogram(x, FS, levels=5)
    for b in bands[::4]:
        c = band_envelope(tapered(x), FS, b.lo_hz, b.hi_hz)[ramp:x.size - ramp]
        assert b.kurtosis == pytest.approx(spectral_kurtosis(c), rel=0.05, abs=0.01)
    assert max(b.kurtosis for b in bands) > 1.0  # not only the noise's bands


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="levels"):
        kurtogram_bands(FS, 0)
    with pytest.raises(ValueError, match="finite"):
        kurtogram(np.full(1000, np.nan), FS)


def test_the_signal_ends_do_not_choose_the_band():
    """The FFT's band-pass treats the record as periodic: a record that ends far from where
    it starts (a slow swing cut anywhere) rings every band at both ends. Those two edge
    impulses must not outrank the defect's ringing band."""
    x = _bearing_like(97.3)
    x += np.linspace(0.0, 50.0 * x.std(), x.size)  # a drift: the last sample far from the first
    band = best_band(x, FS, levels=6, min_hz=2000.0)
    assert band.lo_hz <= 8000.0 <= band.hi_hz, band
