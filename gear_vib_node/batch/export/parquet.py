"""Parquet (pyarrow): one row per window of a member, in part files of a folder.

Columns: ``member``, ``split``, ``window`` (its index in the member), ``start_s`` (the
member time of its first sample, s), every label column of the manifest (typed: bool,
int64, float64 or string), then one ``list<float32>`` column per channel (``float64``
with ``--dtype float64``). A window is ``--window-s`` long and starts every ``--hop-s``
(default: the window; without ``--window-s`` a row is the whole member). Each channel's
field carries its unit and rate as field metadata; the schema's metadata key
``gear_vib_node`` holds ``Plan.meta`` as JSON.

Files: ``part-00000.parquet``, ``part-00001.parquet``, ... always in a folder, even when
there is one, so a reader's code does not change with the dataset's size. A part ends at
a member's end once it holds ``--rows-per-file`` rows (default: about 256 MiB of
samples), so a member's windows are in one part.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.batch.export.kind import ExportFormat, Member, Plan
from gear_vib_node.batch.export.members import Stream
from gear_vib_node.errors import UserError

PART = "part-{:05d}.parquet"
PART_BYTES = 256 * 2**20  # samples per part by default (bytes, before compression)
META_KEY = b"gear_vib_node"


def window_starts(streams: list[Stream], window_s: float | None, hop_s: float | None,
                  member: str) -> tuple[list[int], list[int], int]:
    """Per stream its window length and hop (samples), and the number of whole windows
    they all hold; without ``window_s`` one window, the whole member."""
    if window_s is None:
        return [s.values.size for s in streams], [1 for _ in streams], 1
    hop_s = window_s if hop_s is None else hop_s
    sizes = [max(1, round(window_s * s.rate_hz)) for s in streams]
    hops = [max(1, round(hop_s * s.rate_hz)) for s in streams]
    count = min((s.values.size - n) // h + 1 for s, n, h in zip(streams, sizes, hops,
                                                                  strict=True))
    if count < 1:
        short = min(streams, key=lambda s: s.values.size / s.rate_hz)
        raise UserError(f"--window-s {window_s:g}: longer than member {member} "
                        f"({short.values.size} samples of {short.name} at "
                        f"{short.rate_hz:g} Hz, {short.values.size / short.rate_hz:.6g} s)")
    return sizes, hops, count


class Parquet(ExportFormat):
    """The Parquet format (module docstring)."""

    name = "parquet"
    help = "a folder of Parquet parts, one row per window (pandas, polars, PyTorch, HF)"
    options = frozenset({"dtype", "window_s", "hop_s", "rows_per_file", "channels"})

    def check(self, plan: Plan, first: list[Stream]) -> None:
        """One rate per channel (a column's rate is in its metadata), and a window that
        fits the first member."""
        differ = [n for n, r in plan.rates.items() if r is None]
        if differ:
            raise UserError(f"--format parquet: the members record {differ[0]} at "
                            "different rates; allowed one rate per channel (export them "
                            "in groups, or as hdf5, which keeps a rate per member)")
        window_starts(first, plan.settings.window_s, plan.settings.hop_s, plan.members[0].id)

    def write(self, plan: Plan, folder: Path) -> dict[str, dict[str, str]]:
        """The parts (module docstring); member id -> its part."""
        import pyarrow.parquet as pq

        schema = self.schema(plan)
        dtype = np.dtype(self.dtype(plan.settings))
        limit = plan.settings.rows_per_file
        cells: dict[str, dict[str, str]] = {}
        writer, part, rows = None, -1, 0
        try:
            for m, streams in plan.streams():
                table = self._table(plan, m, streams, schema, dtype)
                if limit is None:  # from the first member's rows: about PART_BYTES a part
                    limit = max(1, PART_BYTES * table.num_rows // max(1, table.nbytes))
                if writer is None or rows >= limit:
                    if writer is not None:
                        writer.close()
                    part, rows = part + 1, 0
                    writer = pq.ParquetWriter(folder / PART.format(part), schema,
                                              compression="zstd")
                writer.write_table(table)
                rows += table.num_rows
                cells[m.id] = {"export_file": PART.format(part)}
        finally:
            if writer is not None:
                writer.close()
        return cells

    def schema(self, plan: Plan) -> Any:
        """The columns (module docstring), with units and rates as field metadata."""
        import pyarrow as pa

        kinds = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
                 "str": pa.string()}
        item = pa.float32() if self.dtype(plan.settings) == "float32" else pa.float64()
        fields = [pa.field("member", pa.string()), pa.field("split", pa.string()),
                  pa.field("window", pa.int32()),
                  pa.field("start_s", pa.float64(), metadata={"unit": "s"})]
        for c, k in plan.label_kinds.items():
            unit = plan.label_units[c]
            fields.append(pa.field(c, kinds[k], metadata={"unit": unit} if unit else None))
        for n in plan.channels:
            fields.append(pa.field(n, pa.list_(item), metadata={
                "unit": plan.units[n], "sample_rate_hz": repr(plan.rates[n])}))
        return pa.schema(fields, metadata={META_KEY: json.dumps(plan.meta, default=str)})

    def _table(self, plan: Plan, m: Member, streams: list[Stream], schema: Any,
               dtype: np.dtype) -> Any:
        """One member's rows."""
        import pyarrow as pa

        sizes, hops, count = window_starts(streams, plan.settings.window_s,
                                           plan.settings.hop_s, m.id)
        first = streams[0]
        columns: dict[str, Any] = {
            "member": [m.id] * count, "split": [m.split] * count,
            "window": np.arange(count, dtype=np.int32),
            "start_s": first.t0_s + np.arange(count) * hops[0] / first.rate_hz}
        columns.update({c: [m.labels[c]] * count for c in plan.label_kinds})
        for s, n, h in zip(streams, sizes, hops, strict=True):
            views = np.lib.stride_tricks.sliding_window_view(s.values, n)[::h][:count]
            values = pa.array(np.ascontiguousarray(views, dtype=dtype).ravel())
            offsets = pa.array(np.arange(count + 1, dtype=np.int32) * n, pa.int32())
            columns[s.name] = pa.ListArray.from_arrays(offsets, values)
        return pa.table({f.name: columns[f.name] for f in schema}, schema=schema)


FORMAT = Parquet()
