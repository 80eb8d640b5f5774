"""Outlets: where chunks of channels go. npz here; MCAP and the ROS node slot in beside it.

An outlet is anything with ``open(meta)``, ``write(chunk)`` and ``close()``. ``meta`` is
the run's self-description (resolved parameters as JSON, package version, model variant),
which every outlet stores with the data, so a file always says how it was made.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from gear_vib_node import __version__
from gear_vib_node.params import Params
from gear_vib_node.signals import CHANNELS
from gear_vib_node.simulation import Chunk


@dataclass(frozen=True)
class RunMeta:
    """What a recording says about itself."""

    params_json: str
    version: str
    model_kind: str

    @classmethod
    def of(cls, params: Params) -> RunMeta:
        """The metadata of a run with these parameters."""
        return cls(params.to_json(), __version__, str(params["model.kind"]))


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


def outlet_for(path: str | Path) -> Outlet:
    """The outlet for a file name, chosen by its extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".npz":
        return NpzOutlet(path)
    raise ValueError(f"--out {path}: unsupported file type {suffix or '(none)'!r}; "
                     "allowed: .npz (.mcap comes with the recording module)")
