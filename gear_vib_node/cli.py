"""The ``gear-vib`` command line: simulate, params (the node, recording and analysis
commands join here as they land).

Every failure the user can cause (a bad key, value, file or path) ends with exit code 2
and one clear line on stderr; nothing is half-written.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from gear_vib_node.params import SCHEMA, ParamError, Params, parse_assignment
from gear_vib_node.presets import DEFAULT_PRESET, PRESETS

EXIT_USAGE = 2
COMMANDS = ("simulate", "run", "topics", "echo", "params", "info", "recover", "replay",
            "sweep", "plot")


def _add_param_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default=DEFAULT_PRESET, choices=sorted(PRESETS),
                        help=f"parameter preset (default {DEFAULT_PRESET})")
    parser.add_argument("--params-file", action="append", default=[], metavar="F",
                        help="YAML parameter file, nested or ROS ros__parameters form "
                             "(repeatable; later files win)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. operating.speed_rpm=1200 "
                             "(repeatable; wins over files)")


def resolve_params(args: argparse.Namespace) -> Params:
    """Defaults -> preset -> files -> --set, validated."""
    overrides = dict(parse_assignment(a) for a in args.set)
    return Params.resolve(args.preset, args.params_file, overrides)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gear-vib``."""
    parser = argparse.ArgumentParser(
        prog="gear-vib",
        description="Helical gear pair vibration (Mo et al. 2025, 7-DOF model).")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run offline, as fast as possible, into a file")
    sim.add_argument("--duration", type=float, required=True, metavar="S",
                     help="simulated seconds of output")
    sim.add_argument("--out", required=True, metavar="FILE.npz|FILE.mcap",
                     help="output file: .npz (arrays) or .mcap (the node's messages)")
    sim.add_argument("--transient", type=float, default=0.0, metavar="S",
                     help="simulated seconds to run and discard before output (default 0)")
    sim.add_argument("--quiet", action="store_true", help="no progress or summary")
    _add_param_options(sim)

    node = sub.add_parser("run", help="start the ROS 2 node (arguments after --ros-args go "
                          "to ROS: -r __ns:=/gear, -p key:=value, --params-file F)")
    _add_param_options(node)

    top = sub.add_parser("topics", help="list what the node publishes: types and QoS")
    top.add_argument("--wait", type=float, default=2.0, metavar="S",
                     help="discovery time (default 2 s)")
    top.add_argument("--all", action="store_true", help="include /rosout and friends")
    top.add_argument("--doc", action="store_true",
                     help="print msgs_doc/README.md generated from msgs_doc/topics.yaml")

    echo = sub.add_parser("echo", help="subscribe to a topic and print a compact live view")
    echo.add_argument("topic", help="topic name, e.g. dte, /gear/acceleration, /diagnostics")
    echo.add_argument("--interval", type=float, default=1.0, metavar="S",
                      help="print every S seconds (default 1)")
    echo.add_argument("--count", type=int, default=0, help="stop after N messages")
    echo.add_argument("--duration", type=float, default=0.0, metavar="S",
                      help="stop after S seconds")
    echo.add_argument("--wait", type=float, default=5.0, metavar="S",
                      help="discovery time before subscribing (default 5 s)")

    inf = sub.add_parser("info", help="what a recording holds: topics, counts, duration, "
                         "parameters, size, compression")
    inf.add_argument("path", help="an .mcap file, a split set or a recording directory")

    rec = sub.add_parser("recover", help="write a clean, indexed copy of a recording whose "
                         "writer was killed")
    rec.add_argument("path", help="the damaged .mcap file (or split set)")
    rec.add_argument("--out", help="the copy (default: <name>.recovered.mcap)")
    rec.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd")
    rec.add_argument("--force", action="store_true", help="overwrite --out if it exists")

    rep = sub.add_parser("replay", help="publish a recording on its topics (like ros2 bag "
                         "play)")
    rep.add_argument("path", help="an .mcap file, a split set or a recording directory")
    rep.add_argument("--rate", type=float, default=1.0, help="time scale (default 1)")
    rep.add_argument("--loop", action="store_true", help="start again at the end")
    rep.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    rep.add_argument("--clock", action="store_true", help="publish /clock (simulation time)")
    rep.add_argument("--reliable", action="store_true",
                     help="publish every topic reliable, whatever was recorded")
    rep.add_argument("--delay", type=float, default=1.0, metavar="S",
                     help="wait up to S seconds for every topic to have a subscriber "
                          "before the first message (default 1)")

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
    sw.add_argument("--rtol", type=float, default=1e-7,
                    help="solver rtol for the sweep (default 1e-7: Poincare sections need "
                         "cycle-to-cycle noise far below their tolerance)")
    sw.add_argument("--atol", type=float, default=1e-11, help="solver atol in m (default 1e-11)")
    sw.add_argument("--out", required=True, metavar="results.csv")
    sw.add_argument("--plot", metavar="out.png", help="draw the bifurcation diagram")
    grp = sw.add_mutually_exclusive_group()
    grp.add_argument("--workers", type=int, default=None, metavar="N",
                     help="local Dask workers (default: one per core; 0 = no Dask)")
    grp.add_argument("--scheduler", metavar="tcp://host:8786",
                     help="an existing Dask scheduler instead of a local cluster")
    _add_param_options(sw)

    pl = sub.add_parser("plot", help="draw figures from an .npz, .mcap or sweep .csv")
    pl.add_argument("path")
    pl.add_argument("--what", default="all",
                    choices=("time", "phase", "poincare", "fft", "waterfall", "bifurcation",
                             "dte_max", "all"))
    pl.add_argument("--out", required=True, metavar="DIR")

    par = sub.add_parser("params", help="list every parameter: value, unit, range, meaning")
    par.add_argument("--format", choices=("table", "yaml", "json", "markdown"),
                     default="table", help="markdown is docs/PARAMETERS.md")
    _add_param_options(par)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if argv[:1] == ["run"]:
        from gear_vib_node.node import split_ros_args

        argv, ros_args = split_ros_args(argv)
    args = build_parser().parse_args(argv)
    try:
        if args.command == "simulate":
            return cmd_simulate(args)
        if args.command == "params":
            return cmd_params(args)
        if args.command == "run":
            return cmd_run(args, ros_args)
        if args.command == "topics":
            return cmd_topics(args)
        if args.command == "sweep":
            return cmd_sweep(args)
        if args.command == "plot":
            return cmd_plot(args)
        if args.command in ("info", "recover", "replay"):
            return cmd_recording(args)
        if args.command == "echo":
            from gear_vib_node.rostools import cmd_echo

            return cmd_echo(args.topic, args.interval, args.count, args.duration, args.wait)
    except ParamError as exc:
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:  # RecordingError and friends: bad input files
        if type(exc).__name__ not in ("RecordingError",):
            raise
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_USAGE


def _check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    if value < 0 or (value == 0 and not allow_zero) or value != value:
        bound = "[0, inf)" if allow_zero else "(0, inf)"
        raise ParamError(f"{name}: {value:g} s is out of range; allowed {bound} s")


def cmd_simulate(args: argparse.Namespace) -> int:
    """``gear-vib simulate``: run and write the file, with progress and a summary."""
    from gear_vib_node.offline import run_offline
    from gear_vib_node.outlets import outlet_for

    _check_positive("--duration", args.duration)
    _check_positive("--transient", args.transient, allow_zero=True)
    params = resolve_params(args)
    try:
        outlet = outlet_for(args.out, params)
    except ValueError as exc:
        raise ParamError(str(exc)) from exc
    progress = None if args.quiet else _progress_printer(args.duration)
    if not args.quiet:
        print(f"gear-vib: compiling and settling ({params['model.kind']} model, "
              f"{params['operating.speed_rpm']:g} rpm, {params['operating.pinion_torque']:g} "
              "N*m) ...", file=sys.stderr)
    summary = run_offline(params, args.duration, [outlet], args.transient, progress)
    if not args.quiet:
        print(file=sys.stderr)
        _print_summary(summary, Path(args.out))
    return 0


def _progress_printer(duration: float):
    """A progress callback: an updating line on a terminal, sparse lines otherwise."""
    tty = sys.stderr.isatty()
    state = {"last": -1.0}

    def show(fraction: float, wall: float) -> None:
        now = time.monotonic()
        if fraction < 1.0 and now - state["last"] < (0.5 if tty else 5.0):
            return
        state["last"] = now
        rtf = fraction * duration / wall if wall > 0 else 0.0
        eta = wall * (1 - fraction) / fraction if fraction > 0 else 0.0
        line = (f"  {fraction * 100:5.1f} %  {fraction * duration:8.3f} / {duration:g} s "
                f"simulated  {rtf:6.1f}x real time  eta {eta:5.1f} s")
        print("\r" + line if tty else line, end="" if tty else "\n", file=sys.stderr,
              flush=True)

    return show


def _print_summary(summary, out: Path) -> None:
    s = summary
    print(f"wrote {out}: {s.samples} samples, {s.simulated_s:.4g} s simulated")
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
    from gear_vib_node.node import run

    overrides = dict(parse_assignment(a) for a in args.set)
    Params.resolve(args.preset, args.params_file, overrides)  # fail fast, before ROS starts
    return run(overrides, ros_args, args.preset, args.params_file)


def cmd_topics(args: argparse.Namespace) -> int:
    """``gear-vib topics``: the live graph, or with --doc the generated msgs_doc page."""
    if args.doc:
        from gear_vib_node.msgs_doc import render_readme

        print(render_readme(), end="")
        return 0
    from gear_vib_node.rostools import cmd_topics as topics

    return topics(args.wait, args.all)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``gear-vib sweep``: parallel, resumable, with progress."""
    from gear_vib_node.analysis.sweep import (
        axes_from_args,
        print_progress,
        run_sweep,
        with_sweep_tolerances,
    )

    params = with_sweep_tolerances(resolve_params(args), args.rtol, args.atol)
    axes = axes_from_args(args.param, args.start, args.stop, args.step)
    for name, v in (("--transient-cycles", args.transient_cycles),
                    ("--record-cycles", args.record_cycles)):
        if v < (0 if name == "--transient-cycles" else 2):
            raise ParamError(f"{name}: {v} is out of range; allowed "
                             f"{'[0' if name == '--transient-cycles' else '[2'}, inf)")
    if args.workers is not None and args.workers < 0:
        raise ParamError(f"--workers: {args.workers} is out of range; allowed [0, inf)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    n_points = 1
    for a in axes:
        n_points *= len(a.values)
    print(f"gear-vib sweep: {n_points} points of {' x '.join(a.key for a in axes)} into "
          f"{out}", file=sys.stderr)
    done = run_sweep(params.to_json(), axes, out, args.transient_cycles, args.record_cycles,
                     args.lyapunov, args.workers, args.scheduler, print_progress)
    print(f"computed {done} points ({n_points - done} were already in {out})",
          file=sys.stderr)
    if args.plot:
        from gear_vib_node.plots import plot_sweep

        print(f"wrote {plot_sweep(out, Path(args.plot))}", file=sys.stderr)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """``gear-vib plot``: figures into a directory."""
    from gear_vib_node.plots import plot_file

    try:
        paths = plot_file(Path(args.path), args.what, Path(args.out))
    except (ValueError, ImportError, FileNotFoundError) as exc:
        raise ParamError(str(exc)) from exc
    for p in paths:
        print(f"wrote {p}")
    return 0


def cmd_recording(args: argparse.Namespace) -> int:
    """``gear-vib info | recover | replay``."""
    if args.command == "info":
        from gear_vib_node.recording.tools import info

        print(info(args.path).render())
        return 0
    if args.command == "recover":
        from gear_vib_node.recording.tools import recover

        src = Path(args.path)
        out = Path(args.out) if args.out else src.with_name(src.stem + ".recovered.mcap")
        n, files = recover(src, out, args.compression, args.force)
        print(f"wrote {out}: {n} messages from {files} file(s)")
        return 0
    from gear_vib_node.recording.replay import replay

    if not args.rate > 0:
        raise ParamError(f"--rate: {args.rate:g} is out of range; allowed (0, inf)")
    return replay(args.path, args.rate, args.loop, args.topics, args.clock, args.reliable,
                  args.delay)


def cmd_params(args: argparse.Namespace) -> int:
    """``gear-vib params``: every key with its resolved value, unit, range, description."""
    import json

    import yaml

    from gear_vib_node.params import unflatten

    params = resolve_params(args)
    if args.format == "json":
        print(json.dumps(params.values, indent=2, sort_keys=True))
    elif args.format == "markdown":
        print(parameters_markdown(params), end="")
    elif args.format == "yaml":
        print(yaml.safe_dump(unflatten(params.values), sort_keys=True), end="")
    else:
        for key, spec in SCHEMA.items():
            value = params[key]
            live = "live" if spec.live else "    "
            print(f"{key:40s} {_show(value):>14s} {spec.unit:9s} {live} "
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
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
