"""``make reproduce``: every figure and number of docs/REPRODUCTION.md.

Each ``finding_*`` function runs the sweeps or comparisons behind one of the paper's
findings, writes its figures into the output folder and returns its numbers; ``main``
runs them all and writes ``results.json`` beside the figures. Sweeps go through
``analysis.sweep`` (Dask, resumable), so an interrupted ``make reproduce`` picks up where
it stopped.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.batch.sweep import Axis, read_results, run_sweep, with_sweep_tolerances
from gear_vib_node.config.params import Params
from gear_vib_node.errors import UserError
from gear_vib_node.studies.residual import residual

Z1 = 23
# overrides every finding starts from (``--set``): e.g. the mesh stiffness model
BASE: dict[str, Any] = {}


def _params(overrides: dict | None = None) -> Params:
    return Params.resolve(overrides={**BASE, **(overrides or {})})


def _sweep(out: Path, name: str, overrides: dict, axes: list[Axis], workers: int | None,
           transient: int = 200, record: int = 100, lyapunov: bool = False
           ) -> list[dict[str, str]]:
    params = with_sweep_tolerances(_params(overrides))
    path = out / f"{name}.csv"
    t0 = time.monotonic()
    run_sweep(params.to_json(), axes, path, transient, record, lyapunov, workers)
    print(f"  {name}: {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    return read_results(path)


def _col(rows: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) if r[key] != "" else np.nan for r in rows])


def _peaks(x: np.ndarray, y: np.ndarray, n: int = 3) -> list[float]:
    """The x of the n largest local maxima of y."""
    from scipy.signal import find_peaks

    idx, _ = find_peaks(y)
    best = idx[np.argsort(y[idx])[::-1][:n]]
    return sorted(float(x[i]) for i in best)


def _line_plot(out_png: Path, x_label: str, y_label: str, series: dict[str, tuple],
               title: str, marks: dict[str, float] | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, (x, y) in series.items():
        ax.plot(x, y, label=label, lw=1.2)
    for label, xv in (marks or {}).items():
        ax.axvline(xv, ls=":", color="grey")
        ax.text(xv, ax.get_ylim()[1], label, rotation=90, va="top", ha="right", fontsize=7)
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def finding_table3(out: Path, workers: int | None) -> dict[str, Any]:
    """Table 3: the residual factor m shrinks as the support stiffness grows."""
    base = with_sweep_tolerances(_params())
    table = {}
    for k in (1e6, 6e6, 1.2e7):
        for n in (800.0, 1800.0, 2800.0):
            r = residual(base, k, n, base["operating.pinion_torque"])
            table[f"{k:g}@{n:g}"] = {"m_loa_percent": r.m_loa, "m_oloa_percent": r.m_oloa,
                                     "m_rms_percent": r.m_rms,
                                     "present_dte_max_m": r.present_dte_max,
                                     "traditional_dte_max_m": r.traditional_dte_max}
    return table


def finding_fig7(out: Path, workers: int | None) -> dict[str, Any]:
    """Fig. 7: the residual factor over torque, at 6e6 N/m and 800 rpm."""
    base = with_sweep_tolerances(_params())
    torques = [10.0, 25.0, 50.0, 100.0, 150.0, 200.0]
    rows = [residual(base, 6e6, 800.0, tq) for tq in torques]
    m = [r.m_loa for r in rows]
    m_rms = [r.m_rms for r in rows]
    _line_plot(out / "fig7_residual_vs_torque.png", "pinion torque (N*m)",
               "residual factor m (%)", {"max DTE along LOA": (torques, m),
                                         "DTE fluctuation (RMS)": (torques, m_rms)},
               "Present vs traditional, 6e6 N/m, 800 rpm: residual factor over torque "
               "(cf. Fig. 7)")
    return {"torque_nm": torques, "m_loa_percent": m, "m_rms_percent": m_rms}


def finding_fig8(out: Path, workers: int | None) -> dict[str, Any]:
    """Fig. 8: maximum DTE over speed, with and without friction: the resonances."""
    axes = [Axis.of("operating.speed_rpm", 300, 2000, 10)]
    fric = _sweep(out, "fig8_speed_friction", {"model.fractal": False}, axes, workers)
    nofr = _sweep(out, "fig8_speed_nofriction", {"model.fractal": False,
                                                 "model.friction": False}, axes, workers)
    n = _col(fric, "value")
    modes = _support_modes()
    marks = {f"{f:.0f} Hz mode": f * 60 / Z1 for f in modes if 300 < f * 60 / Z1 < 2000}
    _line_plot(out / "fig8_dte_max_vs_speed.png", "pinion speed (rpm)",
               "max DTE along LOA (um)",
               {"with friction": (n, 1e6 * _col(fric, "dte_max")),
                "without friction": (n, 1e6 * _col(nofr, "dte_max"))},
               "Maximum DTE vs driving speed (cf. Fig. 8); dotted: mesh frequency = a "
               "support mode", marks)
    return {"peaks_rpm_friction": _peaks(n, _col(fric, "dte_rms")),
            "peaks_rpm_nofriction": _peaks(n, _col(nofr, "dte_rms")),
            "support_modes_hz": modes,
            "mode_speeds_rpm": [f * 60 / Z1 for f in modes]}


def _support_modes() -> list[float]:
    """Natural frequencies (Hz) of the linearised model below 1 kHz."""
    from gear_vib_node.model.modes import natural_frequencies

    return [float(x) for x in natural_frequencies(_params()) if x < 1000.0]


def finding_fig9_10(out: Path, workers: int | None) -> dict[str, Any]:
    """Figs. 9-10: friction changes the period of motion at 570 and 1160 rpm."""
    from gear_vib_node.plots.files import plot_file

    result = {}
    for n in (570.0, 1160.0):
        for fric in (True, False):
            name = f"fig9_10_{n:.0f}rpm_{'friction' if fric else 'nofriction'}"
            rows = _sweep(out, name, {"model.fractal": False, "model.friction": fric},
                          [Axis.of("operating.speed_rpm", n, n, 1)], workers, 400, 200)
            result[name] = {"period": int(rows[0]["period"]),
                            "distinct_points": int(rows[0]["distinct_points"]),
                            "dominant_order": float(rows[0]["dominant_order"]),
                            "dte_max_um": 1e6 * float(rows[0]["dte_max"])}
            sim = out / f"{name}.npz"
            if not sim.exists():
                _simulate(sim, {"model.fractal": False, "model.friction": fric,
                                "operating.speed_rpm": n}, 0.2, 0.5)
            plot_file(sim, "all", out / name)
    return result


def _simulate(path: Path, overrides: dict, duration: float, transient: float) -> None:
    from gear_vib_node.runtime.offline import run_offline
    from gear_vib_node.runtime.outlets import NpzOutlet

    # the sweeps' tolerances: at the streaming defaults the Poincare map of a period-1
    # motion without friction is a cloud of solver noise
    run_offline(with_sweep_tolerances(_params(overrides)), duration, [NpzOutlet(path)],
                transient)


def finding_fig12_14(out: Path, workers: int | None) -> dict[str, Any]:
    """Figs. 12-14: rising Ra with friction only: bifurcations, chaos, the LLE."""
    from gear_vib_node.plots.files import plot_file

    rows = _sweep(out, "fig12_ra_friction", {"model.fractal": False,
                                             "operating.speed_rpm": 570.0},
                  [Axis.of("surface.ra_um", 0.0, 1.1, 0.02)], workers, 300, 100, True)
    plot_file(out / "fig12_ra_friction.csv", "bifurcation", out / "fig12")
    return _regimes(rows)


def _regimes(rows: list[dict[str, str]]) -> dict[str, Any]:
    ra, per, lle = _col(rows, "value"), _col(rows, "period"), _col(rows, "lle")
    order = _col(rows, "dominant_order")
    return {"ra_um": ra.tolist(), "period": per.tolist(), "lle_per_s": lle.tolist(),
            "dominant_order": order.tolist(),
            "ra_first_period_doubling": next((float(r) for r, p in zip(ra, per, strict=True)
                                              if p >= 2), None),
            "ra_first_aperiodic": next((float(r) for r, p in zip(ra, per, strict=True)
                                        if p == 0), None),
            "ra_half_order_dominant": [float(r) for r, o in zip(ra, order, strict=True)
                                       if abs(o - 0.5) < 0.05]}


def finding_fig15_17(out: Path, workers: int | None) -> dict[str, Any]:
    """Figs. 15-17: the fractal dimension matters mainly at high roughness."""
    axes = [Axis.of("operating.speed_rpm", 400, 1600, 20)]
    series, peaks = {}, {}
    for ra in (0.2, 0.8):
        for d in (1.1, 1.5, 1.9):
            name = f"fig15_ra{ra}_d{d}"
            rows = _sweep(out, name, {"surface.ra_um": ra, "surface.fractal_dimension": d},
                          axes, workers)
            n, y = _col(rows, "value"), 1e6 * _col(rows, "dte_max")
            series[f"Ra {ra}, D {d}"] = (n, y)
            peaks[name] = {"max_dte_um": float(y.max()), "speed_of_max_rpm": float(n[np.argmax(y)])}
    _line_plot(out / "fig15_fractal_dimension.png", "pinion speed (rpm)", "max DTE (um)",
               series, "Fractal dimension D at Ra 0.2 and 0.8 um (cf. Figs. 15, 17)")
    return peaks


def finding_fig18_22(out: Path, workers: int | None) -> dict[str, Any]:
    """Figs. 18-22: friction and fractal backlash together."""
    from gear_vib_node.plots.files import plot_file

    speed = _sweep(out, "fig18_speed_coupled", {"surface.ra_um": 0.4},
                   [Axis.of("operating.speed_rpm", 500, 2000, 10)], workers)
    plot_file(out / "fig18_speed_coupled.csv", "waterfall", out / "fig19")
    n = _col(speed, "value")
    ra = _sweep(out, "fig20_ra_coupled", {"operating.speed_rpm": 570.0},
                [Axis.of("surface.ra_um", 0.0, 1.1, 0.02)], workers, 300, 100, True)
    plot_file(out / "fig20_ra_coupled.csv", "bifurcation", out / "fig20")
    return {"peaks_rpm": _peaks(n, _col(speed, "dte_rms"), 4),
            "subharmonic_speeds_rpm": [float(v) for v, o in
                                       zip(n, _col(speed, "dominant_order"), strict=True)
                                       if o < 0.9],
            "ra_coupled": _regimes(ra)}


# ---- the numbers of docs/REPRODUCTION.md --------------------------------------------
PAGE = "reproduction-numbers"  # the markers of the generated table (pages/markers.py)
PE_FOLDER = "pe"  # the potential-energy run's results, inside the contact-line run's --out


def _listed(values: list[float], fmt: str = "{:.0f}") -> str:
    return ", ".join(fmt.format(v) for v in values) if values else "none"


def _periods(regimes: dict[str, Any]) -> str:
    """The motion along a roughness sweep, in words, and its LLE range (1/s)."""
    periods = sorted({int(p) for p in regimes["period"]})
    if periods == [1]:
        motion = "period 1 at every Ra"
    else:
        motion = (f"periods {_listed(periods)} (0: aperiodic); first doubling at Ra "
                  f"{regimes['ra_first_period_doubling']} um, first aperiodic at "
                  f"{regimes['ra_first_aperiodic']} um")
    lle = [v for v in regimes["lle_per_s"] if v == v]  # NaN: no estimate at that point
    return (f"{motion}; LLE {max(lle):.1f} to {min(lle):.1f} 1/s" if lle else motion)


def _number_rows(r: dict[str, Any]) -> list[str]:
    """One model's column of the numbers table, a cell per row of ROW_NAMES."""
    t3 = r["table3"]
    m_loa = [np.mean([t3[f"{k:g}@{n:g}"]["m_loa_percent"] for n in (800.0, 1800.0, 2800.0)])
             for k in (1e6, 6e6, 1.2e7)]
    f7, f8, f15 = r["fig7"], r["fig8"], r["fig15_17"]
    sections = [r["fig9_10"][f"fig9_10_{n}rpm_{f}"] for n in (570, 1160)
                for f in ("friction", "nofriction")]
    return [
        " / ".join(f"{m:.0f} %" for m in m_loa),
        f"{f7['m_loa_percent'][0]:.0f} % to {f7['m_loa_percent'][-1]:.0f} %",
        _listed(f8["peaks_rpm_friction"]),
        _listed(f8["peaks_rpm_nofriction"]),
        f"{_listed(f8['support_modes_hz'])} Hz: {_listed(f8['mode_speeds_rpm'])} rpm",
        " / ".join(f"{s['period']}, {s['distinct_points']}" for s in sections),
        _periods(r["fig12_14"]),
        " / ".join(f"{f15[f'fig15_ra0.2_d{d}']['max_dte_um']:.2f}" for d in (1.1, 1.5, 1.9)),
        " / ".join(f"{f15[f'fig15_ra0.8_d{d}']['speed_of_max_rpm']:.0f}"
                   for d in (1.1, 1.5, 1.9)),
        f"{f15['fig15_ra0.2_d1.1']['max_dte_um']:.1f} to "
        f"{f15['fig15_ra0.8_d1.1']['max_dte_um']:.1f}",
        _listed(r["fig18_22"]["peaks_rpm"]),
        _listed(r["fig18_22"]["subharmonic_speeds_rpm"]),
        _periods(r["fig18_22"]["ra_coupled"]),
    ]


ROW_NAMES = [
    "Table 3: m_loa at 1e6 / 6e6 / 1.2e7 N/m (mean over 800, 1800, 2800 rpm)",
    "Fig. 7: m_loa from 10 to 200 N*m (6e6 N/m, 800 rpm)",
    "Fig. 8: DTE RMS peaks with friction (rpm)",
    "Fig. 8: DTE RMS peaks without friction (rpm)",
    "Fig. 8: support modes and the speeds where the mesh frequency meets them",
    "Figs. 9-10: period, distinct Poincare points at 570 rpm with / without friction, "
    "1160 rpm with / without",
    "Fig. 12: Ra 0 to 1.1 um at 570 rpm, friction only",
    "Fig. 15: max DTE (um) at Ra 0.2 for D 1.1 / 1.5 / 1.9",
    "Fig. 15: speed of the max DTE (rpm) at Ra 0.8 for D 1.1 / 1.5 / 1.9",
    "Fig. 15: max DTE (um) from Ra 0.2 to 0.8 (D 1.1)",
    "Fig. 18: DTE RMS peaks, Ra 0.4, friction and fractal backlash (rpm)",
    "Fig. 19: speeds where a sub-harmonic dominates (rpm)",
    "Fig. 20: Ra 0 to 1.1 um at 570 rpm, friction and fractal backlash",
]


def numbers_table(contact_lines: dict[str, Any], potential_energy: dict[str, Any]) -> str:
    """The table of docs/REPRODUCTION.md from the two runs' results.json."""
    lines = ["| finding | contact lines | potential energy |", "|---|---|---|"]
    for name, a, b in zip(ROW_NAMES, _number_rows(contact_lines),
                          _number_rows(potential_energy), strict=True):
        lines.append(f"| {name} | {a} | {b} |")
    return "\n".join(lines)


def runs_of(out: Path) -> list[dict[str, Any]]:
    """The results of both runs: ``out``/results.json (contact lines) and
    ``out``/pe/results.json (potential energy), each with every finding."""
    runs = []
    for folder in (out, out / PE_FOLDER):
        path = folder / "results.json"
        try:
            runs.append(json.loads(path.read_text()))
        except OSError as exc:
            raise UserError(f"{path}: {exc.strerror}; run make reproduce first") from exc
        except ValueError as exc:
            raise UserError(f"{path}: not JSON ({exc})") from exc
        missing = [name for name in FINDINGS if name not in runs[-1]]
        if missing:
            raise UserError(f"{path}: no results of {', '.join(missing)}; run every finding "
                            "(no --only)")
    return runs


def write_doc(doc: Path, out: Path) -> None:
    """Write the numbers table of ``runs_of(out)`` into ``doc`` between its markers."""
    from gear_vib_node.pages.markers import write_between

    runs = runs_of(out)
    try:
        write_between(doc, PAGE, numbers_table(*runs))
    except OSError as exc:
        raise UserError(f"{doc}: {exc.strerror}") from exc
    except ValueError as exc:  # the page has no markers
        raise UserError(str(exc)) from exc


FINDINGS: dict[str, Callable[[Path, int | None], dict[str, Any]]] = {
    "table3": finding_table3,
    "fig7": finding_fig7,
    "fig8": finding_fig8,
    "fig9_10": finding_fig9_10,
    "fig12_14": finding_fig12_14,
    "fig15_17": finding_fig15_17,
    "fig18_22": finding_fig18_22,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.reproduce",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs/figures", help="folder for figures and data")
    ap.add_argument("--only", nargs="+", choices=sorted(FINDINGS), help="some findings")
    ap.add_argument("--workers", type=int, default=None, help="Dask workers (default: cores)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter every finding starts from, e.g. "
                         "mesh.stiffness_model=potential_energy")
    ap.add_argument("--doc", metavar="REPRODUCTION.md",
                    help="write the numbers table of --out and --out/pe into this page "
                         "(no simulation)")
    args = ap.parse_args(argv)
    try:
        if args.doc:
            write_doc(Path(args.doc), Path(args.out))
            print(f"numbers of {args.out} and {Path(args.out) / PE_FOLDER} written into "
                  f"{args.doc}", file=sys.stderr)
            return 0
        return _run(args)
    except UserError as exc:
        print(f"reproduce: error: {exc}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    """Every finding asked for, into --out, with results.json beside the figures."""
    from gear_vib_node.schema.tree import parse_assignment

    overrides = dict(parse_assignment(a) for a in args.set)
    _params(overrides)  # a bad --set fails here, before any work
    BASE.update(overrides)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results_path = out / "results.json"
    results = json.loads(results_path.read_text()) if results_path.exists() else {}
    t0 = time.monotonic()
    for name in args.only or FINDINGS:
        print(f"{name} ...", file=sys.stderr, flush=True)
        results[name] = FINDINGS[name](out, args.workers)
        results_path.write_text(json.dumps(results, indent=1))
    print(f"done in {time.monotonic() - t0:.0f} s; numbers in {results_path}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
