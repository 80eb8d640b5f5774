"""The verbs of many runs: ``sweep``, ``dataset`` and ``indicators``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gear_vib_node.batch.cluster import check_scheduler, reach_scheduler
from gear_vib_node.cli.options import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    add_param_options,
    resolve_params,
)
from gear_vib_node.errors import ParamError
from gear_vib_node.host.paths import IMAGE_SUFFIXES, check_output


def _build_sweep(sub) -> None:
    from gear_vib_node.batch.sweep import SWEEP_ATOL, SWEEP_RTOL

    sw = sub.add_parser("sweep", help="sweep one or two parameters: DTE statistics, period, "
                        "dominant frequency, Poincare points, optionally the LLE")
    sw.add_argument("--param", action="append", required=True, metavar="KEY",
                    help="key to sweep; give twice for a 2-D sweep")
    sw.add_argument("--start", action="append", type=float, required=True)
    sw.add_argument("--stop", action="append", type=float, required=True)
    sw.add_argument("--step", action="append", type=float, required=True)
    sw.add_argument("--transient-cycles", type=int, default=200, metavar="N",
                    help="mesh cycles run and discarded per point (default 200)")
    sw.add_argument("--record-cycles", type=int, default=100, metavar="M",
                    help="mesh cycles analysed per point (default 100)")
    sw.add_argument("--lyapunov", action="store_true", help="also estimate the LLE (slower)")
    sw.add_argument("--rtol", type=float, default=SWEEP_RTOL,
                    help=f"solver rtol for the sweep (default {SWEEP_RTOL:g}: Poincare "
                         "sections need cycle-to-cycle noise far below their tolerance)")
    sw.add_argument("--atol", type=float, default=SWEEP_ATOL,
                    help=f"solver atol in m (default {SWEEP_ATOL:g})")
    sw.add_argument("--out", required=True, metavar="results.csv")
    sw.add_argument("--plot", metavar="out.png", help="draw the bifurcation diagram")
    grp = sw.add_mutually_exclusive_group()
    grp.add_argument("--workers", type=int, default=None, metavar="N",
                     help="local Dask workers (default: one per core; 0 = no Dask)")
    grp.add_argument("--scheduler", metavar="tcp://host:8786",
                     help="an existing Dask scheduler instead of a local cluster")
    add_param_options(sw, scenario=True)


def _build_dataset(sub) -> None:
    ds = sub.add_parser("dataset", help="a labelled dataset from a spec: one file per member "
                        "and a manifest (docs/DATASETS.md), on Dask, resumable")
    ds.add_argument("--spec", required=True, metavar="spec.yaml",
                    help="the dataset spec: base, factors, replicates, duration, topics")
    ds.add_argument("--out", required=True, metavar="DIR", help="the dataset folder")
    ds.add_argument("--dry-run", action="store_true",
                    help="print the members, the simulated time, the disk and the time it "
                         "takes (one member is timed briefly); make nothing")
    grp = ds.add_mutually_exclusive_group()
    grp.add_argument("--workers", type=int, default=None, metavar="N",
                     help="local Dask workers (0 = in this process; default: in this "
                          "process where the members take less than a local cluster's "
                          "start-up would save, else one worker per core)")
    grp.add_argument("--scheduler", metavar="tcp://host:8786",
                     help="an existing Dask scheduler; DIR must be on a file system every "
                          "worker sees")
    ind = sub.add_parser("indicators", help="condition indicators (RMS, kurtosis, FM0, FM4, "
                         "NA4, M6A, M8A, ER, SER) and the bearing's envelope lines (BPFO, "
                         "BPFI, 2 BSF, in dB) of recordings, into a CSV")
    ind.add_argument("path", help="a recording (.mcap, .npz), a folder of them, or a "
                     "dataset's manifest.csv (its labels are copied into the rows)")
    ind.add_argument("--out", required=True, metavar="features.csv")
    ind.add_argument("--shaft", choices=("pinion", "gear"), default="pinion",
                     help="the shaft whose revolutions the TSA averages (default pinion)")
    ind.add_argument("--signals", action="append", default=[], metavar="NAME",
                     help="channels to analyse (repeatable; default: every sensor column "
                          "in m/s^2, else acc_y1 and acc_y2)")


def cmd_sweep(args: argparse.Namespace) -> int:
    """``gear-vib sweep``: parallel, resumable, with progress."""
    from gear_vib_node.batch.sweep import (
        SweepSettings,
        axes_from_args,
        print_progress,
        run_sweep,
        with_sweep_tolerances,
    )

    params = with_sweep_tolerances(resolve_params(args), args.rtol, args.atol)
    axes = axes_from_args(args.param, args.start, args.stop, args.step)
    for name, v, low in (("--transient-cycles", args.transient_cycles, 0),
                         ("--record-cycles", args.record_cycles, 2)):
        if not low <= v <= 1_000_000:
            raise ParamError(f"{name}: {v} is out of range; allowed [{low}, 1000000]")
    if args.workers is not None and not 0 <= args.workers <= 1024:
        raise ParamError(f"--workers: {args.workers} is out of range; allowed [0, 1024]")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    out = check_output(args.out, "--out", suffixes=(".csv",))
    if args.plot:
        check_output(args.plot, "--plot", suffixes=IMAGE_SUFFIXES, inputs=[out])
    settings = SweepSettings.of(params, axes, args.transient_cycles, args.record_cycles,
                                args.lyapunov)
    n_points = 1
    for a in axes:
        n_points *= len(a.values)
    if args.scheduler is not None:
        reach_scheduler(args.scheduler)
    print(f"gear-vib sweep: {n_points} points of {' x '.join(a.key for a in axes)} into "
          f"{out}", file=sys.stderr)
    done = run_sweep(params.to_json(), axes, out, args.transient_cycles, args.record_cycles,
                     args.lyapunov, args.workers, args.scheduler, print_progress, settings)
    print(f"computed {done} points ({n_points - done} were already in {out})",
          file=sys.stderr)
    if args.plot:
        from gear_vib_node.plots.sweeps import plot_sweep

        print(f"wrote {plot_sweep(out, Path(args.plot))}", file=sys.stderr)
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    """``gear-vib dataset``: check the spec and its members, then run them (or plan)."""
    from gear_vib_node.batch.dataset import DatasetStopError, print_progress, run_dataset
    from gear_vib_node.batch.dataset_plan import describe_plan, plan
    from gear_vib_node.batch.dataset_spec import DatasetSpec

    if args.workers is not None and not 0 <= args.workers <= 1024:
        raise ParamError(f"--workers: {args.workers} is out of range; allowed [0, 1024]")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    spec = DatasetSpec.read(args.spec)
    out = check_output(args.out, "--out", folder=True, inputs=[args.spec])
    if args.dry_run:
        print(describe_plan(spec, plan(spec, out, args.workers, args.scheduler)))
        return 0
    if args.scheduler is not None:
        reach_scheduler(args.scheduler)
    print(f"gear-vib dataset: {spec.member_count} members of {args.spec} into {out}",
          file=sys.stderr)

    def announce(where: str) -> None:
        print(f"  {where}", file=sys.stderr, flush=True)

    try:
        done, failed = run_dataset(spec, out, args.workers, args.scheduler, print_progress,
                                   announce)
    except DatasetStopError as exc:
        print(f"gear-vib: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"computed {done} members ({spec.member_count - done} were already done"
          f"{f'; {failed} failed: see the manifest' if failed else ''}); manifest "
          f"{out / 'manifest.csv'}", file=sys.stderr)
    return EXIT_FAILED if failed else 0


def cmd_indicators(args: argparse.Namespace) -> int:
    """``gear-vib indicators``: one row per file and signal."""
    from gear_vib_node.batch.features import write_features

    out = check_output(args.out, "--out", suffixes=(".csv",), inputs=[args.path])
    rows = write_features(Path(args.path), out, args.shaft, args.signals)
    print(f"wrote {args.out}: {rows} rows", file=sys.stderr)
    return 0


def build(sub) -> None:
    """Add the verbs' parsers."""
    _build_sweep(sub)
    _build_dataset(sub)


VERBS = {"sweep": cmd_sweep, "dataset": cmd_dataset, "indicators": cmd_indicators}
