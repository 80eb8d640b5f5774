"""The keys of a run: its scenario, output and pacing, the node, the viewers' topics,
the recording and the topics' QoS."""

from __future__ import annotations

from gear_vib_node.contract.topics import qos_defaults
from gear_vib_node.schema.param import Param

COMPRESSION_NAMES = ("zstd", "lz4", "none")  # MCAP chunk compressions (recording.writer)

SCENARIO: tuple[Param, ...] = (  # a timeline of live changes
    Param("scenario.file", "str", "", "-",
          "A scenario (YAML timeline of live changes at simulated times, config/scenario.py, "
          "docs/SCENARIOS.md); empty = none. --scenario F sets it."),
    Param("scenario.ramp_steps", "int", 20, "-",
          "A scenario ramp of a key other than the speed and the torque (which ramp "
          "exactly) goes in this many equal steps.", lo=1, hi=1000),
)

STREAM: tuple[Param, ...] = (  # output, pacing, the node
    Param("output.sample_rate_hz", "float", 51200.0, "Hz",
          "Uniform output sample rate fs; every sample is one evaluation of the model, so "
          "the cost grows with it. Below twice the mesh frequency the output aliases it "
          "(a warning says so).", lo=1.0, hi=1e6),
    Param("output.chunk_s", "float", 0.05, "s",
          "Simulated time per chunk (one message per topic); at least 1 ms, since every "
          "chunk costs a message on every topic.", lo=1e-3, hi=60.0),
    Param("realtime.factor", "float", 1.0, "-",
          "Pacing of the node: 1 = wall-clock, k = k times faster, 0 = as fast as possible. "
          "A factor beyond what the machine computes streams as fast as possible, and "
          "/diagnostics says so.", lo=0.0, hi=1e3, live=True),
    Param("node.queue_chunks", "int", 2, "-",
          "Chunks the node computes ahead of their publication time.", lo=1, hi=64),
    Param("node.publish_clock", "bool", False, "-",
          "Publish /clock with the simulation time of each chunk."),
    Param("node.status_period_s", "float", 5.0, "s",
          "Period of the node's status line on stderr (0 = none, else at least 0.1 s).",
          lo=0.0, hi=3600.0),
    Param("diagnostics.period_s", "float", 1.0, "s", "Period of /diagnostics.",
          lo=0.05, hi=3600.0),
    Param("spectrum.length", "int", 8192, "samples",
          "Samples per spectrum window (resolution fs/length; 6.25 Hz at the defaults).",
          lo=64, hi=1 << 22),
    Param("spectrum.every_chunks", "int", 4, "chunks",
          "Publish a spectrum every this many chunks (0.2 s at the defaults).", lo=1,
          hi=10000),
)

VIEW: tuple[Param, ...] = (  # Foxglove and PlotJuggler (runtime/views.py, docs/VIEWING.md)
    Param("view.summary", "bool", True, "-",
          "Publish the summary topic: per chunk and channel RMS, peak, peak-to-peak, crest "
          "factor and kurtosis, for plotting trends over time (1.7 kB a chunk)."),
    Param("view.waveforms", "str_list", [], "-",
          "Channels to publish as waveforms, each on its own topic waveform/<topic>/"
          "<channel> holding one chunk's samples of that channel alone (Foxglove's "
          "array-index plot), e.g. sensor.pinion_bearing_y,dte.dte_loa,spectrum.acc_y1; "
          "empty publishes none."),
    Param("view.audio", "str", "", "-",
          "A sensor column (e.g. pinion_bearing_y) to record as foxglove_msgs/RawAudio "
          "(pcm-s16, mono, at the sensor rate) on the topic audio, so that Foxglove's "
          "Audio panel plays it; empty records none. Recorded only: the type is not "
          "installed for ROS here, so it is not published on ROS."),
    Param("view.audio_full_scale_ms2", "float", 10.0, "m/s^2",
          "Acceleration of the audio's full scale (int16 32767); louder samples clip.",
          lo=1e-6, hi=1e6),
)

RECORD: tuple[Param, ...] = (  # MCAP recording
    Param("record.enabled", "bool", False, "-", "Record every topic to MCAP (the node)."),
    Param("record.path", "str", "recordings", "-",
          "Where to record: a directory gets one rosbag2-style bag per run, named "
          "gear_vib_<UTC start>; a path ending in .mcap is one file."),
    Param("record.compression", "str", "zstd", "-", "MCAP chunk compression.",
          choices=COMPRESSION_NAMES),
    Param("record.zstd_level", "int", -5, "-",
          "zstd level. Simulated doubles compress little (1.25x against none at -5 with "
          "the default topics), and the fastest level costs the node least CPU. At the "
          "negative levels zstd's hash table is cut to 1024 entries, which stay in the CPU "
          "cache: at -5 the recorder takes 18 % less CPU for files 2.5 % larger.",
          lo=-7, hi=22),
    Param("record.compress_min_saving", "float", 0.1, "-",
          "Compress where it pays: a topic whose messages the compression shrinks by less "
          "than this fraction of their bytes is recorded in uncompressed chunks (a trial "
          "on one message in 64 decides). Compressing costs 0.6-1.2 ms of CPU per MB; "
          "the DTE, accelerations and spectrum save 7 % of theirs. 0 compresses every "
          "chunk.", lo=0.0, hi=1.0),
    Param("record.chunk_size", "int", 256 * 1024, "bytes",
          "Uncompressed MCAP chunk size; a hard kill loses at most the chunk in progress. "
          "Chunks that fit the CPU cache make recording cheap: 256 KiB costs the node at "
          "factor 0 half the throughput 4 MiB does.", lo=4096, hi=1 << 30),
    Param("record.split_size_mb", "float", 500.0, "MB",
          "Start a new file once the messages in the current one reach this size, before "
          "compression (0 = never). Splitting also keeps memory flat: the writer holds an "
          "index entry per MCAP chunk of the current file until the file ends.",
          lo=0.0, hi=1e6),
    Param("record.split_duration_s", "float", 0.0, "s",
          "Start a new file after this much simulated time (0 = never).", lo=0.0, hi=1e7),
    Param("record.topics", "str_list", [], "-",
          "Topics to record, by their msgs_doc names (dte, acceleration, /diagnostics, ...) "
          "or absolute; empty records every topic, and the condition topic (the ground "
          "truth) is always recorded. E.g. --set record.topics=acceleration,/diagnostics."),
    Param("record.min_free_mb", "float", 500.0, "MB",
          "Free-disk guard: recording stops cleanly (the files finished, the reason in "
          "/diagnostics) once less than this is free on the recording's disk; a run that "
          "starts below it does not record (0 = no guard).", lo=0.0, hi=1e7),
)


def _qos() -> tuple[Param, ...]:
    """Two keys per topic of the contract that has a QoS (msgs_doc/topics.yaml)."""
    out = []
    for topic, (reliability, depth) in qos_defaults().items():
        out.append(Param(f"qos.{topic}.reliability", "str", reliability, "-",
                         f"QoS reliability of the {topic} topic.",
                         choices=("reliable", "best_effort")))
        out.append(Param(f"qos.{topic}.depth", "int", depth, "messages",
                         f"QoS history depth (keep last) of the {topic} topic.", lo=1,
                         hi=10000))
    return tuple(out)


QOS = _qos()
