"""Speed against a pinned earlier commit, in one run: the current tree beside a git
worktree of ``--baseline``, alternating, on the same cases.

Each measurement is a fresh process (the baseline's imports its own tree through
PYTHONPATH, from a folder outside this checkout, with this venv's packages). It builds
the case, runs a short warm-up (the compiled kernels load from numba's cache), then
times ``--duration`` simulated seconds in five equal windows, and reports the median
window's wall time (times five: a burst of the machine's noise spoils one window, not
the run) and the solver's counts over all five. Printed per case: the medians of the
real-time factor, their ratio (current / baseline), and per simulated second the
accepted steps, the right-hand-side evaluations of the steps and the output evaluations
(one per output sample), with the nanoseconds per evaluation (wall / all evaluations).

Cases: the default (present model, friction and fractal on, 1000 rpm, 51.2 kHz), friction
off, fractal off, the potential-energy model with a 1 mm crack, and the default with the
measurement chain (two sensors) run on every chunk.

Usage: python bench/bench_speed.py [--baseline REV] [--repeats 5] [--duration 1.0]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the commit before the speed work: every figure of issue 14 is against it
DEFAULT_BASELINE = "4255409"
CASES = {
    "default": {},
    "friction off": {"model.friction": False},
    "fractal off": {"model.fractal": False},
    "PE + 1 mm crack": {"mesh.stiffness_model": "potential_energy",
                        "fault.crack_depth_mm": 1.0},
    "sensor chain on": {"__chain__": True},
}

RUN_CODE = r"""
import json, sys, time
WINDOWS = 5
from gear_vib_node.params import Params
from gear_vib_node.simulation import Simulation
over = json.loads(sys.argv[1]); duration = float(sys.argv[2])
chain_on = over.pop("__chain__", False)
params = Params.resolve(overrides=over)
sim = Simulation(params)
chain = None
if chain_on:
    from gear_vib_node.measurement.chain import SensorChain
    chain = SensorChain.of(params)
per = params.samples_per_chunk
def step():
    c = sim.run_samples(per)
    if chain is not None:
        chain.process(c.first_index, c.states, c.values)
for _ in range(2):  # warm-up: kernels loaded, the first chunk's transient out of the way
    step()
s0 = sim.solver_stats()
n = max(1, int(round(duration * sim.fs / per / WINDOWS)))
walls = []
for _ in range(WINDOWS):
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    walls.append(time.perf_counter() - t0)
s1 = sim.solver_stats()
walls.sort()
print(json.dumps({"wall": walls[WINDOWS // 2] * WINDOWS, "simulated": WINDOWS * n * per / sim.fs,
                  "samples": WINDOWS * n * per, "steps": s1["steps"] - s0["steps"],
                  "nfev": s1["rhs_evaluations"] - s0["rhs_evaluations"]}))
"""


def run(tree: Path, case: dict, duration: float) -> dict:
    """One timed run of ``case`` with the package of ``tree``, in a fresh process."""
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", RUN_CODE, json.dumps(case), str(duration)],
                         cwd=tempfile.gettempdir(), env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def worktree(rev: str, where: Path) -> Path:
    """A detached worktree of ``rev`` at ``where`` (made once, reused)."""
    if not (where / "gear_vib_node").exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--force",
                        str(where), rev], check=True, capture_output=True)
    return where


def describe(rows: list[dict]) -> tuple[float, dict]:
    """(median real-time factor, medians of the counts per simulated second)."""
    rtf = statistics.median(r["simulated"] / r["wall"] for r in rows)
    per_s = {k: statistics.median(r[k] / r["simulated"] for r in rows)
             for k in ("steps", "nfev", "samples")}
    ns = statistics.median(1e9 * r["wall"] / (r["nfev"] + r["samples"]) for r in rows)
    per_s["ns_per_eval"] = ns
    return rtf, per_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, help="commit to compare with")
    ap.add_argument("--repeats", type=int, default=5, help="alternating pairs per case")
    ap.add_argument("--duration", type=float, default=1.0, help="simulated s per run")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    args = ap.parse_args()
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.baseline],
                         capture_output=True, text=True, check=True).stdout.strip()
    base = worktree(rev, Path(tempfile.gettempdir()) / f"gear_vib_baseline_{rev}")
    print(f"speed: this tree against {rev} ({base}), {args.repeats} alternating pairs of "
          f"{args.duration:g} simulated s per case")
    print(f"{'case':18s} {'now':>7s} {'base':>7s} {'ratio':>6s}   per simulated s (now / "
          "base): steps, step evaluations, output evaluations; ns per evaluation")
    for name in args.cases:
        case = CASES[name]
        now, then = [], []
        for _ in range(args.repeats):  # alternate: drifts in the machine's speed cancel
            now.append(run(ROOT, dict(case), args.duration))
            then.append(run(base, dict(case), args.duration))
        (a, ca), (b, cb) = describe(now), describe(then)
        print(f"{name:18s} {a:6.2f}x {b:6.2f}x {a / b:5.2f}x   "
              f"{ca['steps']:.0f}/{cb['steps']:.0f}, {ca['nfev']:.0f}/{cb['nfev']:.0f}, "
              f"{ca['samples']:.0f}/{cb['samples']:.0f}; "
              f"{ca['ns_per_eval']:.0f}/{cb['ns_per_eval']:.0f} ns", flush=True)


if __name__ == "__main__":
    main()
