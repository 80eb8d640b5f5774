"""What the viewers get besides the streams (ROS-free): the summary of each chunk, one
channel alone as a waveform, and a sensor as sound.

Foxglove's and PlotJuggler's plots draw one value per message over time, or one array
against its index; the streams interleave samples and channels ([sample][channel]), so
neither draws them as waveforms. Three additions (msgs_doc/topics.yaml):

- ``summary`` (on by default, ``view.summary``): per chunk, for every channel of the
  sample streams and the sensor topic, RMS, peak, peak-to-peak, crest factor and
  kurtosis: a trend plot of any of them needs only its index in ``data``;
- ``waveform/<topic>/<channel>`` (``view.waveforms``): one channel of one topic alone,
  an array the array-index plot draws as the chunk's waveform (or a spectrum's curve);
- ``audio`` (``view.audio``): one sensor column as foxglove_msgs/RawAudio, pcm-s16 at the
  sensor rate, for the Audio panel (recorded only: the type is not installed for ROS).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gear_vib_node.contract.audio import pcm_s16
from gear_vib_node.contract.channels import label
from gear_vib_node.contract.topics import STATISTICS, Dim, load_topics, waveform_topic
from gear_vib_node.contract.wire import (
    MULTIARRAY_TYPE,
    RAW_AUDIO_TYPE,
    Serialized,
    encode_multiarray,
    encode_raw_audio,
    time_ns,
)
from gear_vib_node.model.outputs import OUTPUTS

if TYPE_CHECKING:  # the readers import this module: no model, no numba for them
    from gear_vib_node.numerics.simulation import Chunk



def summary_channels(sensor_columns: list[str]) -> list[str]:
    """The summary's columns: every channel of the sample streams in msgs_doc's order,
    then the sensor topic's columns (``t`` excluded)."""
    own = [c for s in load_topics().values() if s.kind == "samples" for c in s.channels
           if c != "t"]
    return [*own, *sensor_columns]


@dataclass(frozen=True)
class Waveform:
    """One entry of view.waveforms: the source topic, its channel and its own topic."""

    source: str
    channel: str

    @property
    def topic(self) -> str:
        return waveform_topic(f"{self.source}.{self.channel}")[0]

    @classmethod
    def parse(cls, entry: str) -> Waveform:
        _, source, channel = waveform_topic(entry)
        return cls(source, channel)


def waveform_bytes(channel: str, column: np.ndarray, rows_label: str = "sample") -> bytes:
    """The CDR of one channel alone: msgs_doc's layout with one column."""
    n = column.size
    return encode_multiarray((Dim(rows_label, n, n), Dim(label([channel]), 1, 1)),
                             column.reshape(n, 1))


class ViewMessages:
    """The summary, waveform and audio messages of one chunk's messages."""

    def __init__(self, params, sensor_columns: list[str], start_ns: int,
                 sensor_rate_hz: float):
        self.start_ns = start_ns
        self.summary = bool(params["view.summary"])
        self.waveforms = [Waveform.parse(e) for e in params["view.waveforms"]]
        self.audio = params["view.audio"]
        self.full_scale = float(params["view.audio_full_scale_ms2"])
        self.sensor_rate = int(round(sensor_rate_hz))
        self.sensor_columns = sensor_columns
        self.channels = summary_channels(sensor_columns)
        # the model's channels as columns of a chunk's values (signals.OUTPUTS)
        self._own = np.array([OUTPUTS.index(c) for c in self.channels[:len(self.channels)
                                                                     - len(sensor_columns)]])
        self._sensor_cols = np.arange(1, 1 + len(sensor_columns))
        self._dims_label = (",".join(STATISTICS), label(self.channels))
        self.audio_clipped = 0

    def takes_spectrum(self, wanted: Callable[[str], bool]) -> bool:
        """Whether a wanted waveform shows a spectrum's channel."""
        return any(w.source == "spectrum" and wanted(w.topic) for w in self.waveforms)

    def messages(self, chunk: Chunk, t0_ns: int, sensor_rows: np.ndarray | None,
                 spectrum: tuple[np.ndarray, int] | None,
                 wanted: Callable[[str], bool]) -> list[Serialized]:
        """The additions for one chunk: ``sensor_rows`` the sensor message's rows (t
        first) or None; ``spectrum`` (rows, time ns) when one is computed.
        ``wanted(topic)`` leaves out the summary and the waveforms nobody takes; the audio
        always goes, since its clipping is counted."""
        out = []
        if self.summary and wanted("summary"):
            out.append(self._summary(chunk.values, sensor_rows, t0_ns))
        for w in self.waveforms:
            if not wanted(w.topic):
                continue
            msg = self._waveform(w, chunk, t0_ns, sensor_rows, spectrum)
            if msg is not None:
                out.append(msg)
        return out + self._audio(sensor_rows)

    def sensor_messages(self, sensor_rows: np.ndarray, wanted: Callable[[str], bool]
                        ) -> list[Serialized]:
        """The additions of sensor rows alone (the sensor's waveforms, the audio): those a
        run's look-ahead completes after its last chunk."""
        out = []
        for w in self.waveforms:
            if w.source == "sensor" and wanted(w.topic):
                msg = self._waveform(w, None, 0, sensor_rows, None)
                if msg is not None:
                    out.append(msg)
        return out + self._audio(sensor_rows)

    def _audio(self, sensor_rows: np.ndarray | None) -> list[Serialized]:
        if not (self.audio and sensor_rows is not None and sensor_rows.size):
            return []
        col = 1 + self.sensor_columns.index(self.audio)
        pcm, clipped = pcm_s16(sensor_rows[:, col], self.full_scale)
        self.audio_clipped += clipped
        ns = time_ns(float(sensor_rows[0, 0]), self.start_ns)
        return [Serialized("audio", RAW_AUDIO_TYPE, encode_raw_audio(ns, pcm,
                                                                     self.sensor_rate), ns)]

    def _summary(self, values: np.ndarray, sensor_rows: np.ndarray | None, t0_ns: int
                 ) -> Serialized:
        """``values``: a chunk's model outputs (samples x signals.OUTPUTS)."""
        from gear_vib_node.dsp.statistics import summary_rows  # compiled: not for the readers

        own = summary_rows(values, self._own)
        n_sensor = len(self.sensor_columns)
        theirs = (summary_rows(sensor_rows, self._sensor_cols) if sensor_rows is not None
                  else np.full((len(STATISTICS), n_sensor), np.nan))
        rows = np.hstack([own, theirs])
        rows_label, cols_label = self._dims_label
        n, c = rows.shape
        data = encode_multiarray((Dim(rows_label, n, n * c), Dim(cols_label, c, c)), rows)
        return Serialized("summary", MULTIARRAY_TYPE, data, t0_ns)

    def _waveform(self, w: Waveform, chunk: Chunk | None, t0_ns: int,
                  sensor_rows: np.ndarray | None,
                  spectrum: tuple[np.ndarray, int] | None) -> Serialized | None:
        topics = load_topics()
        if w.source == "sensor":
            if sensor_rows is None or not sensor_rows.size:
                return None
            column = sensor_rows[:, 1 + self.sensor_columns.index(w.channel)]
            ns, rows_label = time_ns(float(sensor_rows[0, 0]), self.start_ns), "sample"
        elif w.source == "spectrum":
            if spectrum is None:
                return None
            rows, ns = spectrum
            column = rows[:, topics["spectrum"].channels.index(w.channel)]
            rows_label = "frequency"
        else:  # a model channel: the same samples in every topic that carries it
            column = chunk.channel(w.channel)
            ns, rows_label = t0_ns, "sample"
        return Serialized(w.topic, MULTIARRAY_TYPE,
                          waveform_bytes(w.channel, np.ascontiguousarray(column), rows_label),
                          ns)
