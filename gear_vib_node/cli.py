"""The ``gear-vib`` command line.

Every failure the user can cause (a bad key, value, file or path) ends with exit code 2
and one clear line on stderr (errors.UserError, caught by type); nothing is half-written.
Warnings reach the user as one line each. A closed pipe (``gear-vib info x | head``) ends
the command quietly.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.keys.run import COMPRESSION_NAMES
from gear_vib_node.config.params import Params
from gear_vib_node.config.presets import DEFAULT_PRESET, PRESETS
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.schema.tree import parse_assignment

EXIT_USAGE = 2
EXIT_FAILED = 1
COMMANDS = ("simulate", "run", "topics", "echo", "param", "params", "info", "recover",
            "replay", "sweep", "dataset", "indicators", "plot", "stiffness")


def _add_param_options(parser: argparse.ArgumentParser, scenario: bool = False) -> None:
    parser.add_argument("--preset", default=DEFAULT_PRESET, choices=sorted(PRESETS),
                        help=f"parameter preset (default {DEFAULT_PRESET})")
    if scenario:
        parser.add_argument("--scenario", metavar="F.yaml",
                            help="a timeline of live changes at simulated times (README, "
                                 "scenarios/); sets scenario.file")
    parser.add_argument("--params-file", action="append", default=[], metavar="F",
                        help="YAML parameter file, nested or ROS ros__parameters form "
                             "(repeatable; later files win)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. operating.speed_rpm=1200 "
                             "(repeatable; wins over files)")


def resolve_params(args: argparse.Namespace) -> Params:
    """Defaults -> preset -> files -> --set, validated."""
    overrides = dict(parse_assignment(a) for a in args.set)
    if getattr(args, "scenario", None):
        overrides["scenario.file"] = args.scenario
    return Params.resolve(args.preset, args.params_file, overrides)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: allowed an integer of at least 1")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text}: allowed a port number in [0, 65535]")
    return value


def _build_simulate(sub) -> None:
    sim = sub.add_parser("simulate", help="run offline, as fast as possible, into a file")
    sim.add_argument("--duration", type=float, required=True, metavar="S",
                     help="simulated seconds of output (0, 1e6]")
    sim.add_argument("--out", metavar="FILE.npz|FILE.mcap",
                     help="output file: .npz (arrays) or .mcap (the node's messages); a "
                          "missing folder is created (required unless --foxglove)")
    sim.add_argument("--foxglove", type=_port, nargs="?", const=8765, metavar="PORT",
                     help="also serve every topic live to the Foxglove app on "
                          "ws://127.0.0.1:PORT (default 8765; 0 = any free port), paced at "
                          "realtime.factor; needs foxglove-sdk")
    sim.add_argument("--transient", type=float, default=0.0, metavar="S",
                     help="simulated seconds to run and discard before output (default 0)")
    sim.add_argument("--start-time", metavar="T",
                     help="the wall-clock time of t = 0 in the recording (ISO 8601 UTC or "
                          "Unix seconds; default: now)")
    sim.add_argument("--quiet", action="store_true", help="no progress or summary")
    _add_param_options(sim, scenario=True)


def _build_ros(sub) -> None:
    node = sub.add_parser("run", help="start the ROS 2 node (arguments after --ros-args go "
                          "to ROS: -r __ns:=/gear, -p key:=value, --params-file F)")
    _add_param_options(node, scenario=True)

    top = sub.add_parser("topics", help="list what the node publishes: types and QoS")
    top.add_argument("--wait", type=float, default=5.0, metavar="S",
                     help="longest wait for discovery to settle (default 5 s)")
    top.add_argument("--all", action="store_true", help="include /rosout and friends")
    top.add_argument("--doc", action="store_true",
                     help="print msgs_doc/README.md generated from msgs_doc/topics.yaml")

    echo = sub.add_parser("echo", help="subscribe to a topic and print a compact live view")
    echo.add_argument("topic", help="topic name, e.g. dte, /gear/acceleration, /diagnostics")
    echo.add_argument("--interval", type=float, default=1.0, metavar="S",
                      help="print every S seconds (default 1)")
    echo.add_argument("--count", type=_positive_int, default=None, metavar="N",
                      help="stop after N messages (N >= 1)")
    echo.add_argument("--duration", type=float, default=0.0, metavar="S",
                      help="stop after S seconds")
    echo.add_argument("--wait", type=float, default=5.0, metavar="S",
                      help="discovery time before subscribing (default 5 s)")

    par = sub.add_parser("param", help="get, set, list or describe a running node's "
                         "parameters (what `ros2 param` does)")
    par.add_argument("action", choices=("list", "get", "set", "describe"))
    par.add_argument("node", help="the node, e.g. /gear_vib_node")
    par.add_argument("key", nargs="?", help="the parameter (get, set, describe)")
    par.add_argument("value", nargs="?", help="the new value (set), YAML: 1200, true, [0.1]")
    par.add_argument("--timeout", type=float, default=10.0, metavar="S")


def _build_recording(sub) -> None:
    inf = sub.add_parser("info", help="what a recording holds: topics, counts, sample span, "
                         "start time, parameters, size, compression")
    inf.add_argument("path", help="an .mcap file, a split set or a recording directory")

    rec = sub.add_parser("recover", help="repair a recording whose writer was killed: a "
                         "clean copy of a file, or a bag directory repaired in place")
    rec.add_argument("path", help="the damaged .mcap file, split set or bag directory")
    rec.add_argument("--out", help="the copy (default: <name>.recovered.mcap; a bag is "
                     "repaired in place)")
    rec.add_argument("--compression", choices=COMPRESSION_NAMES, default="zstd")
    rec.add_argument("--force", action="store_true", help="overwrite --out if it exists")

    rep = sub.add_parser("replay", help="publish a recording on its topics (like ros2 bag "
                         "play)")
    rep.add_argument("path", help="an .mcap file, a split set or a recording directory")
    rep.add_argument("--rate", type=float, default=1.0, help="time scale (default 1)")
    rep.add_argument("--loop", action="store_true", help="start again at the end")
    rep.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    rep.add_argument("--clock", action="store_true", help="publish /clock (log time)")
    rep.add_argument("--reliable", action="store_true",
                     help="publish every topic reliable, whatever was recorded")
    rep.add_argument("--delay", type=float, default=1.0, metavar="S",
                     help="wait up to S seconds for every topic to have a subscriber "
                          "before the first message (default 1)")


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
    _add_param_options(sw, scenario=True)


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
                     help="local Dask workers (default: one per core; 0 = no Dask)")
    grp.add_argument("--scheduler", metavar="tcp://host:8786",
                     help="an existing Dask scheduler; DIR must be on a file system every "
                          "worker sees")
    ind = sub.add_parser("indicators", help="condition indicators (RMS, kurtosis, FM0, FM4, "
                         "NA4, M6A, M8A, ER, SER) of recordings, into a CSV")
    ind.add_argument("path", help="a recording (.mcap, .npz), a folder of them, or a "
                     "dataset's manifest.csv (its labels are copied into the rows)")
    ind.add_argument("--out", required=True, metavar="features.csv")
    ind.add_argument("--shaft", choices=("pinion", "gear"), default="pinion",
                     help="the shaft whose revolutions the TSA averages (default pinion)")
    ind.add_argument("--signals", action="append", default=[], metavar="NAME",
                     help="channels to analyse (repeatable; default: every sensor column "
                          "in m/s^2, else acc_y1 and acc_y2)")


def _build_plot(sub) -> None:
    pl = sub.add_parser("plot", help="draw figures from an .npz, .mcap or sweep .csv")
    pl.add_argument("path")
    pl.add_argument("--what", default="all",
                    choices=("time", "phase", "poincare", "fft", "orders", "waterfall",
                             "bifurcation", "dte_max", "all"))
    pl.add_argument("--channels", metavar="A,B,...",
                    help="channels of the time and fft figures, the first one of the "
                         "order map (default dte_loa), e.g. acc_y2,mesh_force")
    pl.add_argument("--start", type=float, metavar="S", help="from this time (s)")
    pl.add_argument("--end", type=float, metavar="S", help="up to this time (s)")
    pl.add_argument("--out", required=True, metavar="DIR")


def _build_stiffness(sub) -> None:
    st = sub.add_parser("stiffness", help="the mesh stiffness over one mesh period (or one "
                        "pinion revolution): both models, per tooth pair and in total")
    st.add_argument("--points", type=_positive_int, default=200, metavar="N",
                    help="points per mesh period (default 200)")
    st.add_argument("--revolution", action="store_true",
                    help="over one pinion revolution instead of one mesh period (with a "
                         "tooth fault: always over one revolution of the faulty gear, "
                         "beside the healthy pair)")
    st.add_argument("--out", metavar="F.csv", help="write the curves as CSV")
    st.add_argument("--plot", metavar="F.png", help="draw both models (TVMS)")
    st.add_argument("--json", action="store_true",
                    help="print one JSON object: contact_ratio, k_min, k_max, k_mean, "
                         "k_hertz (N/m), ...")
    _add_param_options(st)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gear-vib``."""
    parser = argparse.ArgumentParser(
        prog="gear-vib",
        description="Helical gear pair vibration (Mo et al. 2025, 7-DOF model).")
    sub = parser.add_subparsers(dest="command", required=True)
    _build_simulate(sub)
    _build_ros(sub)
    _build_recording(sub)
    _build_sweep(sub)
    _build_dataset(sub)
    _build_plot(sub)
    _build_stiffness(sub)
    par = sub.add_parser("params", help="list every parameter: value, unit, range, meaning")
    par.add_argument("--format", choices=("table", "yaml", "json", "markdown"),
                     default="table", help="markdown is docs/PARAMETERS.md")
    _add_param_options(par)
    return parser


def _one_line_warnings(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"gear-vib: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if argv[:1] == ["run"] and "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    args = build_parser().parse_args(argv)
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warnings
    try:
        return _dispatch(args, ros_args)
    except UserError as exc:
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # the reader went away (| head): stop quietly, and keep Python's exit flush quiet
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    finally:
        warnings.showwarning = shown


def _dispatch(args: argparse.Namespace, ros_args: list[str]) -> int:
    commands = {"simulate": cmd_simulate, "params": cmd_params, "topics": cmd_topics,
                "sweep": cmd_sweep, "plot": cmd_plot, "info": cmd_info,
                "recover": cmd_recover, "replay": cmd_replay, "echo": cmd_echo,
                "param": cmd_param, "stiffness": cmd_stiffness, "dataset": cmd_dataset,
                "indicators": cmd_indicators}
    if args.command == "run":
        return cmd_run(args, ros_args)
    return commands[args.command](args)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``gear-vib simulate``: check, run and write the file, with progress and a summary."""
    from gear_vib_node.config.scenario import scenario_of
    from gear_vib_node.contract.runmeta import parse_start_time
    from gear_vib_node.model.feasibility import check as check_feasible
    from gear_vib_node.numerics.dopri5 import SolverError
    from gear_vib_node.recording.writer import RecorderError
    from gear_vib_node.runtime.offline import run_offline
    from gear_vib_node.runtime.outlets import outlet_for
    from gear_vib_node.runtime.resources import (
        aliasing_warning,
        check_duration,
        check_fits,
        check_output_path,
        estimate,
    )

    check_duration("--duration", args.duration)
    check_duration("--transient", args.transient, allow_zero=True)
    start_ns = time.time_ns()
    if args.start_time is not None:
        try:
            start_ns = parse_start_time(args.start_time)
        except ValueError as exc:
            raise UserError(f"--start-time {exc}") from exc
    params = resolve_params(args)
    if args.out is None and args.foxglove is None:
        raise UserError("simulate: give --out FILE (or --foxglove to serve it live)")
    outlets, est = [], None
    out = Path(args.out) if args.out is not None else None
    if out is not None:
        outlets.append(outlet_for(out, params))
        check_output_path(out)
        est = estimate(params, args.duration, out.suffix.lower().lstrip("."))
        check_fits(est, out, int(params["record.min_free_mb"] * 1e6) if out.suffix.lower()
                   == ".mcap" else 0)
    check_feasible(params)  # before anything is made: a refused run leaves nothing
    if args.foxglove is not None:
        from gear_vib_node.viewing.foxglove import FoxgloveOutlet

        outlets.append(FoxgloveOutlet(params, args.foxglove))
    stop = getattr(scenario_of(params), "stop_at", None)
    if stop is not None and stop < args.transient + args.duration and not args.quiet:
        print(f"gear-vib: note: the scenario stops the run at {stop:g} s", file=sys.stderr)
    warn = aliasing_warning(params)
    if warn:
        print(f"gear-vib: warning: {warn}", file=sys.stderr)
    progress = None if args.quiet else _progress_printer(args.duration, args.transient)
    if not args.quiet:
        what = est.describe() if est is not None else "serving live"
        print(f"gear-vib: {what}; compiling and settling ({params['model.kind']} "
              f"model, {params['operating.speed_rpm']:g} rpm, "
              f"{params['operating.pinion_torque']:g} N*m) ...", file=sys.stderr)
    try:
        summary = run_offline(params, args.duration, outlets, args.transient, progress,
                              start_ns, _announce if args.foxglove is not None else None)
    except (SolverError, RecorderError) as exc:
        kept = (" (the recording is finished up to there)" if out is not None
                and out.suffix.lower() == ".mcap" and out.exists() else "")
        print(f"\ngear-vib: error: {exc}{kept}", file=sys.stderr)
        return EXIT_FAILED
    if not args.quiet:
        print(file=sys.stderr)
        _print_summary(summary, out)
    return 0


def _announce(outlet) -> None:
    """Say where a live outlet serves, once it is open."""
    url = getattr(outlet, "url", None)
    if url is not None:
        print(f"gear-vib: serving on {url}: in Foxglove, Open connection, "
              "Foxglove WebSocket, that URL (layouts/foxglove.json lays it out)",
              file=sys.stderr, flush=True)


def _progress_printer(duration: float, transient: float):
    """A progress callback: an updating line on a terminal, sparse lines otherwise."""
    tty = sys.stderr.isatty()
    state = {"last": -1.0}

    def show(phase: str, fraction: float, wall: float) -> None:
        now = time.monotonic()
        if fraction < 1.0 and now - state["last"] < (0.5 if tty else 5.0):
            return
        state["last"] = now
        total = duration if phase == "output" else transient
        rtf = fraction * total / wall if wall > 0 else 0.0
        eta = wall * (1 - fraction) / fraction if fraction > 0 else 0.0
        line = (f"  {phase:9s} {fraction * 100:5.1f} %  {fraction * total:8.3f} / {total:g} s "
                f"simulated  {rtf:6.1f}x real time  eta {eta:5.1f} s")
        print("\r" + line if tty else line, end="" if tty else "\n", file=sys.stderr,
              flush=True)

    return show


def _print_summary(summary, out: Path | None) -> None:
    s = summary
    where = f"wrote {out}" if out is not None else "served"
    print(f"{where}: {s.samples} samples, {s.simulated_s:.4g} s simulated")
    print(f"set-up (compile, equilibrium, transient) {s.setup_wall_s:.2f} s; "
          f"run {s.wall_s:.2f} s = {s.realtime_factor:.1f}x real time; "
          f"{s.solver['steps']} steps, {s.solver['rejected']} rejected")
    if s.steady is not None:
        state = "reached" if s.steady.converged else "NOT reached"
        print(f"steady state {state} after {s.steady.cycles} mesh cycles "
              f"(last difference {s.steady.last_difference_m:.3g} m)")
    print(s.stats.table())


def cmd_run(args: argparse.Namespace, ros_args: list[str]) -> int:
    """``gear-vib run``: the node, until SIGINT/SIGTERM."""
    from gear_vib_node.config.scenario import scenario_of
    from gear_vib_node.ros.node import check_ros_args, run

    overrides = dict(parse_assignment(a) for a in args.set)
    if args.scenario:
        overrides["scenario.file"] = args.scenario
    # fail fast, before ROS starts: the parameters and the scenario
    scenario_of(Params.resolve(args.preset, args.params_file, overrides))
    check_ros_args(ros_args)
    return run(overrides, ros_args, args.preset, args.params_file)


def cmd_topics(args: argparse.Namespace) -> int:
    """``gear-vib topics``: the live graph, or with --doc the generated msgs_doc page."""
    if args.doc:
        from gear_vib_node.pages.msgs_doc import render_readme

        print(render_readme(), end="")
        return 0
    from gear_vib_node.ros.tools import cmd_topics as topics

    return topics(args.wait, args.all)


def cmd_echo(args: argparse.Namespace) -> int:
    """``gear-vib echo``."""
    from gear_vib_node.ros.tools import cmd_echo as echo

    return echo(args.topic, args.interval, args.count or 0, args.duration, args.wait)


def cmd_param(args: argparse.Namespace) -> int:
    """``gear-vib param``: a running node's parameters."""
    from gear_vib_node.ros.tools import cmd_param as param

    if args.action in ("get", "set", "describe") and not args.key:
        raise UserError(f"param {args.action}: give the parameter, e.g. "
                        f"gear-vib param {args.action} /gear_vib_node operating.speed_rpm")
    if args.action == "set" and args.value is None:
        raise UserError("param set: give the value, e.g. gear-vib param set /gear_vib_node "
                        "operating.speed_rpm 1200")
    return param(args.action, args.node, args.key, args.value, args.timeout)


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
    out = Path(args.out)
    settings = SweepSettings.of(params, axes, args.transient_cycles, args.record_cycles,
                                args.lyapunov)
    n_points = 1
    for a in axes:
        n_points *= len(a.values)
    print(f"gear-vib sweep: {n_points} points of {' x '.join(a.key for a in axes)} into "
          f"{out}", file=sys.stderr)
    done = run_sweep(params.to_json(), axes, out, args.transient_cycles, args.record_cycles,
                     args.lyapunov, args.workers, args.scheduler, print_progress, settings)
    print(f"computed {done} points ({n_points - done} were already in {out})",
          file=sys.stderr)
    if args.plot:
        from gear_vib_node.plots import plot_sweep

        print(f"wrote {plot_sweep(out, Path(args.plot))}", file=sys.stderr)
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    """``gear-vib dataset``: check the spec and its members, then run them (or plan)."""
    from gear_vib_node.batch.dataset import (
        DatasetSpec,
        describe_plan,
        plan,
        print_progress,
        run_dataset,
    )

    if args.workers is not None and not 0 <= args.workers <= 1024:
        raise ParamError(f"--workers: {args.workers} is out of range; allowed [0, 1024]")
    spec = DatasetSpec.read(args.spec)
    out = Path(args.out)
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if args.dry_run:
        print(describe_plan(spec, plan(spec, out, max(workers, 1)), max(workers, 1)))
        return 0
    print(f"gear-vib dataset: {spec.member_count} members of {args.spec} into {out}",
          file=sys.stderr)
    done, failed = run_dataset(spec, out, args.workers, args.scheduler, print_progress)
    print(f"computed {done} members ({spec.member_count - done} were already done"
          f"{f'; {failed} failed: see the manifest' if failed else ''}); manifest "
          f"{out / 'manifest.csv'}", file=sys.stderr)
    return EXIT_FAILED if failed else 0


def cmd_indicators(args: argparse.Namespace) -> int:
    """``gear-vib indicators``: one row per file and signal."""
    from gear_vib_node.batch.features import write_features

    rows = write_features(Path(args.path), Path(args.out), args.shaft, args.signals)
    print(f"wrote {args.out}: {rows} rows", file=sys.stderr)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """``gear-vib plot``: figures into a directory."""
    from gear_vib_node.plots import plot_file

    channels = [c.strip() for c in args.channels.split(",")] if args.channels else None
    try:
        paths = plot_file(Path(args.path), args.what, Path(args.out), channels=channels,
                          start=args.start, end=args.end)
    except (ValueError, ImportError, FileNotFoundError) as exc:
        raise UserError(str(exc)) from exc
    for p in paths:
        print(f"wrote {p}")
    return 0


def cmd_stiffness(args: argparse.Namespace) -> int:
    """``gear-vib stiffness``: curves, figures, CSV and plot."""
    import json

    from gear_vib_node.analysis.stiffness import stiffness_report, write_csv

    if args.points > 100_000:
        raise ParamError(f"--points: {args.points} is out of range; allowed [1, 100000]")
    params = resolve_params(args)
    report = stiffness_report(params, args.points, args.revolution)
    if args.out:
        write_csv(report, Path(args.out), params["gear.teeth_pinion"])
    if args.plot:
        from gear_vib_node.plots import operating_point, plot_stiffness

        try:
            plot_stiffness(report, Path(args.plot), operating_point(params))
        except ImportError as exc:
            raise UserError(str(exc)) from exc
    if args.json:
        print(json.dumps(report.figures, indent=1))
        return 0
    f = report.figures
    print(f"mesh stiffness ({f['model']}) over one mesh period at nominal geometry: "
          f"min {f['k_min']:.4e}, max {f['k_max']:.4e}, mean {f['k_mean']:.4e} N/m "
          f"(ripple {100 * f['ripple']:.1f} %)")
    print(f"contact ratio {f['contact_ratio']:.4f} (overlap {f['overlap_ratio']:.4f}); "
          f"{f['pairs_min']}-{f['pairs_max']} pairs in contact; Hertz, one pair over the face: "
          f"{f['k_hertz']:.4e} N/m")
    print(f"ISO 6336-1 c_gamma_alpha L = {f['k_mean_iso6336']:.4e} N/m; potential energy / "
          f"ISO = {f['pe_over_iso']:.3f}")
    if "fault" in f:
        d = f["fault"]
        at = d["pinion_angle_deg"] if d["revolution_of"] == "pinion" else d["gear_angle_deg"]
        load = (f" (secant, at the nominal mesh force {d['nominal_mesh_force_n']:.0f} N)"
                if d["secant"] else "")
        print(f"{'; '.join(d['faults'])}: over one {d['revolution_of']} revolution the "
              f"stiffness drops at most {d['largest_drop']:.4e} N/m "
              f"({100 * d['largest_drop_share']:.2f} %) at {at:.2f} deg, pinion tooth "
              f"{d['pinion_tooth']} with gear tooth {d['gear_tooth']}{load}; mean drop "
              f"{100 * d['mean_drop_share']:.3f} %")
    for path in (args.out, args.plot):
        if path:
            print(f"wrote {path}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    """``gear-vib info``."""
    from gear_vib_node.recording.tools import info

    print(info(args.path).render())
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    """``gear-vib recover``: a clean copy, or a bag repaired in place."""
    from gear_vib_node.recording.tools import recover

    n, files = recover(Path(args.path), Path(args.out) if args.out else None,
                       args.compression, args.force)
    where = args.out or args.path
    print(f"recovered {where}: {n} messages from {files} file(s)")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """``gear-vib replay``."""
    from gear_vib_node.ros.replay import replay

    if not args.rate > 0:
        raise ParamError(f"--rate: {args.rate:g} is out of range; allowed (0, inf)")
    return replay(args.path, args.rate, args.loop, args.topics, args.clock, args.reliable,
                  args.delay)


def cmd_params(args: argparse.Namespace) -> int:
    """``gear-vib params``: every key with its resolved value, unit, range, description."""
    import json

    import yaml

    from gear_vib_node.schema.tree import unflatten

    params = resolve_params(args)
    if args.format == "json":
        print(json.dumps(params.values, indent=2, sort_keys=True))
    elif args.format == "markdown":
        print(parameters_markdown(params), end="")
    elif args.format == "yaml":
        print(yaml.safe_dump(unflatten(params.values), sort_keys=True), end="")
    else:
        print(f"{'key':40s} {'value':>14s} {'unit':9s} {'live':4s} {'range':24s} description")
        for key, spec in SCHEMA.items():
            live = "live" if spec.live else "    "
            print(f"{key:40s} {_show(params[key]):>14s} {spec.unit:9s} {live} "
                  f"{spec.range_text():24s} {spec.description}")
    return 0


def parameters_markdown(params: Params) -> str:
    """The parameter reference (docs/PARAMETERS.md), generated from the schema."""
    lines = [
        "# Parameters",
        "",
        "Generated from the schema by `gear-vib params --format markdown`; a test keeps it",
        "current. Live keys may change while the node streams; the others are read-only",
        "there. Units are SI unless the key's suffix says otherwise.",
        "",
        "| key | type | default | unit | range | live | description |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, spec in SCHEMA.items():
        live = "yes" if spec.live else ""
        lines.append(f"| `{key}` | {spec.type} | {_show(params[key])} | {spec.unit} | "
                     f"{spec.range_text()} | {live} | {spec.description} |")
    return "\n".join(lines) + "\n"


def _show(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
