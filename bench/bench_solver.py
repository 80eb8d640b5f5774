"""Solver benchmark: real-time factor of the compiled model beside a plain scipy baseline.

Prints, in one run:
- compile time with a cold numba cache (a subprocess with an empty cache dir);
- the real-time factor (simulated s per wall s) of the full present model (friction and
  fractal on, Table 2, 1000 rpm, 51.2 kHz output), median of several repeats;
- a plain scipy solve_ivp (DOP853) whose right-hand side is the very same model code
  run as ordinary Python (numba's jit disabled in a subprocess), on the same output grid,
  and the ratio between the two;
- the accuracy at the default tolerances: relative RMS error of dte_loa against a
  tight-tolerance reference (rtol 1e-11, atol 1e-15).

Usage: python bench/bench_solver.py [--repeats N] [--duration S] [--baseline-duration S]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

BASELINE_CODE = r"""
import json, sys, time
import numpy as np
from scipy.integrate import solve_ivp
from gear_vib_node.config.params import Params
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.model.equations import evaluate, workspace
from gear_vib_node.model.packing import pack
from gear_vib_node.model.slots import N_AUX

duration, fs = float(sys.argv[1]), float(sys.argv[2])
sim = Simulation(Params.resolve())
packed, ws = pack(sim.params), workspace()
dydt, aux = np.empty(14), np.empty(N_AUX)

def rhs(t, y):
    evaluate(t, y, packed, ws, dydt, aux)
    return dydt.copy()

t_eval = np.arange(int(round(duration * fs))) / fs
t0 = time.perf_counter()
sol = solve_ivp(rhs, (0.0, t_eval[-1]), sim.state.y, method="DOP853", t_eval=t_eval,
                rtol=sim.rtol, atol=sim.atol)
wall = time.perf_counter() - t0
print(json.dumps({"wall": wall, "simulated": duration, "nfev": int(sol.nfev),
                  "ok": bool(sol.success)}))
"""


COMPILE_CODE = r"""
import time
t0 = time.perf_counter()
from gear_vib_node.config.params import Params
from gear_vib_node.numerics.simulation import Simulation
Simulation(Params.resolve()).run_for(0.001)
print(time.perf_counter() - t0)
"""


# every fault kind at once, on different teeth, for the cost of faults
FAULTS = {"fault.crack_depth_mm": 1.0, "fault.spall_depth_um": 20.0, "fault.spall_tooth": 5,
          "fault.pitting_area": 0.2, "fault.pitting_tooth": 10, "fault.pitting_teeth": 3,
          "fault.tip_loss_mm": 0.5, "fault.breakage_tooth": 15, "fault.wear_depth_um": 1.0,
          "fault.pinion_eccentricity_um": 20.0, "fault.gear_eccentricity_um": 20.0}


def cold_compile_seconds() -> float:
    """Import + numba compilation of every kernel with an empty cache (subprocess)."""
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", COMPILE_CODE], env=env,
                             capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def compiled_rtf(duration: float, repeats: int) -> tuple[float, list[float], dict]:
    """(compile+setup seconds, list of real-time factors, solver stats of the last run)."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    t0 = time.perf_counter()
    sim = Simulation(Params.resolve())
    sim.run_for(0.01)  # triggers compilation of the step loop
    setup = time.perf_counter() - t0
    factors = []
    stats = {}
    for _ in range(repeats):
        sim = Simulation(Params.resolve())
        sim.run_for(0.02)  # skip the start-up transient's short steps
        before = sim.solver_stats()
        t0 = time.perf_counter()
        sim.run_for(duration)
        factors.append(duration / (time.perf_counter() - t0))
        after = sim.solver_stats()
        stats = {k: after[k] - before[k] for k in after}
    return setup, factors, stats


def models_rtf(duration: float, repeats: int, cases: dict[str, dict]) -> dict[str, dict]:
    """Real-time factors of several parameter cases, run alternately (one of each per
    round, so that the machine's drifts hit all alike): per case the factors and the
    solver counts per simulated second of the last run."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    out = {name: {"factors": [], "per_s": {}} for name in cases}
    for over in cases.values():  # compile and build tables outside the timing
        Simulation(Params.resolve(overrides=over)).run_for(0.01)
    for _ in range(repeats):
        for name, over in cases.items():
            sim = Simulation(Params.resolve(overrides=over))
            sim.run_for(0.02)
            before = sim.solver_stats()
            t0 = time.perf_counter()
            sim.run_for(duration)
            out[name]["factors"].append(duration / (time.perf_counter() - t0))
            after = sim.solver_stats()
            out[name]["per_s"] = {k: (after[k] - before[k]) / duration for k in after}
    return out


def baseline_rtf(duration: float, fs: float) -> dict:
    """scipy DOP853 with the model as plain Python, in a subprocess with numba disabled."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", BASELINE_CODE, str(duration), str(fs)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def accuracy(duration: float) -> tuple[float, float]:
    """Relative RMS error of dte_loa at the defaults vs a tight reference, and vs its
    fluctuating part (std), over ``duration`` s after bench_accuracy's transient."""
    from bench_accuracy import REFERENCE, rel_rms, solve

    ref = solve(REFERENCE, duration)[0]["dte_loa"]
    got = solve({}, duration)[0]["dte_loa"]
    rel = rel_rms(got, ref)
    return rel, rel * np.sqrt(np.mean(ref**2)) / np.std(ref)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s per repeat")
    ap.add_argument("--baseline-duration", type=float, default=0.02,
                    help="simulated s for the slow scipy baseline")
    args = ap.parse_args()
    fs = 51200.0

    setup, factors, stats = compiled_rtf(args.duration, args.repeats)
    rtf = statistics.median(factors)
    print("gear_vib_node solver benchmark: present model, friction + fractal on, "
          "Table 2, 1000 rpm, 51.2 kHz output, default tolerances")
    print(f"compile time, cold numba cache (excluded from the factor): "
          f"{cold_compile_seconds():.1f} s; warm-cache set-up {setup:.2f} s")
    print(f"compiled DP5: real-time factor median {rtf:.1f}x  "
          f"(min {min(factors):.1f}, max {max(factors):.1f}, {args.repeats} x "
          f"{args.duration:g} s)")
    per_s = {k: v / args.duration for k, v in stats.items()}
    print(f"  per simulated second: {per_s['steps']:.0f} steps, {per_s['rejected']:.0f} "
          f"rejected, {per_s['rhs_evaluations']:.0f} rhs evaluations (+{fs:.0f} at outputs)")
    base = baseline_rtf(args.baseline_duration, fs)
    base_rtf = base["simulated"] / base["wall"]
    print(f"scipy solve_ivp DOP853, same model as plain Python: real-time factor "
          f"{base_rtf:.4f}x ({base['simulated']:g} s simulated in {base['wall']:.1f} s, "
          f"{base['nfev']} rhs evaluations, success={base['ok']})")
    print(f"speed-up compiled / scipy: {rtf / base_rtf:.0f}x")
    pe = {"mesh.stiffness_model": "potential_energy"}
    cases = {"contact_lines": {}, "potential_energy": pe,
             "pe + crack": {**pe, "fault.crack_depth_mm": 1.0},
             "pe + faults": {**pe, **FAULTS}}
    res = models_rtf(args.duration, args.repeats, cases)
    med = {k: statistics.median(v["factors"]) for k, v in res.items()}
    print("mesh stiffness models, alternating runs (medians):")
    for name, v in res.items():
        ps = v["per_s"]
        print(f"  {name:17s} {med[name]:6.1f}x real time  ({ps['steps']:.0f} steps, "
              f"{ps['rhs_evaluations']:.0f} rhs evaluations per simulated second)")
    extra = 100 * (med["contact_lines"] / med["potential_energy"] - 1)
    print(f"  potential energy costs {extra:+.1f} % of the contact-line model's time")
    for name in ("pe + crack", "pe + faults"):
        extra = 100 * (med["potential_energy"] / med[name] - 1)
        print(f"  {name} costs {extra:+.1f} % of the healthy potential-energy time")
    print(f"  (pe + faults: {', '.join(f'{k}={v}' for k, v in FAULTS.items())})")
    rel, rel_ac = accuracy(0.2)
    print(f"accuracy at defaults: relative RMS error of dte_loa {rel:.2e} "
          f"({rel_ac:.2e} of its fluctuating part) against rtol 1e-11 / atol 1e-15")


if __name__ == "__main__":
    main()
