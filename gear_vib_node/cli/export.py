"""The verb of exports: ``export``, a dataset folder into Parquet, HDF5 or CWRU files.

Its formats and their help come from the registry (batch/export/__init__.py); the work
is batch/export/runner.py, which needs no numba: this module imports it only when the
verb runs.
"""

from __future__ import annotations

import argparse
import sys

from gear_vib_node.batch.export import FORMATS, names
from gear_vib_node.batch.export.kind import DTYPES
from gear_vib_node.cli.options import EXIT_INTERRUPTED


def _channel_list(text: str) -> tuple[str, ...]:
    """``a,b`` -> (a, b)."""
    return tuple(c.strip() for c in text.split(",") if c.strip())


def build(sub) -> None:
    """Add the verb's parser."""
    ex = sub.add_parser("export", help="a dataset folder as Parquet, HDF5 or CWRU .mat "
                        "files, with train/val/test splits (docs/DATASETS.md, Export)")
    ex.add_argument("dataset", metavar="DATASET_DIR", help="a folder of gear-vib dataset")
    # the registry checks the name (one line, as every other bad argument), not argparse
    ex.add_argument("--format", required=True, metavar="|".join(names()),
                    help="; ".join(f"{f.name}: {f.help}" for f in FORMATS))
    ex.add_argument("--out", required=True, metavar="PATH",
                    help="the export's folder (new; an export's is replaced with --force)")
    ex.add_argument("--force", action="store_true", help="replace --out if it is an export")
    ex.add_argument("--holdout", action="append", default=[], metavar="KEY=V1,V2",
                    help="members whose factor KEY has one of these values are test "
                         "(repeatable); default: split by replicate seed")
    ex.add_argument("--test", type=float, default=None, metavar="FRACTION",
                    help="without --holdout: the share of replicate seeds in test "
                         "(default 0.2; at least one seed)")
    ex.add_argument("--val", type=float, default=0.0, metavar="FRACTION",
                    help="the share of the other members in validation (default 0)")
    ex.add_argument("--skip-failed", action="store_true",
                    help="leave out members not done, with a warning (default: refuse)")
    ex.add_argument("--window-s", type=float, default=None, metavar="S",
                    help="parquet: a row per window of S seconds (default: a whole member)")
    ex.add_argument("--hop-s", type=float, default=None, metavar="S",
                    help="parquet: a window every S seconds (default: --window-s)")
    ex.add_argument("--rows-per-file", type=int, default=None, metavar="N",
                    help="parquet: a new part after N rows (default: ~256 MiB a part)")
    ex.add_argument("--dtype", default=None, metavar="|".join(DTYPES),
                    help="parquet, hdf5: the samples' type (default float32)")
    ex.add_argument("--channels", type=_channel_list, default=(), metavar="A,B",
                    help="parquet, hdf5: the channels (default: the sensor columns, "
                         "else the model's channels)")
    ex.add_argument("--rate", type=float, default=None, metavar="HZ",
                    help="cwru: 12000 or 48000 Hz (default 12000)")


def cmd_export(args: argparse.Namespace) -> int:
    """``gear-vib export``."""
    from gear_vib_node.batch.export.kind import Settings
    from gear_vib_node.batch.export.runner import export

    settings = Settings(args.dtype, args.window_s, args.hop_s, args.rows_per_file,
                        args.rate, args.channels)
    try:
        done = export(args.dataset, args.format, args.out, settings, args.holdout, args.val,
                      args.test, args.force, args.skip_failed)
    except KeyboardInterrupt:
        # the export's hidden folder is gone already (runner.export's finally)
        print(f"gear-vib: export interrupted; {args.out} was not written", file=sys.stderr)
        return EXIT_INTERRUPTED
    split = ", ".join(f"{n} {s}" for s, n in done.splits.items())
    print(f"wrote {done.out}: {sum(done.splits.values())} members ({split}) in "
          f"{done.files} {args.format} files", file=sys.stderr)
    return 0


VERBS = {"export": cmd_export}
