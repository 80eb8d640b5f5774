"""Speed against a pinned earlier commit, in one run: the current tree beside a git
worktree of ``--baseline``, alternating, on the same cases.

Per case, two worker processes hold a warm simulation each: one imports this tree, the
other the baseline's worktree (through PYTHONPATH, from a folder outside this checkout,
with this venv's packages). They build the case, run a warm-up (the compiled kernels
load from numba's cache), then take turns: one timed window of simulated time at a time,
the other waiting, in the order A B, B A, A B, ... This machine's speed changes by up to
2x over seconds; a window is tens of milliseconds, so the two windows of a round see the
same machine, and the median of the rounds' ratios is the figure (the ratio of the two
sides' median real-time factors is printed beside it). Both workers are pinned to one CPU
(``--cpu``): this host's two vCPUs can differ in speed for minutes (a neighbour on the
physical core), and a worker left on the slow one biased whole runs: the same two trees
gave 1.37x and 2.62x in two runs, each with tight quartiles.

Printed per case: the medians of the real-time factor, the median ratio (current /
baseline) with its quartiles, and per simulated second the accepted steps, the
right-hand-side evaluations of the steps and the output evaluations (one per output
sample), with the nanoseconds per evaluation (median window's wall / its evaluations).

Cases: the default (present model, friction and fractal on, 1000 rpm, 51.2 kHz), friction
off, fractal off, the potential-energy model healthy and with a 1 mm crack, and the
default with the measurement chain (two sensors) run on every chunk, and the default
recorded to MCAP as ``gear-vib simulate --out x.mcap`` and a dataset's members do it (every
topic serialised, zstd, the channel statistics; into one file in /dev/shm, removed at
the end). Last, ``gear-vib simulate --out x.mcap`` itself: run_offline of a window's
chunks (at least 10) from the static equilibrium each time, into /dev/shm, the workers on
every CPU of this process (run_offline computes the next chunk while it writes the last),
still taking turns. The last two cases' "ns per evaluation" is their wall per
evaluation, the recording's work included.

Usage: python bench/bench_speed.py [--baseline REV] [--windows 40] [--duration 2.0] [--cpu 0]
"""

from __future__ import annotations

import argparse
import json
import os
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
    "PE healthy": {"mesh.stiffness_model": "potential_energy"},
    "PE + 1 mm crack": {"mesh.stiffness_model": "potential_energy",
                        "fault.crack_depth_mm": 1.0},
    "sensor chain on": {"__chain__": True},
    "recorded to MCAP": {"__mcap__": True},
    "simulate --out, 2 CPUs": {"__offline__": True},
}
OFFLINE_MIN_CHUNKS = 10  # an offline window's chunks: its pipeline must fill and drain

# a worker: builds the case, warms up, says "ready", then times ``n`` chunks per line read
WORKER_CODE = r"""
OFFLINE_MIN_CHUNKS = %d
import importlib, json, os, sys, tempfile, time
def need(name, *modules):  # from the first module that has it: the layout moved (issue 36)
    for m in modules:
        try:
            return getattr(importlib.import_module("gear_vib_node." + m), name)
        except ImportError:
            continue
    raise ImportError(f"{name}: in none of {modules}")
Params = need("Params", "config.params", "params")
Simulation = need("Simulation", "numerics.simulation", "simulation")
over = json.loads(sys.argv[1])
chain_on = over.pop("__chain__", False)
mcap_on = over.pop("__mcap__", False)
offline_on = over.pop("__offline__", False)
params = Params.resolve(overrides=over)
sim = Simulation(params)
chain = None
if chain_on:
    SensorChain = need("SensorChain", "measurement.chain")
    chain = SensorChain.of(params)
def shm_file():  # a new file in /dev/shm (RAM: no disk in the timing)
    fd, path = tempfile.mkstemp(prefix="gear_vib_bench_", suffix=".mcap", dir="/dev/shm")
    os.close(fd)
    return path
outlet = stats = None
if mcap_on:  # one file for the worker's life: 12 MB per simulated second
    ChannelStats = need("ChannelStats", "runtime.offline", "offline")
    McapOutlet = need("McapOutlet", "runtime.outlets", "outlets")
    RunMeta = need("RunMeta", "config.runmeta", "runmeta")
    outlet, stats = McapOutlet(shm_file(), params), ChannelStats()
    outlet.open(RunMeta.of(params))
per = params.samples_per_chunk
def step():
    c = sim.run_samples(per)
    if chain is not None:
        chain.process(c.first_index, c.states, c.values)
    if outlet is not None:  # what run_offline does with a chunk for `simulate --out`
        outlet.write(c)
        stats.add(c)
for _ in range(3):  # warm-up: kernels loaded, the first chunks' transient out of the way
    step()
def offline(n):  # `gear-vib simulate --out x.mcap` of n chunks, from the equilibrium
    run_offline = need("run_offline", "runtime.offline", "offline")
    McapOutlet = need("McapOutlet", "runtime.outlets", "outlets")
    path = shm_file()
    try:
        run = run_offline(params, n * per / sim.fs, [McapOutlet(path, params)])
    finally:
        os.unlink(path)
    return {"wall": run.wall_s, "simulated": run.simulated_s, "samples": run.samples,
            "steps": run.solver["steps"], "nfev": run.solver["rhs_evaluations"]}
if offline_on:
    offline(OFFLINE_MIN_CHUNKS)  # warm: the outlet's kernels loaded
print(json.dumps({"fs": sim.fs, "per": per}), flush=True)
for line in sys.stdin:
    n = int(line)
    if offline_on:
        print(json.dumps(offline(n)), flush=True)
        continue
    s0 = sim.solver_stats()
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    wall = time.perf_counter() - t0
    s1 = sim.solver_stats()
    print(json.dumps({"wall": wall, "simulated": n * per / sim.fs, "samples": n * per,
                      "steps": s1["steps"] - s0["steps"],
                      "nfev": s1["rhs_evaluations"] - s0["rhs_evaluations"]}), flush=True)
if outlet is not None:
    outlet.close()
    os.unlink(outlet.path)
"""


class Worker:
    """A warm simulation of one case in its own process, with the package of ``tree``."""

    def __init__(self, tree: Path, case: dict, cpus: set[int]) -> None:
        env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
        code = WORKER_CODE % OFFLINE_MIN_CHUNKS
        self.proc = subprocess.Popen(
            [sys.executable, "-c", code, json.dumps(case)], cwd=tempfile.gettempdir(),
            env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        os.sched_setaffinity(self.proc.pid, cpus)

    def ready(self) -> dict:
        """Wait for the warm-up; returns the sample rate (Hz) and samples per chunk."""
        return self._reply()

    def window(self, chunks: int) -> dict:
        """One timed window of ``chunks`` chunks: wall (s), simulated (s) and counts."""
        self.proc.stdin.write(f"{chunks}\n")
        return self._reply()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)

    def _reply(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"worker exited with code {self.proc.wait()}")
        return json.loads(line)


def worktree(rev: str, where: Path) -> Path:
    """A detached worktree of ``rev`` at ``where`` (made once, reused)."""
    if not (where / "gear_vib_node").exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--force",
                        str(where), rev], check=True, capture_output=True)
    return where


def baseline_worktree(baseline: str) -> tuple[str, Path]:
    """(short hash, worktree) of the commit ``baseline``, the worktree in the temporary
    folder (made once, reused); ValueError if it names no commit of this repository."""
    found = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "--verify",
                            "--quiet", f"{baseline}^{{commit}}"],
                           capture_output=True, text=True)
    if found.returncode != 0:
        raise ValueError(f"--baseline {baseline}: not a commit of this repository")
    rev = found.stdout.strip()
    return rev, worktree(rev, Path(tempfile.gettempdir()) / f"gear_vib_baseline_{rev}")


def alternate(now: Worker, then: Worker, windows: int, chunks: int) -> tuple[list, list]:
    """``windows`` rounds of one window each, the order swapped every round."""
    rows_now, rows_then = [], []
    for i in range(windows):
        if i % 2 == 0:
            rows_now.append(now.window(chunks))
            rows_then.append(then.window(chunks))
        else:
            rows_then.append(then.window(chunks))
            rows_now.append(now.window(chunks))
    return rows_now, rows_then


def rtf(row: dict) -> float:
    """Real-time factor of one window: simulated s per wall s."""
    return row["simulated"] / row["wall"]


def describe(rows: list[dict]) -> tuple[float, dict]:
    """(median real-time factor, the counts per simulated second, ns per evaluation)."""
    simulated = sum(r["simulated"] for r in rows)
    per_s = {k: sum(r[k] for r in rows) / simulated for k in ("steps", "nfev", "samples")}
    per_s["ns_per_eval"] = statistics.median(
        1e9 * r["wall"] / (r["nfev"] + r["samples"]) for r in rows)
    return statistics.median(rtf(r) for r in rows), per_s


def compare(name: str, base: Path, windows: int, duration: float, cpu: int) -> str:
    """The printed line of one case, both workers on CPU ``cpu`` (the offline case: on
    every CPU of this process)."""
    case = CASES[name]
    offline = case.get("__offline__", False)
    # the offline case overlaps its solver and its outlet on two CPUs: they take turns too
    cpus = set(os.sched_getaffinity(0)) if offline else {cpu}
    now, then = Worker(ROOT, dict(case), cpus), Worker(base, dict(case), cpus)
    try:
        info = now.ready()
        then.ready()
        chunks = max(OFFLINE_MIN_CHUNKS if offline else 1,
                     round(duration * info["fs"] / info["per"] / windows))
        rows_now, rows_then = alternate(now, then, windows, chunks)
    finally:
        now.close()
        then.close()
    ratios = sorted(rtf(a) / rtf(b) for a, b in zip(rows_now, rows_then, strict=True))
    q1, q2, q3 = statistics.quantiles(ratios, n=4)
    (a, ca), (b, cb) = describe(rows_now), describe(rows_then)
    return (f"{name:18s} {a:6.2f}x {b:6.2f}x {q2:5.2f}x [{q1:.2f}-{q3:.2f}] {a / b:5.2f}x   "
            f"{ca['steps']:.0f}/{cb['steps']:.0f}, {ca['nfev']:.0f}/{cb['nfev']:.0f}, "
            f"{ca['samples']:.0f}/{cb['samples']:.0f}; "
            f"{ca['ns_per_eval']:.0f}/{cb['ns_per_eval']:.0f} ns; "
            f"windows of {chunks * info['per'] / info['fs']:g} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, help="commit to compare with")
    ap.add_argument("--windows", type=int, default=40, help="alternating rounds per case")
    ap.add_argument("--duration", type=float, default=2.0,
                    help="simulated s per side and case, cut into the windows")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--cpu", type=int, default=0, help="the CPU both workers run on")
    args = ap.parse_args()
    cpus = sorted(os.sched_getaffinity(0))
    if args.cpu not in cpus:
        ap.error(f"--cpu {args.cpu}: allowed values are this process's CPUs {cpus}")
    if args.windows < 4 or args.duration <= 0.0:
        ap.error(f"--windows {args.windows} --duration {args.duration}: allowed windows >= 4 "
                 "(the quartiles need four) and duration > 0 s")
    try:
        rev, base = baseline_worktree(args.baseline)
    except ValueError as exc:
        ap.error(str(exc))
    print(f"speed: this tree against {rev} ({base}), {args.windows} alternating windows "
          f"of about {args.duration / args.windows:g} simulated s per side and case (whole "
          f"chunks, at least one), both sides on CPU {args.cpu}")
    print(f"{'case':18s} {'now':>7s} {'base':>7s} {'ratio':>6s} {'[quartiles]':11s} "
          f"{'of med':>6s}   per simulated s (now / base): steps, step evaluations, output "
          "evaluations; ns per evaluation")
    for name in args.cases:
        print(compare(name, base, args.windows, args.duration, args.cpu), flush=True)


if __name__ == "__main__":
    main()
