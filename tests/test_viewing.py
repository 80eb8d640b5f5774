"""What the viewers get: the summary equals the statistics of its chunk's samples, the
waveform topics give the samples back exactly, the audio within half a count, and the
shipped layouts name only topics of msgs_doc."""

from __future__ import annotations

import numpy as np
import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.contract.audio import pcm_s16
from gear_vib_node.contract.topics import STATISTICS
from gear_vib_node.dsp.statistics import summary_rows
from gear_vib_node.errors import ParamError
from gear_vib_node.recording.reader import array_message, load
from gear_vib_node.runtime.views import summary_channels

WAVES = ["sensor.pinion_bearing_y", "dte.dte_loa", "spectrum.acc_y1"]


@pytest.fixture(scope="module")
def viewed(tmp_path_factory):
    """0.3 s at the defaults with waveforms and audio, through `gear-vib simulate`."""
    from gear_vib_node.cli import main

    out = tmp_path_factory.mktemp("view") / "v.mcap"
    assert main(["simulate", "--duration", "0.3", "--out", str(out), "--quiet",
                 "--set", f"view.waveforms={','.join(WAVES)}",
                 "--set", "view.audio=pinion_bearing_y",
                 "--set", "view.audio_full_scale_ms2=2.0"]) == 0
    return out


def _messages(path, topic):
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return [array_message(topic, m.log_time, m.data)
                for _, _, m in make_reader(fh).iter_messages(topics=[topic])]


def _stats(x: np.ndarray) -> np.ndarray:
    d = x - x.mean(axis=0)
    rms = np.sqrt((x**2).mean(axis=0))
    peak = np.abs(x).max(axis=0)
    m2 = (d**2).mean(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.array([rms, peak, x.max(axis=0) - x.min(axis=0), peak / rms,
                         (d**4).mean(axis=0) / m2**2])


def test_the_summary_is_the_statistics_of_its_chunks_samples(viewed):
    rec = load(viewed)
    chunk = 2560
    sensor = _messages(viewed, "/sensor")
    # six chunks of 2560 model samples; the sensor's seventh message is the run's tail
    # (its last 29 rows, the anti-alias filter's lookahead past the last chunk), which
    # the chunks' summaries do not cover
    assert rec.summary["t"].size == 6 and len(sensor) == 7
    assert sensor[6].columns()["pinion_bearing_y"].size == 29
    assert list(rec.summary["rms"]) == summary_channels(["pinion_bearing_y",
                                                         "gear_bearing_y"])
    for k in range(6):
        for topic, cols in rec.topics.items():
            if topic in ("/tacho", "/sensor"):
                continue
            for name, x in cols.items():
                if name == "t":
                    continue
                want = _stats(x[k * chunk:(k + 1) * chunk, None])[:, 0]
                got = [rec.summary[s][name][k] for s in STATISTICS]
                # 1e-9: the kernel sums in order, numpy pairwise; a channel whose mean
                # dwarfs its spread (the centre distance) shows it in its kurtosis
                np.testing.assert_allclose(got, want, rtol=1e-9, atol=0, equal_nan=True,
                                           err_msg=f"{name}, chunk {k}")
        rows = sensor[k].columns()
        for name in ("pinion_bearing_y", "gear_bearing_y"):
            want = _stats(rows[name][:, None])[:, 0]
            got = [rec.summary[s][name][k] for s in STATISTICS]
            np.testing.assert_allclose(got, want, rtol=1e-9, err_msg=name)
    # a sine's kurtosis is 1.5 and its crest factor sqrt(2): the definitions, not just
    # agreement with the test's own formula
    t = np.arange(4000) / 4000
    sine = np.sin(2 * np.pi * 5 * t)[:, None]
    rms, peak, p2p, crest, kurt = summary_rows(sine)[:, 0]
    assert (rms, crest, kurt, p2p) == pytest.approx((2**-0.5, 2**0.5, 1.5, 2.0), rel=1e-9)
    assert np.isnan(summary_rows(np.ones((10, 1)))[4, 0])  # a constant: no kurtosis


def test_the_waveform_topics_give_the_samples_back_exactly(viewed):
    rec = load(viewed)
    wave = rec.waveforms["/waveform/sensor/pinion_bearing_y"]
    assert wave["unit"] == "m/s^2" and wave["channel"] == "pinion_bearing_y"
    assert np.array_equal(wave["values"], rec.topics["/sensor"]["pinion_bearing_y"])
    assert np.array_equal(rec.waveforms["/waveform/dte/dte_loa"]["values"],
                          rec.topics["/dte"]["dte_loa"])
    assert rec.waveforms["/waveform/dte/dte_loa"]["sizes"].tolist() == [2560] * 6
    spec = rec.waveforms["/waveform/spectrum/acc_y1"]
    assert np.array_equal(spec["values"], rec.spectra["/spectrum"]["acc_y1"].ravel())
    # each waveform message is one column of msgs_doc's layout: what the index plot draws
    for msg in _messages(viewed, "/waveform/sensor/pinion_bearing_y"):
        assert msg.names == ["pinion_bearing_y"] and msg.table.shape[1] == 1


def test_the_audio_is_the_sensor_within_half_a_count(viewed):
    rec = load(viewed)
    audio = rec.audio
    x = rec.topics["/sensor"]["pinion_bearing_y"]
    assert audio["sample_rate_hz"] == 25600 and audio["pcm"].dtype == np.int16
    assert audio["m_s2_per_count"] == pytest.approx(2.0 / 32767)
    assert audio["pcm"].size == x.size
    inside = np.abs(x) < 2.0
    err = np.abs(audio["values"][inside] - x[inside])
    assert err.max() <= 0.5 * audio["m_s2_per_count"] * (1 + 1e-9)
    assert np.all(np.abs(audio["pcm"][~inside]) == 32767)  # clipped at full scale
    assert np.array_equal(audio["t"], rec.waveforms["/waveform/sensor/pinion_bearing_y"]["t"])


def test_an_independent_decoder_reads_the_raw_audio_from_its_schema(viewed):
    """mcap-ros2-support decodes the RawAudio messages from the schema text in the file
    (what Foxglove does), so the schema and the CDR agree."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    rec = load(viewed)
    with open(viewed, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/audio"])]
    assert len(msgs) == 7  # a message per chunk, and the sensor's tail at the run's end
    assert msgs[0].format == "pcm-s16" and msgs[0].sample_rate == 25600
    assert msgs[0].number_of_channels == 1
    pcm = np.concatenate([np.frombuffer(bytes(m.data), "<i2") for m in msgs])
    assert np.array_equal(pcm, rec.audio["pcm"])
    first = msgs[0].timestamp.sec * 10**9 + msgs[0].timestamp.nanosec
    assert first == rec.start_ns + round(rec.topics["/sensor"]["t"][0] * 1e9)


def test_pcm_rounds_and_clips_at_full_scale():
    pcm, clipped = pcm_s16(np.array([0.0, 0.5, -0.5, 1.0, 1.2, -3.0]), 1.0)
    assert pcm.tolist() == [0, 16384, -16384, 32767, 32767, -32767] and clipped == 2


@pytest.mark.parametrize("over, match", [
    ({"view.waveforms": ["dte.acc_y1"]}, r"view.waveforms: 'dte.acc_y1' is not a "
                                         r"topic.channel"),
    ({"view.waveforms": ["sensor.gear_y"]}, r"not a topic.channel"),
    ({"view.waveforms": ["dte.dte_loa", "dte.dte_loa"]}, r"given twice"),
    ({"view.audio": "acc_y1"}, r"view.audio: 'acc_y1' is not a sensor column in m/s\^2; "
                               r"allowed pinion_bearing_y, gear_bearing_y"),
    ({"view.audio": "pinion_bearing_y", "sensor.output": "volts"}, r"allowed \(none"),
])
def test_bad_view_settings_are_refused_by_name(over, match):
    with pytest.raises(ParamError, match=match):
        Params.resolve(overrides=over)


def _layout_topics() -> tuple[set[str], list[str]]:
    """(topics, summary paths) that the shipped layouts name."""
    import json
    import re
    from xml.etree import ElementTree as ET

    from gear_vib_node.viewing.layouts import LAYOUTS

    fox = json.loads((LAYOUTS / "foxglove.json").read_text())
    topics, summary = set(), []
    for panel in fox["configById"].values():
        for p in panel.get("paths", []):
            topics.add(p["value"].split(".", 1)[0])
            summary += [p["value"]] if p["value"].startswith("/summary.") else []
        for key in ("topicPath", "topicToRender", "topic"):
            if key in panel:
                topics.add(panel[key])
    pj = ET.fromstring((LAYOUTS / "plotjuggler.xml").read_text())
    for curve in pj.iter("curve"):
        topic = re.sub(r"/data\[\d+\]$", "", curve.get("name"))
        topics.add(topic)
        summary.append(curve.get("name"))
    return topics, summary


def test_the_shipped_layouts_are_current_and_name_only_documented_topics():
    import json

    from gear_vib_node.contract.topics import load_topics, template_of
    from gear_vib_node.viewing.layouts import (
        LAYOUTS,
        WAVEFORMS,
        foxglove_layout,
        plotjuggler_layout,
    )

    assert json.loads((LAYOUTS / "foxglove.json").read_text()) == foxglove_layout(), \
        "layouts/foxglove.json is stale: run `make layouts`"
    assert (LAYOUTS / "plotjuggler.xml").read_text() == plotjuggler_layout()
    topics, _ = _layout_topics()
    documented = {("/" + n.lstrip("/")) for n in load_topics()}
    for t in topics:
        assert t in documented or template_of(t) in load_topics(), t
    # the waveform topics the Foxglove layout draws are the ones it asks to enable
    waves = {t for t in topics if t.startswith("/waveform/")}
    assert waves == {"/waveform/" + w.replace(".", "/") for w in WAVEFORMS}
    Params.resolve(overrides={"view.waveforms": list(WAVEFORMS)})  # a valid setting


def test_every_summary_index_in_the_layouts_is_its_channel(viewed):
    """Decode a real summary message and check that each index the layouts plot is the
    statistic and channel its label says."""
    import re

    from gear_vib_node.viewing.layouts import TRENDS, summary_index

    msg = _messages(viewed, "/summary")[0]
    rows = msg.rows_label.split(",")
    wanted = {summary_index(s, c): (s, c) for series in TRENDS.values() for s, c in series}
    _, paths = _layout_topics()
    seen = {int(re.search(r"data\[(\d+)\]", p).group(1)) for p in paths}
    assert seen == set(wanted)
    for i, (stat, channel) in wanted.items():
        r, c = divmod(i, len(msg.names))
        assert (rows[r], msg.names[c]) == (stat, channel)


def test_echo_shows_the_summarys_latest_statistics_per_channel(viewed):
    """`gear-vib echo summary`: one line per channel with its five statistics."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    from gear_vib_node.ros.tools import EchoWindow

    with open(viewed, "rb") as fh:
        raw = [m.data for _, _, m in make_reader(fh).iter_messages(topics=["/summary"])]
    win = EchoWindow()
    for data in raw[:2]:
        win.add_array(deserialize_message(data, Float64MultiArray))
    text = win.render("/summary", 1.0)
    lines = text.splitlines()
    assert "2.00 msg/s" in lines[0] and "kurtosis" in lines[1]
    row = next(ln for ln in lines if ln.strip().startswith("pinion_bearing_y[m/s^2]"))
    rec = load(viewed)
    assert float(row.split()[1]) == pytest.approx(rec.summary["rms"]["pinion_bearing_y"][1],
                                                  rel=1e-4)
    assert len(lines) == 2 + 28


def test_messages_nobody_takes_are_left_out_and_a_topic_taken_later_is_unchanged():
    """The node serialises only what a subscriber or the recording takes. While only dte
    and a spectrum waveform are taken, only they (and the condition) are made, the spectrum
    still computed for its waveform; once every topic is taken, every message is the same
    to the byte as from a stream that made them all along: the tachometer's edges, the
    sensor chain and the spectrum's window ran meanwhile."""
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.runtime.pipeline import StreamMessages

    params = Params.resolve(overrides={"view.waveforms": WAVES, "node.publish_clock": True,
                                       "tacho.pulses_per_rev": 5000})
    # 5000 pulses per revolution: an edge between any two samples, so between two chunks
    sim = Simulation(params)
    chunks = [sim.run_samples(params.samples_per_chunk) for _ in range(10)]
    every, some = StreamMessages(params), StreamMessages(params)
    few = {"dte", "waveform/spectrum/acc_y1"}
    seen_spectrum_wave = False
    for i, chunk in enumerate(chunks):
        full = {m.topic: m for m in every.chunk(chunk)}
        if i < 5:
            got = {m.topic: m for m in some.chunk(chunk, lambda t: t in few)}
            assert set(got) <= few | {"condition"} and "dte" in got and "condition" in got
            assert got["dte"].data == full["dte"].data
            if "waveform/spectrum/acc_y1" in got:
                seen_spectrum_wave = True
                assert "spectrum" in full and "spectrum" not in got
                assert got["waveform/spectrum/acc_y1"].data == \
                    full["waveform/spectrum/acc_y1"].data
        else:
            got = {m.topic: m for m in some.chunk(chunk)}
            assert set(got) == set(full)
            for topic, m in full.items():
                assert got[topic].data == m.data and got[topic].time_ns == m.time_ns, topic
    assert seen_spectrum_wave  # the 4th chunk: the first window full, a spectrum due
    assert "tacho_pulses" in full and "sensor" in full and "summary" in full
