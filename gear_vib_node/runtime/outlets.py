"""Outlets: where chunks of channels go offline (npz, MCAP); the node publishes beside them.

An outlet is anything with ``open(meta)``, ``write(chunk)``, ``close()`` (the run is
complete: finish the file) and ``abort()`` (the run failed: leave nothing half-made).
``meta`` is the run's self-description (runmeta.RunMeta), which every outlet stores with
the data, so a file always says how it was made.

An outlet that carries the sensor stream also has ``lookahead_samples`` (model rows its
anti-alias filter needs past the run's last sample, measurement/chain.py) and
``write_lookahead(chunk)``: after the last chunk, run_offline simulates that many more
rows and hands them over, for the sensor samples they complete; nothing else of them is
written, so the model's channels end where the run does and the sensor's with them.

Folders: a missing folder of an output path is created.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from collections.abc import Collection
from dataclasses import replace
from pathlib import Path
from typing import IO, Protocol

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.channels import CHANNELS, CONDITION, NPZ_PULSES, npz_channel
from gear_vib_node.contract.topics import published_topics
from gear_vib_node.contract.wire import Serialized
from gear_vib_node.errors import UserError
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.measurement.tacho import TACHO_CHANNELS, Tacho
from gear_vib_node.numerics.simulation import Chunk

__all__ = ["McapOutlet", "NpzOutlet", "Outlet", "RunMeta", "outlet_for", "topic_qos"]


class Outlet(Protocol):
    """A sink for chunks."""

    path: Path

    def open(self, meta: RunMeta) -> None: ...

    def write(self, chunk: Chunk) -> None: ...

    def close(self) -> None: ...

    def abort(self) -> None: ...


class NpzOutlet:
    """Streams chunks into one npz: one float64 array per channel (``t`` included),
    ``params_json`` (the resolved parameters), ``version``, ``model_kind``,
    ``sample_rate_hz`` (the model's channels'), ``sensor_rate_hz`` (the sensor's; with
    sensors only), ``start_time_ns``, ``scenario`` (its YAML, empty without), the
    tachometers' ``tacho_pinion`` and ``tacho_gear`` (V, per sample) and their pulses
    ``pulse_t``, ``pulse_shaft``, ``pulse_index`` (tacho.py), the sensor topic's columns
    as ``sensor_t`` and ``sensor_<column>`` (measurement/chain.py; at the sensor rate, up
    to the last model sample, given the look-ahead; none without sensors), and the
    ground truth: ``condition_<name>`` for every channel of the condition topic, a row at
    each chunk's start and at each change (``condition_t`` when). ``units_json``: JSON of
    every numeric array's name -> its unit (the channel vocabulary's,
    contract/channels.npz_channel; the rates Hz, the start ns).

    ``keep``: the names of the per-sample arrays to write (channels, tacho levels,
    ``sensor_<column>``); None keeps them all. The metadata, the pulses and the condition
    are always written: they say what the file is.

    Each channel goes to its own temporary raw file as chunks arrive (constant memory);
    ``close`` writes the archive (uncompressed, zip64) next to the target as
    ``<name>.part`` and renames it, so ``path`` is never half-written; ``abort`` removes
    every temporary file.
    """

    def __init__(self, path: str | Path, keep: Collection[str] | None = None):
        self.path = Path(path)
        self.keep = None if keep is None else frozenset(keep)
        self._meta: RunMeta | None = None
        self._dir: Path | None = None
        self._files: list[IO[bytes]] = []
        self._rows = 0
        self._pulses = 0
        self._condition: list[np.ndarray] = []
        self._tacho: Tacho | None = None
        self._sensors: SensorChain | None = None
        self._sensor_files: list[IO[bytes]] = []
        self._sensor_rows = 0
        self.sensor_rows = 0  # the sensor's rows the last run made (kept after close)

    def open(self, meta: RunMeta) -> None:
        """Create the temporary channel files beside the target."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._dir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        self._files = [open(self._dir / f"{name}.raw", "wb")  # noqa: SIM115 - closed in close
                       for name in (*self._kept(), "pulses")]
        self._meta = meta
        self.sensor_rows = 0
        params = Params.from_json(meta.params_json)
        self._tacho = Tacho.of(params)
        self._sensors = SensorChain.of(params)
        self._sensor_files = [open(self._dir / f"sensor_{name}.raw", "wb")  # noqa: SIM115
                              for name in self._sensor_names()]

    def _sensor_names(self) -> list[str]:
        names = self._sensors.names if self._sensors is not None else []
        return [n for n in names if self.keep is None or f"sensor_{n}" in self.keep]

    def _kept(self) -> list[str]:
        """The model's channels and tacho levels written, in their order."""
        return [n for n in (*CHANNELS, *TACHO_CHANNELS) if self.keep is None or n in self.keep]

    def write(self, chunk: Chunk) -> None:
        """Append the chunk's samples to every channel file."""
        channels = chunk.channels()
        columns = {**channels, **self._tacho.levels(channels)}
        for name, fh in zip(self._kept(), self._files, strict=False):
            fh.write(np.ascontiguousarray(columns[name], dtype="<f8").tobytes())
        pulses = self._tacho.pulses(channels)
        self._files[-1].write(np.ascontiguousarray(pulses, dtype="<f8").tobytes())
        self._pulses += pulses.shape[0]
        self._rows += len(chunk)
        self._condition.append(chunk.condition_rows())  # a row or a few per chunk
        if self._sensors is not None:
            self._write_sensor(chunk.first_index, chunk.states, chunk.values)

    @property
    def lookahead_samples(self) -> int:
        """Model rows past the run's end its sensor samples need (0 without sensors)."""
        return self._sensors.lookahead_samples if self._sensors is not None else 0

    def write_lookahead(self, chunk: Chunk) -> None:
        """The sensor samples that the rows after the run's last (``chunk``, at least
        ``lookahead_samples`` of them) complete; the rows themselves are not written."""
        n = self.lookahead_samples
        if n:
            self._write_sensor(chunk.first_index, chunk.states[:n], chunk.values[:n])

    def _write_sensor(self, first_index: int, states: np.ndarray, values: np.ndarray
                      ) -> None:
        out = self._sensors.process(first_index, states, values)
        for name, fh in zip(self._sensor_names(), self._sensor_files, strict=True):
            column = out.table[:, self._sensors.names.index(name)]
            fh.write(np.ascontiguousarray(column, dtype="<f8").tobytes())
        self._sensor_rows += out.table.shape[0]
        self.sensor_rows = self._sensor_rows

    def close(self) -> None:
        """Build the archive and move it into place."""
        if self._meta is None:
            return
        tmp = self.path.with_name(self.path.name + ".part")
        try:
            for fh in (*self._files, *self._sensor_files):
                fh.close()
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name in self._kept():
                    self._add_channel(zf, name)
                for name in self._sensor_names():
                    self._add_channel(zf, f"sensor_{name}", self._sensor_rows)
                pulses = np.fromfile(self._dir / "pulses.raw", dtype="<f8").reshape(-1, 3)
                for i, name in enumerate(NPZ_PULSES):
                    _add_array(zf, name, np.ascontiguousarray(pulses[:, i]))
                for key, value in self._scalars().items():
                    _add_array(zf, key, np.array(value))
                cond = np.vstack(self._condition).reshape(-1, len(CONDITION))
                for i, name in enumerate(CONDITION):
                    _add_array(zf, f"condition_{name}", np.ascontiguousarray(cond[:, i]))
                _add_array(zf, "units_json", np.array(json.dumps(self._units(zf))))
            tmp.replace(self.path)
        finally:
            tmp.unlink(missing_ok=True)
            self._cleanup()

    def _scalars(self) -> dict:
        m = self._meta
        out = {"params_json": m.params_json, "version": m.version,
               "model_kind": m.model_kind, "sample_rate_hz": m.sample_rate_hz,
               "start_time_ns": m.start_ns, "scenario": m.scenario}
        if m.sensor_rate_hz is not None:
            out["sensor_rate_hz"] = m.sensor_rate_hz
        return out

    @staticmethod
    def _units(zf: zipfile.ZipFile) -> dict[str, str]:
        """Every numeric array written so far -> its unit, in the archive's order."""
        own = {"sample_rate_hz": "Hz", "sensor_rate_hz": "Hz", "start_time_ns": "ns"}
        out = {}
        for entry in zf.namelist():
            name = entry.removesuffix(".npy")
            channel = npz_channel(name)
            if channel is not None or name in own:
                out[name] = channel.unit if channel is not None else own[name]
        return out

    def _add_channel(self, zf: zipfile.ZipFile, name: str, rows: int | None = None) -> None:
        header = {"descr": "<f8", "fortran_order": False,
                  "shape": (self._rows if rows is None else rows,)}
        with zf.open(f"{name}.npy", "w", force_zip64=True) as out, \
                open(self._dir / f"{name}.raw", "rb") as raw:
            np.lib.format.write_array_header_2_0(out, header)
            shutil.copyfileobj(raw, out, 1 << 20)

    def abort(self) -> None:
        """Leave nothing behind."""
        for fh in (*self._files, *self._sensor_files):
            fh.close()
        self._cleanup()

    def _cleanup(self) -> None:
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
        self._dir, self._files, self._meta = None, [], None
        self._condition = []
        self._pulses = 0
        self._sensor_files, self._sensor_rows = [], 0


def _add_array(zf: zipfile.ZipFile, name: str, value: np.ndarray) -> None:
    with zf.open(f"{name}.npy", "w") as out:
        np.lib.format.write_array(out, value, allow_pickle=False)


class McapOutlet:
    """Records chunks as the node would: the same serialised messages of every data
    topic, under the namespace ``namespace`` ("/" gives /dte, /acceleration, ...), and
    topics limited to ``record.topics``. An aborted run keeps what was written, finished
    cleanly (an MCAP file is valid up to its last chunk)."""

    def __init__(self, path: str | Path, params: Params, namespace: str = "/"):
        self.path = Path(path)
        self.params = params
        self.namespace = namespace
        self._messages = None
        self._recorder = None

    def open(self, meta: RunMeta) -> None:
        """Create the file (fails here, before any work, if it cannot be written)."""
        from gear_vib_node.recording.writer import McapRecorder, RecordOptions
        from gear_vib_node.runtime.pipeline import StreamMessages

        self._messages = StreamMessages(self.params, meta.start_ns)
        qos = topic_qos(self.params, self.namespace)
        self._recorder = McapRecorder(self.path, RecordOptions.of(self.params), meta, qos)

    def write(self, chunk: Chunk) -> None:
        """The chunk's messages, serialised once."""
        self._record(self._messages.chunk(chunk))

    @property
    def lookahead_samples(self) -> int:
        """Model rows past the run's end its sensor samples need (0 without sensors)."""
        sensors = self._messages.sensors if self._messages is not None else None
        return sensors.lookahead_samples if sensors is not None else 0

    @property
    def sensor_rows(self) -> int:
        """The sensor's rows the run made so far (0 without sensors)."""
        return self._messages.sensor_rows if self._messages is not None else 0

    def write_lookahead(self, chunk: Chunk) -> None:
        """The sensor's messages of the samples that the rows after the run's last
        (``chunk``) complete; the rows' own topics are not recorded."""
        n = self.lookahead_samples
        if n:
            self._record(self._messages.lookahead(chunk.first_index, chunk.states[:n],
                                                  chunk.values[:n]))

    def _record(self, messages: list[Serialized]) -> None:
        from gear_vib_node.recording.session import wanted

        msgs = [absolute(m, self.namespace) for m in messages]
        keep = self.params["record.topics"]
        self._recorder.write_batch([m for m in msgs if wanted(m.topic, keep)])

    def close(self) -> None:
        """Finish the file(s)."""
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None

    abort = close


def absolute(msg: Serialized, namespace: str) -> Serialized:
    """A Serialized message with its topic resolved under ``namespace``."""
    if msg.topic.startswith("/"):
        return msg
    ns = namespace.rstrip("/")
    return replace(msg, topic=f"{ns}/{msg.topic}")


def topic_qos(params: Params, namespace: str) -> dict[str, tuple[str, int]]:
    """Absolute topic name -> (reliability, depth) from the qos.* parameters."""
    ns = namespace.rstrip("/")
    out = {}
    for name, spec in published_topics(params, bool(params["sensor.locations"])).items():
        key = spec.qos_key
        if f"qos.{key}.reliability" not in params.values:
            continue
        topic = name if name.startswith("/") else f"{ns}/{name}"
        out[topic] = (params[f"qos.{key}.reliability"], int(params[f"qos.{key}.depth"]))
    return out


def outlet_for(path: str | Path, params: Params) -> Outlet:
    """The outlet for a file name, chosen by its extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".npz":
        return NpzOutlet(path)
    if suffix == ".mcap":
        return McapOutlet(path, params)
    raise UserError(f"--out {path}: unsupported file type {suffix or '(none)'!r}; "
                    "allowed: .npz, .mcap")

