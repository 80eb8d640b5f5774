"""What a recording or output file says about itself: the resolved parameters, the
version, the model variant, the sample rates (the model's, the sensor's) and the time
epoch."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from gear_vib_node import __version__
from gear_vib_node.config.params import Params

EPOCH_TEXT = ("log_time and stamps: ns since the Unix epoch = start_time_ns + the "
              "simulation time of the sample; the t column: simulation time (s) since the "
              "start of the run")


def sensor_rate_hz(params: Params) -> float | None:
    """The sensor topic's rate (Hz): output.sample_rate_hz / sensor.decimation (25.6 kHz
    at the defaults); None without sensors (sensor.locations empty)."""
    if not params["sensor.locations"]:
        return None
    return float(params["output.sample_rate_hz"]) / int(params["sensor.decimation"])


@dataclass(frozen=True)
class RunMeta:
    """Resolved parameters (JSON), package version, model variant, output sample rate (Hz),
    ``start_ns``: the Unix time (ns) of the run's t = 0, the recording epoch, the
    scenario's text, and the sensor's rate (Hz; None without sensors)."""

    params_json: str
    version: str
    model_kind: str
    sample_rate_hz: float
    start_ns: int = 0
    scenario: str = ""  # the scenario's YAML as read (scenario.file), or empty
    sensor_rate_hz: float | None = None

    @classmethod
    def of(cls, params: Params, start_ns: int = 0, scenario: str = "") -> RunMeta:
        """The metadata of a run with these parameters and scenario text, started at
        ``start_ns``."""
        return cls(params.to_json(), __version__, str(params["model.kind"]),
                   float(params["output.sample_rate_hz"]), int(start_ns), scenario,
                   sensor_rate_hz(params))

    @property
    def start_iso(self) -> str:
        """The start as ISO 8601 UTC, e.g. 2026-12-13T03:24:13.000000Z."""
        return iso_utc(self.start_ns)

    def record(self) -> dict[str, str]:
        """The MCAP metadata record (string to string); ``sensor_rate_hz`` with sensors
        only (the model's rate, ``sample_rate_hz``, is not the sensor topic's)."""
        out = {"params_json": self.params_json, "version": self.version,
               "model_kind": self.model_kind, "sample_rate_hz": repr(self.sample_rate_hz),
               "start_time_ns": str(self.start_ns), "start_time": self.start_iso,
               "epoch": EPOCH_TEXT, "scenario": self.scenario}
        if self.sensor_rate_hz is not None:
            out["sensor_rate_hz"] = repr(self.sensor_rate_hz)
        return out


def iso_utc(ns: int) -> str:
    """Unix ns -> ISO 8601 UTC with microseconds."""
    when = dt.datetime.fromtimestamp(ns // 1_000_000_000, tz=dt.UTC)
    when = when.replace(microsecond=(ns % 1_000_000_000) // 1000)
    return when.strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def parse_start_time(text: str) -> int:
    """``--start-time``: ISO 8601 (UTC unless it says otherwise) or Unix seconds -> ns.

    Raises ValueError with the forms allowed.
    """
    text = text.strip()
    try:
        seconds = float(text)
    except ValueError:
        pass
    else:
        if not 0.0 <= seconds < 1e11:
            raise ValueError(f"{text}: Unix seconds out of range; allowed [0, 1e11)")
        return int(round(seconds * 1e9))
    try:
        when = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError as exc:
        raise ValueError(f"{text!r}: not a time; allowed ISO 8601 (2026-12-13T08:00:00Z) "
                         "or Unix seconds") from exc
    if when.tzinfo is None:
        when = when.replace(tzinfo=dt.UTC)
    delta = when - dt.datetime(1970, 1, 1, tzinfo=dt.UTC)
    if delta.total_seconds() < 0:
        raise ValueError(f"{text}: before 1970; allowed from 1970-01-01T00:00:00Z on")
    return (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000
