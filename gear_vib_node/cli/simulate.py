"""``gear-vib simulate``: a run offline, as fast as possible, into an .npz or .mcap file (or
served live to Foxglove), with progress and a summary.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from gear_vib_node.cli.options import EXIT_FAILED, add_param_options, port, resolve_params
from gear_vib_node.errors import UserError


def _build_simulate(sub) -> None:
    sim = sub.add_parser("simulate", help="run offline, as fast as possible, into a file")
    sim.add_argument("--duration", type=float, required=True, metavar="S",
                     help="simulated seconds of output (0, 1e6]")
    sim.add_argument("--out", metavar="FILE.npz|FILE.mcap",
                     help="output file: .npz (arrays) or .mcap (the node's messages); a "
                          "missing folder is created (required unless --foxglove)")
    sim.add_argument("--foxglove", type=port, nargs="?", const=8765, metavar="PORT",
                     help="also serve every topic live to the Foxglove app on "
                          "ws://127.0.0.1:PORT (default 8765; 0 = any free port), paced at "
                          "realtime.factor; needs foxglove-sdk")
    sim.add_argument("--transient", type=float, default=0.0, metavar="S",
                     help="simulated seconds to run and discard before output (default 0)")
    sim.add_argument("--start-time", metavar="T",
                     help="the wall-clock time of t = 0 in the recording (ISO 8601 UTC or "
                          "Unix seconds; default: now)")
    sim.add_argument("--quiet", action="store_true", help="no progress or summary")
    add_param_options(sim, scenario=True)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``gear-vib simulate``: check, run and write the file, with progress and a summary."""
    from gear_vib_node.config.runmeta import parse_start_time
    from gear_vib_node.config.scenario import scenario_of
    from gear_vib_node.errors import RecorderError
    from gear_vib_node.model.feasibility import check as check_feasible
    from gear_vib_node.numerics.dopri5 import SolverError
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


def build(sub) -> None:
    """Add the verb's parser."""
    _build_simulate(sub)


VERBS = {"simulate": cmd_simulate}
