"""Measurement-chain benchmark: what the sensors cost beside the simulation, in one run.

Runs the default model (friction and fractal on, 1000 rpm, 51.2 kHz) for --duration
simulated seconds per repeat in chunks of output.chunk_s, alternating a run without the
chain and one with it (the two default sensors, and then four), and prints the real-time
factor of each (median of --repeats), the chain's own time per simulated second and its
share of the simulation's time. The chain must stay at most 10 % of the simulation.

Usage: python bench/bench_measurement.py [--repeats N] [--duration S]
"""

from __future__ import annotations

import argparse
import statistics
import time

from gear_vib_node.config.params import Params
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.numerics.simulation import Simulation

CASES = {"no sensors": "", "2 sensors (default)": "pinion_bearing.y,gear_bearing.y",
         "4 sensors": "pinion_bearing.x,pinion_bearing.y,gear_bearing.y,gear_bearing.z"}


def one_run(locations: str, duration: float) -> tuple[float, float]:
    """(wall s of the whole run, wall s of the chain alone) for ``duration`` simulated s."""
    params = Params.resolve(overrides={"sensor.locations": locations})
    sim = Simulation(params)
    sim.run_for(0.01)  # compiled kernels loaded, first steps out of the way
    chain = SensorChain.of(params)
    n = params.samples_per_chunk
    chunks = int(round(duration * sim.fs / n))
    in_chain = 0.0
    t0 = time.perf_counter()
    for _ in range(chunks):
        chunk = sim.run_samples(n)
        if chain is not None:
            t1 = time.perf_counter()
            chain.process(chunk.first_index, chunk.states, chunk.values)
            in_chain += time.perf_counter() - t1
    return time.perf_counter() - t0, in_chain


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s per run")
    args = ap.parse_args()
    one_run(CASES["4 sensors"], 0.1)  # compile the chain's kernels outside the timing
    walls = {name: [] for name in CASES}
    chain_s = {name: [] for name in CASES}
    for _ in range(args.repeats):
        for name, locations in CASES.items():
            wall, inside = one_run(locations, args.duration)
            walls[name].append(wall)
            chain_s[name].append(inside)
    base = statistics.median(walls["no sensors"])
    print(f"measurement chain, {args.repeats} alternating runs of {args.duration:g} s "
          "(medians):")
    for name in CASES:
        wall = statistics.median(walls[name])
        inside = statistics.median(chain_s[name])
        share = inside / (wall - inside) if wall > inside else 0.0
        print(f"  {name:22s} {args.duration / wall:6.2f}x real time  chain "
              f"{1e3 * inside / args.duration:6.2f} ms per simulated s = {100 * share:5.1f} % "
              f"of the simulation; run time {100 * (wall / base - 1):+5.1f} % against none")


if __name__ == "__main__":
    main()
