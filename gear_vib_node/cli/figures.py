"""The verbs that draw and tabulate: ``plot`` and ``stiffness``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gear_vib_node.cli.options import add_param_options, positive_int, resolve_params
from gear_vib_node.errors import ParamError, UserError
from gear_vib_node.host.paths import IMAGE_SUFFIXES, check_output


def _build_plot(sub) -> None:
    pl = sub.add_parser("plot", help="draw figures from an .npz, .mcap or sweep .csv")
    pl.add_argument("path")
    pl.add_argument("--what", default="all",
                    choices=("time", "phase", "poincare", "fft", "orders", "envelope",
                             "waterfall", "bifurcation", "dte_max", "all"))
    pl.add_argument("--channels", metavar="A,B,...",
                    help="channels of the time, fft and envelope figures, the first one "
                         "of the order map (default dte_loa; envelope: acc_y1), e.g. "
                         "acc_y2,mesh_force")
    pl.add_argument("--start", type=float, metavar="S", help="from this time (s)")
    pl.add_argument("--end", type=float, metavar="S", help="up to this time (s)")
    pl.add_argument("--out", required=True, metavar="DIR")


def _build_stiffness(sub) -> None:
    st = sub.add_parser("stiffness", help="the mesh stiffness over one mesh period (or one "
                        "pinion revolution): both models, per tooth pair and in total")
    st.add_argument("--points", type=positive_int, default=200, metavar="N",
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
    add_param_options(st)


def cmd_plot(args: argparse.Namespace) -> int:
    """``gear-vib plot``: figures into a directory."""
    from gear_vib_node.plots.files import plot_file

    channels = [c.strip() for c in args.channels.split(",")] if args.channels else None
    check_output(args.out, "--out", folder=True, inputs=[args.path])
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
    from gear_vib_node.model.feasibility import check as check_feasible

    if args.points > 100_000:
        raise ParamError(f"--points: {args.points} is out of range; allowed [1, 100000]")
    params = resolve_params(args)
    check_feasible(params)  # what simulate refuses, the stiffness refuses too
    if args.out:
        check_output(args.out, "--out", suffixes=(".csv",))
    if args.plot:
        check_output(args.plot, "--plot", suffixes=IMAGE_SUFFIXES,
                     inputs=[args.out] if args.out else [])
    report = stiffness_report(params, args.points, args.revolution)
    if args.out:
        write_csv(report, Path(args.out), params["gear.teeth_pinion"])
    if args.plot:
        from gear_vib_node.plots.stiffness import plot_stiffness
        from gear_vib_node.plots.style import operating_point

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


def build(sub) -> None:
    """Add the verbs' parsers."""
    _build_plot(sub)
    _build_stiffness(sub)


VERBS = {"plot": cmd_plot, "stiffness": cmd_stiffness}
