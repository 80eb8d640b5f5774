"""What /diagnostics and the status line say about a streaming run, free of ROS.

A ``Reporter`` keeps its own mark (wall time, simulated time, chunk and error counts) and
reports the figures since its last report: reading never resets the pipeline's counters,
so /diagnostics and the status line each see whole periods of their own.

Levels: ERROR while the node was asked to record and is not recording (with the reason),
or when the solver failed since the last report; WARN when chunks overran their deadline
since the last report, when a sensor clipped since the last report (beyond its range or
the ADC's), or when the target factor is beyond what the machine computes (the stream
then runs as fast as possible); OK otherwise.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

from gear_vib_node.recording.session import FAILED, OFF, RecordingSession
from gear_vib_node.runtime.pipeline import Pipeline


@dataclass
class Errors:
    """Errors since start (solver failures, recorder failures), thread-safe."""

    count: int = 0
    last: str = ""
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, text: str) -> None:
        with self._lock:
            self.count += 1
            self.last = text


@dataclass
class Report:
    """One report: level (OK, WARN, ERROR), a one-line message and the key-values of
    msgs_doc's /diagnostics entry."""

    level: str
    message: str
    values: dict[str, str]


class Reporter:
    """Figures of a pipeline since this reporter's last report."""

    def __init__(self, pipeline: Pipeline, errors: Errors,
                 recording: RecordingSession | None, clock=time.monotonic):
        self.pipeline = pipeline
        self.errors = errors
        self.recording = recording
        self.clock = clock
        self._mark = self._now()
        self._start = self._mark

    def _now(self) -> tuple[float, float, int, int, int, int, int]:
        st = self.pipeline.stats
        return (self.clock(), self.pipeline.sim_time, st.chunks, st.overruns, st.saturated,
                self.errors.count, sum(self._clipped().values()))

    def _clipped(self) -> dict[str, int]:
        """Samples clipped since the start, per sensor and where: ``<sensor>_sensor``
        (beyond its range, at the internal rate) and ``<sensor>_adc`` (beyond the ADC's
        range, at the sensor rate)."""
        chain = self.pipeline.messages.sensors
        if chain is None:
            return {}
        at_sensor, at_adc = chain.clipped_sensor.copy(), chain.clipped_adc.copy()
        out = {f"{s.name}_sensor": int(n) for s, n in zip(chain.sensors, at_sensor,
                                                           strict=True)}
        out.update({f"{s.name}_adc": int(n) for s, n in zip(chain.sensors, at_adc,
                                                           strict=True)})
        return out

    def report(self, whole_run: bool = False) -> Report:
        """The figures since the last report, and a new mark; ``whole_run``: since the
        start, leaving the mark (the last line of a stopped node: its last window may be a
        fraction of a chunk)."""
        now = self._now()
        wall0, sim0, chunks0, over0, sat0, err0, clip0 = self._start if whole_run else self._mark
        wall, sim, chunks, over, sat, err, clip = now
        if not whole_run:
            self._mark = now
        achieved = (sim - sim0) / (wall - wall0) if wall > wall0 else 0.0
        win = self.pipeline.stats.window(chunks0)
        p50, p99 = self.pipeline.stats.jitter_ms()
        target = self.pipeline.pacer.factor
        rec_state, rec_detail = self._recording()
        values = {
            "sim_time_s": f"{sim:.6f}",
            "realtime_factor_target": f"{target:g}",
            "realtime_factor_achieved": f"{achieved:.3f}",
            "chunks_published": str(chunks),
            "compute_ms_mean": f"{win.compute_ms_mean:.3f}",
            "compute_ms_max": f"{win.compute_ms_max:.3f}",
            "publish_lag_ms_max": f"{win.lateness_ms_max:.3f}",
            "publish_jitter_ms_p50": f"{p50:.3f}",
            "publish_jitter_ms_p99": f"{p99:.3f}",
            "overruns": str(over),
            "saturated_chunks": str(sat),
            "solver_steps": str(self.pipeline.solver["steps"]),
            "solver_rejected": str(self.pipeline.solver["rejected"]),
            "recording": rec_state,
            "recording_detail": rec_detail,
            "errors": str(err),
            "last_error": self.errors.last,
        }
        values.update({f"clipped_{where}": str(n) for where, n in self._clipped().items()})
        level, message = "OK", "streaming"
        if sat > sat0:
            level, message = "WARN", (f"target factor {target:g} is beyond what this "
                                      f"machine computes ({achieved:.2f}x): streaming as "
                                      "fast as possible")
        if clip > clip0:
            level, message = "WARN", (f"sensors clipped {clip - clip0} samples (beyond "
                                      "sensor.range_g or daq.full_scale_range_v)")
        if over > over0:
            level, message = "WARN", "chunks overran their deadline"
        if err > err0:
            level, message = "ERROR", self.errors.last
        if rec_state == FAILED:
            level, message = "ERROR", rec_detail
        return Report(level, message, values)

    def _recording(self) -> tuple[str, str]:
        if self.recording is None:
            return OFF, ""
        return self.recording.state, self.recording.detail

    def status_line(self, name: str, whole_run: bool = False) -> str:
        """One line: simulated time, achieved factor, chunks, overruns, errors, and the
        recording when it failed; ``whole_run``: the factor over the whole run."""
        r = self.report(whole_run)
        v = r.values
        line = (f"[{name}] t_sim {float(v['sim_time_s']):10.3f} s  factor "
                f"{float(v['realtime_factor_achieved']):6.2f}x (target "
                f"{v['realtime_factor_target']})  chunks {v['chunks_published']}  overruns "
                f"{v['overruns']}  errors {v['errors']}")
        if r.level != "OK":
            line += f"  [{r.level}] {r.message}"
        return line
