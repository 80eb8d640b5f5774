"""HDF5 (h5py): one file, ``dataset.h5``, a group per member and the manifest as a table.

- ``/members/<id>`` (``/members/m00000`` ...): a group per member; its attributes are
  ``member``, ``split``, every label column of the manifest (typed) and ``parameters``
  (the member's resolved parameters, JSON). In it, one dataset per channel (float32, or
  float64 with ``--dtype float64``), chunked and compressed (gzip with shuffle, which
  MATLAB's ``h5read`` reads too), with the attributes ``unit``, ``sample_rate_hz`` and
  ``t0_s`` (the member time of its first sample, s).
- ``/manifest``: one dataset per column (``member``, ``split``, then the labels), one
  entry per member in the order of ``/members``; each carries its ``unit`` where it has
  one.
- The root's attribute ``gear_vib_node`` holds ``Plan.meta`` as JSON.

Members are whole (no windows): HDF5 readers slice a dataset as they read it. Groups keep
their creation order (``track_order``): members, channels and columns list in the order
above, not by name.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.batch.export.kind import ExportFormat, Plan

FILE = "dataset.h5"
CHUNK = 2**16  # samples a chunk: big enough to compress well, small enough to slice


class Hdf5(ExportFormat):
    """The HDF5 format (module docstring)."""

    name = "hdf5"
    help = "one HDF5 file: a group per member, a dataset per channel (h5py, MATLAB)"
    options = frozenset({"dtype", "channels"})

    def write(self, plan: Plan, folder: Path) -> dict[str, dict[str, str]]:
        """``dataset.h5`` (module docstring); member id -> the file and its group."""
        import h5py

        dtype = np.dtype(self.dtype(plan.settings))
        cells = {}
        with h5py.File(folder / FILE, "w", track_order=True) as f:
            f.attrs["gear_vib_node"] = json.dumps(plan.meta, default=str)
            members = f.create_group("members", track_order=True)
            for m, streams in plan.streams():
                g = members.create_group(m.id, track_order=True)
                for key, value in {"member": m.id, "split": m.split, **m.labels}.items():
                    g.attrs[key] = value
                g.attrs["parameters"] = json.dumps(m.params)
                for s in streams:
                    chunks = (min(s.values.size, CHUNK),) if s.values.size else None
                    d = g.create_dataset(s.name, data=s.values.astype(dtype), chunks=chunks,
                                         compression="gzip" if chunks else None,
                                         shuffle=bool(chunks))
                    d.attrs.update({"unit": s.unit, "sample_rate_hz": s.rate_hz,
                                    "t0_s": s.t0_s})
                cells[m.id] = {"export_file": FILE, "hdf5_group": g.name}
            self._manifest(f.create_group("manifest", track_order=True), plan)
        return cells

    def _manifest(self, group: Any, plan: Plan) -> None:
        """One dataset per column of the members' table."""
        import h5py

        text = h5py.string_dtype()
        group.create_dataset("member", data=[m.id for m in plan.members], dtype=text)
        group.create_dataset("split", data=[m.split for m in plan.members], dtype=text)
        for c, kind in plan.label_kinds.items():
            values = [m.labels[c] for m in plan.members]
            d = (group.create_dataset(c, data=values, dtype=text) if kind == "str"
                 else group.create_dataset(c, data=np.asarray(values)))
            if plan.label_units[c]:
                d.attrs["unit"] = plan.label_units[c]


FORMAT = Hdf5()
