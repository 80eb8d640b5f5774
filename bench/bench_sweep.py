"""Sweep benchmark: a 301-value speed sweep, 500 to 2000 rpm, 200 transient and 100
recorded mesh cycles per value, with 1 and with 2 Dask workers, in one run.

Run inside a loopback-only network namespace (``make bench`` does): the local Dask
cluster talks TCP on 127.0.0.1. Prints wall times, points per second and the speed-up,
and checks that both runs wrote identical results.

Usage: python bench/bench_sweep.py [--step 5]
"""

from __future__ import annotations

import argparse
import socket
import sys
import tempfile
import time
from pathlib import Path

from gear_vib_node.batch.sweep import Axis, run_sweep, with_sweep_tolerances
from gear_vib_node.config.params import Params


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--step", type=float, default=5.0, help="rpm step (5 gives 301 values)")
    args = ap.parse_args()
    if {n for _, n in socket.if_nameindex()} - {"lo"}:
        sys.exit("bench_sweep: run inside a loopback-only network namespace (make bench)")
    axes = [Axis.of("operating.speed_rpm", 500, 2000, args.step)]
    params = with_sweep_tolerances(Params.resolve()).to_json()
    n = len(axes[0].values)
    print(f"gear_vib_node sweep benchmark: {n} speeds 500..2000 rpm, 200 transient + 100 "
          "recorded mesh cycles each, present model, friction + fractal, rtol 1e-7")
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}.csv"
            t0 = time.perf_counter()
            run_sweep(params, axes, out, 200, 100, workers=workers)
            walls[workers] = time.perf_counter() - t0
            print(f"  {workers} worker(s): {walls[workers]:6.1f} s wall, "
                  f"{n / walls[workers]:5.2f} points/s (includes cluster start-up)")
        same = (Path(tmp) / "w1.csv").read_bytes() == (Path(tmp) / "w2.csv").read_bytes()
    print(f"speed-up 2 vs 1 worker: {walls[1] / walls[2]:.2f}x; identical results: {same}")


if __name__ == "__main__":
    main()
