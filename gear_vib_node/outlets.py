"""Outlets: where chunks of channels go. npz here; MCAP and the ROS node slot in beside it.

An outlet is anything with ``open(meta)``, ``write(chunk)`` and ``close()``. ``meta`` is
the run's self-description (resolved parameters as JSON, package version, model variant),
which every outlet stores with the data, so a file always says how it was made.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Protocol

import numpy as np

from gear_vib_node.params import Params
from gear_vib_node.runmeta import RunMeta
from gear_vib_node.signals import CHANNELS
from gear_vib_node.simulation import Chunk

__all__ = ["McapOutlet", "NpzOutlet", "Outlet", "RunMeta", "outlet_for"]


class Outlet(Protocol):
    """A sink for chunks."""

    def open(self, meta: RunMeta) -> None: ...

    def write(self, chunk: Chunk) -> None: ...

    def close(self) -> None: ...


class NpzOutlet:
    """Collects chunks and writes one npz: one array per channel, ``t``, ``params_json``.

    npz cannot be appended to, so the arrays are held in memory until ``close`` (about
    8 MB per simulated second at the defaults). The file is written to a temporary name
    and renamed, so an interrupted run never leaves a half-written file at ``path``.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._parts: list[np.ndarray] = []
        self._meta: RunMeta | None = None

    def open(self, meta: RunMeta) -> None:
        """Check that the destination can be written before any work is done."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if not os.access(self.path.parent, os.W_OK):
            raise OSError(f"{self.path.parent}: not writable")
        self._meta = meta

    def write(self, chunk: Chunk) -> None:
        """Keep the chunk (t column first, then the channels)."""
        self._parts.append(np.column_stack([chunk.t, chunk.values]))

    def close(self) -> None:
        """Write the file atomically."""
        if self._meta is None:
            return
        data = np.concatenate(self._parts) if self._parts else np.empty((0, len(CHANNELS)))
        arrays = {name: np.ascontiguousarray(data[:, i]) for i, name in enumerate(CHANNELS)}
        arrays["params_json"] = np.array(self._meta.params_json)
        arrays["version"] = np.array(self._meta.version)
        arrays["model_kind"] = np.array(self._meta.model_kind)
        tmp = self.path.with_name(self.path.name + ".part")
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        tmp.replace(self.path)
        self._meta = None


class McapOutlet:
    """Records chunks as the node would: the same serialised messages of every data
    topic, under the namespace ``namespace`` ("/" gives /dte, /acceleration, ...)."""

    def __init__(self, path: str | Path, params: Params, namespace: str = "/"):
        self.path = Path(path)
        self.params = params
        self.namespace = namespace
        self._messages = None
        self._recorder = None

    def open(self, meta: RunMeta) -> None:
        """Create the file (fails here, before any work, if it cannot be written)."""
        from gear_vib_node.messages import StreamMessages
        from gear_vib_node.recording.writer import McapRecorder, RecordOptions

        fs = float(self.params["output.sample_rate_hz"])
        self._messages = StreamMessages(self.params, fs)
        qos = topic_qos(self.params, self.namespace)
        self._recorder = McapRecorder(self.path, RecordOptions.of(self.params), meta, qos, fs)

    def write(self, chunk: Chunk) -> None:
        """The chunk's messages, serialised once."""
        msgs = self._messages.chunk(chunk)
        self._recorder.write_batch([absolute(m, self.namespace) for m in msgs])

    def close(self) -> None:
        """Finish the file(s)."""
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None


def absolute(msg, namespace: str):
    """A Serialized message with its topic resolved under ``namespace``."""
    from dataclasses import replace

    if msg.topic.startswith("/"):
        return msg
    ns = namespace.rstrip("/")
    return replace(msg, topic=f"{ns}/{msg.topic}")


def topic_qos(params: Params, namespace: str) -> dict[str, tuple[str, int]]:
    """Absolute topic name -> (reliability, depth) from the qos.* parameters."""
    from gear_vib_node.layouts import load_topics

    ns = namespace.rstrip("/")
    out = {}
    for name, spec in load_topics().items():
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
    raise ValueError(f"--out {path}: unsupported file type {suffix or '(none)'!r}; "
                     "allowed: .npz, .mcap")
