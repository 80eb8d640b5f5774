"""Pacing deadlines and spectrum scaling, without ROS."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from gear_vib_node.dsp.spectra import SpectrumBuffer, amplitude_spectrum
from gear_vib_node.runtime.pacing import Pacer, PacingStats


def test_deadlines_come_from_one_anchor():
    p = Pacer(2.0, clock=lambda: 100.0)
    p.anchor(sim_time=1.0, now=100.0)
    # chunk k ends at 1 + 0.05 k; due at 100 + 0.025 k, however late earlier ones were
    for k in range(1, 1000, 97):
        assert p.deadline(1.0 + 0.05 * k) == pytest.approx(100.0 + 0.025 * k, abs=1e-9)


def test_factor_change_reanchors_without_a_jump():
    p = Pacer(1.0)
    p.anchor(0.0, now=10.0)
    assert p.deadline(2.0) == pytest.approx(12.0)
    p.set_factor(4.0, sim_time=2.0, now=12.0)
    assert p.deadline(2.0) == pytest.approx(12.0)
    assert p.deadline(6.0) == pytest.approx(13.0)
    p.set_factor(0.0, sim_time=6.0, now=13.0)
    assert p.deadline(100.0) is None


def test_a_stall_keeps_the_schedule_sustained_saturation_reanchors():
    """One saturated chunk (the machine paused for longer than a chunk) must not shift
    the stream for good: later chunks stay due on the original schedule. Several in a row
    mean the factor is beyond the machine: the schedule moves to each such chunk."""
    from gear_vib_node.runtime.pacing import SUSTAINED_SATURATION

    p = Pacer(1.0)
    p.anchor(0.0, now=10.0)
    assert not p.saturated(True, 0.05, now=10.2)  # a 150 ms stall
    assert not p.saturated(False, 0.10, now=10.2)
    assert p.deadline(1.0) == pytest.approx(11.0)
    for k in range(1, SUSTAINED_SATURATION):
        assert not p.saturated(True, 0.10 + 0.05 * k, now=10.3 + 0.1 * k)
    assert p.deadline(1.0) == pytest.approx(11.0)
    now = 10.3 + 0.1 * SUSTAINED_SATURATION
    assert p.saturated(True, 0.5, now=now)
    assert p.deadline(0.5) == pytest.approx(now)
    assert p.saturated(True, 0.55, now=now + 0.1)  # still behind: keeps re-anchoring
    assert not p.saturated(False, 0.6, now=now + 0.15)
    assert p.deadline(0.6) == pytest.approx(now + 0.15)


def test_wait_returns_early_on_stop():
    p = Pacer(1.0)
    stop = threading.Event()
    stop.set()
    assert p.wait_until(p.clock() + 10.0, stop) is False


def test_stats_count_overruns_and_jitter():
    s = PacingStats(history=5)
    for i in range(10):
        s.record(lateness_s=i * 1e-3, compute_s=0.002 + 1e-4 * i, ready_late=i >= 7,
                 saturated=i == 9)
    assert s.chunks == 10 and s.overruns == 2 and s.saturated == 1
    p50, p99 = s.jitter_ms()  # only the newest 5 kept: 5..9 ms
    assert p50 == pytest.approx(7.0) and 8.9 < p99 <= 9.0
    last3 = s.window(since_chunks=7)
    assert last3.chunks == 3 and last3.compute_ms_max == pytest.approx(2.9)
    assert last3.compute_ms_mean == pytest.approx(2.8)
    assert last3.lateness_ms_max == pytest.approx(9.0)
    # reading resets nothing: two readers with their own marks see the same figures
    assert s.window(since_chunks=7) == last3
    assert s.window(since_chunks=10).chunks == 0


@pytest.mark.parametrize("n", [4096, 8191])
def test_sinusoid_amplitude_is_its_peak(n):
    fs = 51200.0
    k = 300
    f0 = k * fs / n
    t = np.arange(n) / fs
    x = np.column_stack([2.5 * np.sin(2 * np.pi * f0 * t) + 7.0,
                         0.1 * np.cos(2 * np.pi * 2 * f0 * t)])
    f, amp = amplitude_spectrum(x, fs)
    assert f[1] == pytest.approx(fs / n)
    assert np.argmax(amp[:, 0]) == k and amp[k, 0] == pytest.approx(2.5, rel=2e-3)
    assert amp[2 * k, 1] == pytest.approx(0.1, rel=2e-3)
    assert amp[0, 0] < 1e-6  # the mean (7.0) is removed


def test_ring_buffer_keeps_the_newest_window_in_order():
    buf = SpectrumBuffer(8, 1, 1.0)
    assert not buf.ready
    for start in range(0, 30, 7):
        buf.push(np.arange(start, start + 7, dtype=float)[:, None])
    assert buf.ready
    assert np.array_equal(buf.window()[:, 0], np.arange(27, 35, dtype=float))


def _os_thread_name(thread: threading.Thread) -> str:
    """The name the OS shows for one of this process's threads (/proc: Linux)."""
    from pathlib import Path

    return Path(f"/proc/self/task/{thread.native_id}/comm").read_text().strip()


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"),
                    reason="thread names are read from /proc")
def test_the_pipeline_and_the_recorder_threads_carry_their_names_in_the_os(tmp_path):
    """top -H and ps -L tell the solver's thread from the publisher and the recorder: each
    names itself as it starts."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.config.runmeta import RunMeta
    from gear_vib_node.host.threads import COMPUTE_THREAD, PUBLISH_THREAD
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.recording.writer import (
        RECORDER_THREAD,
        BackgroundRecorder,
        McapRecorder,
        RecordOptions,
    )
    from gear_vib_node.runtime.outlets import topic_qos
    from gear_vib_node.runtime.pipeline import LiveParams, Pipeline

    params = Params.resolve(overrides={"realtime.factor": 0.0, "output.chunk_s": 0.01})
    recorder = BackgroundRecorder(McapRecorder(tmp_path / "x.mcap", RecordOptions.of(params),
                                               RunMeta.of(params, 0, ""),
                                               topic_qos(params, "/")))
    written = threading.Event()

    def emit(batch):
        recorder.write_batch(batch)
        written.set()

    pipeline = Pipeline(Simulation(params), LiveParams(params), emit, lambda text: None)
    pipeline.start()
    try:
        assert written.wait(60)
        compute, publish = pipeline._threads
        names = [_os_thread_name(t) for t in (compute, publish, recorder._thread)]
    finally:
        pipeline.request_stop()
        assert pipeline.join(30)
        recorder.close()
    assert names == [COMPUTE_THREAD, PUBLISH_THREAD, RECORDER_THREAD]


def test_ring_spectrum_reads_the_window_in_time_order_and_keeps_a_large_mean_out():
    """The buffer's spectrum (compiled, read from the ring at its head) is the spectrum of
    its time-ordered window; a channel whose mean is 1e5 times its fluctuation (as the
    centre distance's is) keeps its fluctuation's spectrum to 1e-12 of its peak."""
    import math

    fs, n = 1000.0, 512
    rng = np.random.default_rng(7)
    buf = SpectrumBuffer(n, 2, fs)
    for size in (300, 211, 97):  # the head ends inside the ring, not at 0
        rows = rng.standard_normal((size, 2)) * 1e-6
        rows[:, 1] += 0.0886
        buf.push(rows)
    assert buf._head != 0
    rows = buf.spectrum()
    f, amp = amplitude_spectrum(buf.window(), fs)
    assert np.array_equal(rows[:, 0], f)
    assert np.allclose(rows[:, 1:], amp, rtol=1e-12, atol=0.0)
    window = buf.window()[:, 1]
    hann = np.hanning(n + 2)[1:-1]
    exact = np.abs(np.fft.rfft((window - math.fsum(window) / n) * hann)) * 2.0 / hann.sum()
    exact[0] *= 0.5
    exact[-1] *= 0.5
    assert np.max(np.abs(rows[:, 2] - exact)) < 1e-12 * exact.max()
    shifted = SpectrumBuffer(n, 2, fs)  # the same window pushed whole: head 0
    shifted.push(buf.window())
    assert np.allclose(shifted.spectrum(), rows, rtol=1e-12, atol=0.0)
