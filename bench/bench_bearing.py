"""What the ``ball`` supports cost beside the linear ones, in one run (issue 38: at most
1.5x).

One process holds two warm simulations per case, the same parameters but for
``supports.bearing_model``, and times them in turns, one window of simulated time each,
in the order A B, B A, A B, ...: this host's speed drifts by up to 2x over seconds, and
the two windows of a round see the same machine. The figure is the median of the rounds'
ratios (ball / linear) with its quartiles; beside it the median real-time factors and,
per simulated second, the accepted steps and the right-hand-side evaluations. The
process is pinned to one CPU (``--cpu``).

Cases: the defaults (1000 rpm, healthy bearings), 1500 rpm with a 0.356 mm outer-race
defect in the pinion's bearing (the linear side without it: it cannot have one), and the
defaults with two bearing accelerometers through the measurement chain.

Usage: python bench/bench_bearing.py [--windows 20] [--duration 0.5] [--cpu 0]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from gear_vib_node.config.params import Params
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.numerics.simulation import Simulation

DEFECT = {"fault.bearing_location": "outer", "fault.bearing_defect_mm": 0.356}
CHAIN = {"sensor.locations": ["pinion_bearing.y", "gear_bearing.y"]}
CASES = {
    "default, healthy": ({}, {}),
    "1500 rpm, 0.356 mm outer race": ({"operating.speed_rpm": 1500.0}, DEFECT),
    "sensor chain, 2 bearings": (CHAIN, {}),
}


class Side:
    """One warm simulation (and its sensor chain, if it has sensors)."""

    def __init__(self, overrides: dict):
        self.params = Params.resolve(overrides=overrides)
        self.sim = Simulation(self.params)
        self.chain = SensorChain.of(self.params)
        self.run(0.02)  # compiled kernels loaded, the start behind

    def run(self, duration: float) -> float:
        """Wall seconds for ``duration`` simulated seconds."""
        t0 = time.perf_counter()
        chunk = self.sim.run_for(duration)
        if self.chain is not None:
            self.chain.process(chunk.first_index, chunk.states, chunk.values)
        return time.perf_counter() - t0


def measure(name: str, base: dict, extra: dict, windows: int, duration: float) -> None:
    """Print one case's figures."""
    lin = Side({**base, "supports.bearing_model": "linear"})
    ball = Side({**base, **extra, "supports.bearing_model": "ball"})
    walls: dict[str, list[float]] = {"linear": [], "ball": []}
    ratios = []
    for r in range(windows):
        order = (("linear", lin), ("ball", ball)) if r % 2 == 0 else (
            ("ball", ball), ("linear", lin))
        got = {k: side.run(duration) for k, side in order}
        for k, w in got.items():
            walls[k].append(w)
        ratios.append(got["ball"] / got["linear"])
    q = statistics.quantiles(ratios, n=4)
    simulated = windows * duration + 0.02
    print(f"{name}: ball / linear {statistics.median(ratios):.2f}x "
          f"[{q[0]:.2f}-{q[2]:.2f}], real-time factor linear "
          f"{duration / statistics.median(walls['linear']):.1f}x, ball "
          f"{duration / statistics.median(walls['ball']):.1f}x")
    for k, side in (("linear", lin), ("ball", ball)):
        s = side.sim.solver_stats()
        print(f"  {k}: per simulated s {s['steps'] / simulated:.0f} steps, "
              f"{s['rhs_evaluations'] / simulated:.0f} evaluations")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--windows", type=int, default=20)
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per window")
    ap.add_argument("--cpu", type=int, default=0)
    ap.add_argument("--cases", nargs="*", choices=list(CASES), default=list(CASES))
    args = ap.parse_args()
    os.sched_setaffinity(0, {args.cpu})
    for name in args.cases:
        measure(name, *CASES[name], args.windows, args.duration)


if __name__ == "__main__":
    main()
