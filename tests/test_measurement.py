"""The measurement chain (measurement/): housing path, accelerometer, anti-alias filter,
ADC and noise, held to the figures a DAQ's data sheet would state."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.measurement.acquisition import Adc, Daq
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.measurement.sensor import G
from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.model.slots import N_STATE
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.runtime.health import Errors, Reporter
from gear_vib_node.runtime.pipeline import LiveParams, Pipeline

FS = 51200.0
RATE = FS / 2
IDEAL = {"sensor.mounted_resonance_hz": 0.0, "sensor.highpass_hz": 0.0,
         "sensor.noise_ug_per_rthz": 0.0, "daq.bits": 32, "sensor.range_g": 1e5,
         "daq.full_scale_range_v": 1000.0, "housing.coupling": 0.0}


def _chain(**overrides) -> SensorChain:
    changes = {**IDEAL, **{k.replace("__", "."): v for k, v in overrides.items()}}
    return SensorChain(Params.resolve(overrides=changes))


def _feed(chain: SensorChain, states: np.ndarray, values: np.ndarray, chunk: int = 2560
          ) -> np.ndarray:
    """Run the rows through the chain in chunks; the sensor table."""
    out = [chain.process(i, states[i:i + chunk], values[i:i + chunk]).table
           for i in range(0, states.shape[0], chunk)]
    return np.vstack(out)


def _force_rows(force: np.ndarray, chain: SensorChain, body: int = 0, axis: int = 1
                ) -> np.ndarray:
    """State rows whose support of ``body`` passes ``force`` (N) along ``axis``: the
    displacement force / k, no velocity."""
    states = np.zeros((force.size, N_STATE))
    states[:, 3 * body + axis] = force / chain.housing.k[axis]
    return states


def _values(n: int, **channels: np.ndarray) -> np.ndarray:
    values = np.zeros((n, len(OUTPUTS)))
    for name, column in channels.items():
        values[:, OUTPUTS.index(name)] = column
    return values


def test_bearing_force_to_sensor_has_the_configured_modes():
    """A broadband force on the pinion's bearing: the transfer function to the sensor on
    it (Welch, H1 = S_Fy / S_FF) peaks at each mode's frequency within 2 % with the
    configured gain within 5 %, and follows the modes' accelerance across the band."""
    chain = _chain(sensor__locations="pinion_bearing.y")
    rng = np.random.default_rng(1)
    n = int(40 * FS)
    # band-limited below the pass band's top, so the decimated force does not alias
    force = signal.sosfilt(signal.ellip(10, 0.01, 100, 0.36 * RATE, output="sos", fs=FS),
                           100.0 * rng.standard_normal(n))
    table = _feed(chain, _force_rows(force, chain), _values(n))
    k = np.rint(table[:, 0] * FS).astype(int)
    f, s_ff = signal.welch(force[k], RATE, nperseg=16384)
    _, s_fy = signal.csd(force[k], table[:, 1], RATE, nperseg=16384)
    h = np.abs(s_fy / s_ff)
    band = (f > 200) & (f < 0.34 * RATE)
    expected = np.abs(chain.housing.response(f[band]))
    assert np.allclose(h[band], expected, rtol=0.05)
    for mode in chain.housing.modes:
        near = band & (np.abs(f - mode.hz) < 0.2 * mode.hz)
        peak = np.argmax(np.where(near, h, 0.0))
        assert abs(f[peak] - mode.hz) < 0.02 * mode.hz
        assert abs(h[peak] - mode.gain) < 0.05 * mode.gain


def test_noise_floor_equals_the_configured_density():
    """No force: the output is the sensor's noise, and its Welch density equals
    sensor.noise_ug_per_rthz within 10 % across the pass band, on each sensor."""
    chain = _chain(sensor__locations="pinion_bearing.y,gear_bearing.z",
                   sensor__noise_ug_per_rthz="5,20", sensor__highpass_hz=0.5,
                   sensor__mounted_resonance_hz=28000, daq__bits=24,
                   daq__full_scale_range_v=10.0, sensor__range_g=50)
    n = int(20 * FS)
    table = _feed(chain, np.zeros((n, N_STATE)), _values(n))
    f, psd = signal.welch(table[:, 1:], RATE, nperseg=4096, axis=0)
    band = (f > 20) & (f <= 0.4 * RATE)
    for col, density_ug in enumerate((5.0, 20.0)):
        expected = (density_ug * 1e-6 * G) ** 2  # (m/s^2)^2 / Hz
        # averaged over 50-bin bands: the estimate's own scatter is then about 3 %
        blocks = psd[band, col][: band.sum() // 50 * 50].reshape(-1, 50).mean(axis=1)
        assert np.all(np.abs(blocks / expected - 1.0) < 0.10), blocks / expected
    assert not np.array_equal(table[:, 1] / 5.0, table[:, 2] / 20.0)  # two streams


def test_quantisation_step_is_full_scale_over_two_to_the_bits():
    adc = Adc(bits=12, full_scale_range_v=10.0)
    ramp = np.linspace(-4.0, 4.0, 100001)
    q, clipped = adc.convert(ramp)
    steps = np.unique(np.round(np.diff(np.unique(q)), 12))
    assert clipped == 0 and steps.size == 1
    assert steps[0] == pytest.approx(10.0 / 2**12, rel=1e-9)
    assert np.max(np.abs(q - ramp)) <= 0.5 * adc.lsb + 1e-12


def test_beyond_the_range_is_clipped_and_counted():
    """A body acceleration of 80 g on a 50 g sensor saturates at 50 g (counted at the
    sensor); with a 5 V ADC behind a 100 mV/g sensor and a 60 g range, 55 g clips at the
    ADC (counted there)."""
    n = 5120
    tone = 80 * G * np.sin(2 * np.pi * 100 * np.arange(n) / FS)
    chain = _chain(sensor__locations="pinion.y", sensor__range_g=50)
    table = _feed(chain, np.zeros((n, N_STATE)), _values(n, acc_y1=tone))
    assert np.max(np.abs(table[:, 1])) <= 50 * G * 1.01  # the filter rings a little
    assert chain.clipped_sensor[0] == np.count_nonzero(np.abs(tone) > 50 * G)
    chain = _chain(sensor__locations="pinion.y", sensor__range_g=60, daq__bits=16,
                   daq__full_scale_range_v=10.0)
    table = _feed(chain, np.zeros((n, N_STATE)), _values(n, acc_y1=tone * 55 / 80))
    assert chain.clipped_sensor[0] == 0 and chain.clipped_adc[0] > 0
    assert np.max(np.abs(table[:, 1])) <= 5.0 / 0.1 * G * 1.0001  # 5 V at 0.1 V/g


def test_clipping_reaches_diagnostics():
    """A sensor that clips turns /diagnostics to WARN, with its count."""
    params = Params.resolve(overrides={"sensor.range_g": 0.001, "output.chunk_s": 0.02})
    sim = Simulation(params)
    pipeline = Pipeline(sim, LiveParams(params), lambda batch: None, lambda text: None)
    reporter = Reporter(pipeline, Errors(), None)
    pipeline.publish(sim.run_samples(params.samples_per_chunk))
    pipeline.publish(sim.run_samples(params.samples_per_chunk))
    report = reporter.report()
    assert report.level == "WARN" and "clipped" in report.message
    assert int(report.values["clipped_pinion_bearing_y_sensor"]) > 0
    assert report.values["clipped_pinion_bearing_y_adc"] == "0"


def _tone_out(freq: float, n: int = 65536) -> tuple[np.ndarray, np.ndarray]:
    """(input at the sensor's sample times, output) of a unit tone at freq (Hz) fed to
    the anti-alias decimator in 4 pieces."""
    daq = Daq(step=2)
    x = np.sin(2 * np.pi * freq * np.arange(n) / FS)
    parts = [daq.decimate(i, x[i:i + n // 4]) for i in range(0, n, n // 4)]
    first = parts[0][0]
    y = np.concatenate([p[1] for p in parts])
    return x[2 * (first + np.arange(y.size))], y


@pytest.mark.parametrize("ratio", [0.5, 0.52, 0.6, 0.8, 0.99])
def test_a_tone_above_the_output_nyquist_comes_out_80_db_down(ratio):
    _, y = _tone_out(ratio * RATE + 1.0)
    assert np.sqrt(np.mean(y[200:] ** 2)) < 10 ** (-80 / 20) / np.sqrt(2)


@pytest.mark.parametrize("ratio", [0.01, 0.1, 0.2, 0.3, 0.35, 0.4])
def test_the_pass_band_is_flat_to_a_tenth_of_a_db(ratio):
    x, y = _tone_out(ratio * RATE)
    gain_db = 20 * np.log10(np.sqrt(np.mean(y[200:] ** 2) / np.mean(x[200:] ** 2)))
    assert abs(gain_db) < 0.1
    assert np.max(np.abs(y[200:] - x[200:])) < 0.02  # the delay is removed: in phase


def _simulate(tmp_path, name: str, *sets: str) -> dict[str, np.ndarray]:
    out = tmp_path / f"{name}.npz"
    cmd = [sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.4",
           "--out", str(out), "--set", "sensor.noise_ug_per_rthz=50"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    with np.load(out) as data:
        return {k: data[k] for k in data.files if k.startswith("sensor_") and data[k].ndim}


def test_sensor_output_is_the_same_however_the_run_is_cut(tmp_path):
    """Chunks of 0.01 s and of 0.2 s give the same sensor samples, noise included, bit
    for bit; the time column is every second output sample."""
    fine = _simulate(tmp_path, "fine", "output.chunk_s=0.01")
    coarse = _simulate(tmp_path, "coarse", "output.chunk_s=0.2")
    assert set(fine) == {"sensor_t", "sensor_pinion_bearing_y", "sensor_gear_bearing_y"}
    assert fine["sensor_t"].size == coarse["sensor_t"].size > 0.39 * RATE
    for key in fine:
        assert np.array_equal(fine[key], coarse[key]), key
    assert np.allclose(np.diff(fine["sensor_t"]), 1 / RATE, rtol=0, atol=1e-12)


def test_an_offline_run_has_a_sensor_sample_up_to_its_last_model_sample(tmp_path):
    """The anti-alias window reaches 58 internal samples past a sensor sample: a run is
    simulated that much past its end, so its sensor has duration x rate rows (10211 of
    10240 for 0.4 s before), up to the last model sample, in the npz and the MCAP alike;
    they are the first rows of a longer run's, and the model's channels end where they
    did."""
    from gear_vib_node.recording.reader import load
    from gear_vib_node.runtime.offline import run_offline
    from gear_vib_node.runtime.outlets import McapOutlet, NpzOutlet

    params = Params.resolve(overrides={"model.fractal": False, "output.chunk_s": 0.03})
    files = {}
    for name, duration in (("short", 0.1), ("long", 0.15)):
        npz, mcap = tmp_path / f"{name}.npz", tmp_path / f"{name}.mcap"
        run_offline(params, duration, [NpzOutlet(npz), McapOutlet(mcap, params)], 0.01)
        with np.load(npz) as z:
            files[name] = {k: z[k] for k in ("t", "sensor_t", "sensor_pinion_bearing_y")}
        files[name]["mcap"] = load(mcap).topics["/sensor"]
    short, long = files["short"], files["long"]
    assert short["t"].size == 5120 and short["sensor_t"].size == 2560  # 0.1 s x 25.6 kHz
    assert short["sensor_t"][-1] == short["t"][-1]  # the run's last sample is even
    assert np.array_equal(short["mcap"]["t"], short["sensor_t"])
    assert np.array_equal(short["mcap"]["pinion_bearing_y"], short["sensor_pinion_bearing_y"])
    n = short["sensor_t"].size
    assert np.array_equal(long["sensor_pinion_bearing_y"][:n], short["sensor_pinion_bearing_y"])
    assert np.array_equal(long["t"][:short["t"].size], short["t"])
    assert SensorChain(params).lookahead_samples == 58


def test_sensor_keys_are_checked_by_name():
    with pytest.raises(ParamError, match="sensor.range_g: 3 values for 2 sensors"):
        Params.resolve(overrides={"sensor.range_g": "10,20,30"})
    with pytest.raises(ParamError, match="pinion.y given twice"):
        Params.resolve(overrides={"sensor.locations": "pinion.y,pinion.y"})
    with pytest.raises(ParamError, match="housing.mode_hz, housing.mode_damping"):
        Params.resolve(overrides={"housing.mode_hz": "1000,2000"})
    with pytest.raises(ParamError, match="sensor.locations: 'casing.y' is not allowed"):
        Params.resolve(overrides={"sensor.locations": "casing.y"})
    assert SensorChain.of(Params.resolve(overrides={"sensor.locations": ""})) is None


def test_volts_and_acceleration_agree():
    """sensor.output both: the volts column is the acceleration times the sensitivity."""
    chain = _chain(sensor__locations="gear.x", sensor__output="both",
                   sensor__sensitivity_mv_per_g=10.0)
    n = 4096
    table = _feed(chain, np.zeros((n, N_STATE)),
                  _values(n, acc_x2=np.sin(2 * np.pi * 500 * np.arange(n) / FS)))
    assert chain.names == ["t", "gear_x", "gear_x_v"]
    assert np.allclose(table[:, 2], table[:, 1] * 0.010 / G, rtol=1e-12, atol=0)


@pytest.mark.parametrize("rate, step", [(1.0, 2), (500.0, 2), (51200.0, 64), (1e6, 2)])
def test_every_rate_in_range_gives_finite_sensor_samples(rate, step):
    """The ends of output.sample_rate_hz and sensor.decimation: modes and the resonance
    above the internal Nyquist frequency, a high-pass above the band; the chain stays
    stable and finite, and its samples lie on the sensor's grid."""
    chain = SensorChain(Params.resolve(overrides={
        "output.sample_rate_hz": rate, "sensor.decimation": step,
        "sensor.locations": "pinion_bearing.y,gear.z", "sensor.highpass_hz": 1000.0}))
    n = max(4 * chain._daq[0].taps.size, 4096)
    rng = np.random.default_rng(3)
    states = 1e-6 * rng.standard_normal((n, N_STATE))
    table = _feed(chain, states, _values(n, acc_z2=rng.standard_normal(n)), chunk=1000)
    assert table.shape[0] > 0 and np.all(np.isfinite(table))
    assert np.allclose(table[:, 0] * rate / step, np.round(table[:, 0] * rate / step))
    assert np.max(np.abs(table[:, 1:])) < 1e3
