"""What a run will need, known before it starts: samples, disk, memory; and the checks
that refuse what cannot fit, before any simulation.

Estimates (bytes) are upper bounds of the payload: 8 bytes per double of every channel
of every sample (the npz keeps every channel; MCAP the channels of msgs_doc's topics),
plus the spectra. The npz outlet streams each channel to a temporary file and builds the
archive at the end, so it needs twice its size on disk for a moment and little memory;
MCAP streams. Memory is what one chunk takes in flight.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from gear_vib_node.config.params import Params
from gear_vib_node.contract.channels import CHANNELS
from gear_vib_node.contract.topics import load_topics
from gear_vib_node.errors import UserError
from gear_vib_node.host.paths import check_output, existing_folder

MAX_RUN_S = 1.0e6  # simulated seconds a single run may ask for (11.6 days)
_STATE_DOUBLES = 14
_COPIES_IN_FLIGHT = 4  # a chunk's table, its messages, the queue and the outlet


class ResourceError(UserError):
    """A run that cannot fit (disk, memory) or cannot mean anything (no samples)."""


@dataclass(frozen=True)
class Estimate:
    """A run's output: samples, bytes of the file, bytes on disk at the peak, bytes of
    memory in flight."""

    samples: int
    file_bytes: int
    peak_disk_bytes: int
    memory_bytes: int

    def describe(self) -> str:
        return (f"{self.samples} samples, about {_size(self.file_bytes)} on disk "
                f"(peak {_size(self.peak_disk_bytes)}), {_size(self.memory_bytes)} of memory")


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"


def check_duration(name: str, value: float, allow_zero: bool = False) -> None:
    """A duration (s) must be finite, within [0 or >0, MAX_RUN_S]."""
    bad = not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero)
    if bad or value > MAX_RUN_S:
        low = "[0" if allow_zero else "(0"
        raise ResourceError(f"{name}: {value:g} s is out of range; allowed {low}, "
                            f"{MAX_RUN_S:g}] s")


def mcap_bytes_per_sample(topics: Sequence[str] | None = None) -> int:
    """Payload bytes per output sample over msgs_doc's sample streams (those of ``topics``
    when given: names as in record.topics)."""
    return 8 * sum(len(s.channels) for name, s in load_topics().items()
                   if s.kind == "samples" and _kept(name, topics))


def _kept(topic: str, topics: Sequence[str] | None) -> bool:
    from gear_vib_node.recording.session import wanted

    return wanted(topic if topic.startswith("/") else f"/{topic}", topics or [])


def sensor_columns(params: Params) -> int:
    """Columns of the sensor topic (its time column included; 0 without sensors)."""
    sensors = len(params["sensor.locations"])
    per = 2 if params["sensor.output"] == "both" else 1
    return 1 + per * sensors if sensors else 0


def estimate(params: Params, duration_s: float, kind: str,
             topics: Sequence[str] | None = None, channels: Sequence[str] | None = None
             ) -> Estimate:
    """The needs of ``duration_s`` seconds of output into an ``npz`` or ``mcap`` file;
    ``topics``: the MCAP's topics only (record.topics); ``channels``: the npz's per-sample
    arrays only (``t`` added; a sensor's as ``sensor_<column>``)."""
    fs = float(params["output.sample_rate_hz"])
    n = int(round(duration_s * fs))
    sensor_rows = n / params["sensor.decimation"]
    sensor_bytes = 8 * sensor_columns(params) * sensor_rows
    if kind == "npz":
        if channels:
            own = [c for c in channels if not c.startswith("sensor_")]
            theirs = len(channels) - len(own)
            file_bytes = int(8 * (1 + len(own)) * n + 8 * (theirs + 1) * sensor_rows
                             * (theirs > 0))
        else:
            file_bytes = int(8 * len(CHANNELS) * n + sensor_bytes)
        peak = 2 * file_bytes
    else:
        spectra = n / (params.samples_per_chunk * params["spectrum.every_chunks"])
        spec_doubles = (params["spectrum.length"] // 2 + 1) * len(load_topics()["spectrum"]
                                                                .channels)
        file_bytes = int(mcap_bytes_per_sample(topics) * n
                         + 8 * spec_doubles * spectra * _kept("spectrum", topics)
                         + sensor_bytes * _kept("sensor", topics))
        peak = file_bytes
    chunk = params.samples_per_chunk
    memory = 8 * chunk * (_STATE_DOUBLES + len(CHANNELS)) * _COPIES_IN_FLIGHT
    memory += 8 * params["spectrum.length"] * len(load_topics()["spectrum"].channels)
    return Estimate(n, file_bytes, peak, memory)


def available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable), or a large number
    where the system does not say."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 1 << 62


def check_output_path(path: Path) -> None:
    """The file can be created, checked without creating anything that stays (see
    ``host.paths.check_output``). Missing folders are made later, by the outlet, once the
    run is known to go ahead."""
    try:
        check_output(path, "--out")
    except UserError as exc:
        raise ResourceError(str(exc)) from exc


def check_fits(est: Estimate, path: Path, min_free_bytes: int = 0) -> None:
    """Refuse a run that gives no samples, or whose output or memory cannot fit."""
    if est.samples < 1:
        raise ResourceError("--duration: gives 0 samples at output.sample_rate_hz; allowed: "
                            "at least one sample period")
    free = shutil.disk_usage(existing_folder(path)).free
    if est.peak_disk_bytes + min_free_bytes > free:
        raise ResourceError(f"--out {path}: the run needs {est.describe()}, but "
                            f"{_size(free)} is free there (keeping record.min_free_mb "
                            f"= {min_free_bytes / 1e6:g} MB); allowed: a shorter --duration, "
                            "a lower output.sample_rate_hz or another disk")
    mem = available_memory()
    if est.memory_bytes > mem // 2:
        raise ResourceError(f"output.chunk_s: a chunk needs {_size(est.memory_bytes)} of "
                            f"memory and {_size(mem)} is available; allowed: a shorter "
                            "output.chunk_s or a lower output.sample_rate_hz")


def aliasing_warning(params: Params) -> str | None:
    """A warning when the output rate is below twice the mesh frequency, else None."""
    f_mesh = params["operating.speed_rpm"] * params["gear.teeth_pinion"] / 60.0
    fs = params["output.sample_rate_hz"]
    if fs >= 2.0 * f_mesh:
        return None
    return (f"output.sample_rate_hz {fs:g} Hz is below twice the mesh frequency "
            f"({f_mesh:g} Hz): the output aliases the mesh excitation")
