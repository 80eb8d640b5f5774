"""Work against precision: the solver's evaluations and its error at given tolerances.

The reference is the same case solved at rtol 1e-11, atol 1e-15 m. For each ``--atol``
(m; rtol stays at its default) the run's accepted and rejected steps and the steps'
right-hand-side evaluations per simulated second are printed (each output sample takes
one evaluation more), with the peak error of dte_loa (m) and the relative RMS errors of
dte_loa (the figure issue 14 bounds at 1.5e-5 at the default tolerances) and, for what a
vibration user sees, of mesh_force and acc_y1. A change to the step control is judged
here: by its evaluations at equal error, not at equal tolerance.

Usage: python bench/bench_accuracy.py [--atol 1e-9 1.3e-9] [--duration 0.2]
       [--set key=value ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.errors import ParamError
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.schema.tree import parse_assignment

CHANNELS = ("dte_loa", "mesh_force", "acc_y1")
TRANSIENT_S = 0.05  # the start-up transient, skipped before the compared window
REFERENCE = {"solver.rtol": 1e-11, "solver.atol": 1e-15}  # the tight reference's tolerances


def solve(over: dict, duration: float) -> tuple[dict, dict]:
    """The compared channels and the solver's counts per simulated second."""
    sim = Simulation(Params.resolve(overrides=over))
    sim.skip(TRANSIENT_S)
    before = sim.solver_stats()
    chunk = sim.run_for(duration)
    after = sim.solver_stats()
    counts = {k: (after[k] - before[k]) / duration for k in after}
    return {k: chunk.channel(k).copy() for k in CHANNELS}, counts


def rel_rms(a: np.ndarray, ref: np.ndarray) -> float:
    """RMS of a - ref over the RMS of ref."""
    return float(np.sqrt(np.mean((a - ref) ** 2)) / np.sqrt(np.mean(ref**2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--atol", type=float, nargs="+", default=[1e-9],
                    help="absolute tolerances to run (m)")
    ap.add_argument("--duration", type=float, default=0.2, help="compared window (s)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter of the case (repeatable)")
    args = ap.parse_args()
    if not args.duration > 0.0:
        ap.error(f"--duration {args.duration}: allowed duration > 0 s")
    try:  # every set the runs use (--atol included), checked before the reference's work
        case = dict(parse_assignment(s) for s in args.set)
        for atol in args.atol:
            Params.resolve(overrides={**case, "solver.atol": atol})
    except ParamError as e:
        ap.error(str(e))
    t0 = time.perf_counter()
    ref, _ = solve({**case, **REFERENCE}, args.duration)
    print(f"reference (rtol 1e-11, atol 1e-15 m) in {time.perf_counter() - t0:.0f} s "
          f"(compiling included); {args.duration:g} s after {TRANSIENT_S:g} s; case {case}")
    print("atol (m)   steps/s  rejected/s  step evals/s   peak dte error (m)   "
          "relative RMS error: " + ", ".join(CHANNELS))
    for atol in args.atol:
        got, n = solve({**case, "solver.atol": atol}, args.duration)
        errors = ", ".join(f"{rel_rms(got[k], ref[k]):.3e}" for k in CHANNELS)
        peak = float(np.max(np.abs(got["dte_loa"] - ref["dte_loa"])))
        print(f"{atol:<9.3g} {n['steps']:8.0f} {n['rejected']:11.0f} "
              f"{n['rhs_evaluations']:13.0f}   {peak:18.2e}   {errors}", flush=True)


if __name__ == "__main__":
    main()
