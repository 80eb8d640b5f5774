"""The registry of export formats (``gear-vib export --format``): one module each, listed
here once, in the order of ``--help``.

Each module holds an ``ExportFormat`` subclass (kind.py) and ``FORMAT = ...``; the
command line takes its choices from ``names()`` and everything else asks ``get``. A
format imports its own library (pyarrow, h5py, scipy.io) only when it writes, so the
command line starts without them and a missing one is one line naming its extra.
"""

from __future__ import annotations

from gear_vib_node.batch.export import cwru, hdf5, parquet
from gear_vib_node.batch.export.kind import ExportFormat
from gear_vib_node.errors import UserError, shorten

FORMATS: tuple[ExportFormat, ...] = (parquet.FORMAT, hdf5.FORMAT, cwru.FORMAT)


def names() -> tuple[str, ...]:
    """The formats' names, in the registry's order."""
    return tuple(f.name for f in FORMATS)


def get(name: str) -> ExportFormat:
    """The format called ``name``, or one line naming the ones there are."""
    for f in FORMATS:
        if f.name == name:
            return f
    raise UserError(f"--format {shorten(name)}: unknown; allowed {', '.join(names())}")
