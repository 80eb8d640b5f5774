"""A local cluster's start-up: what batch/cluster.CLUSTER_START_S stands for.

Per round, a small dataset (4 members of 0.05 s, npz) is made by ``gear-vib dataset`` in a
new process twice, alternating: with ``--workers 0`` (in that process) and with
``--workers N`` (a local cluster, one worker per core by default), each into a new
folder; the numba cache is warm (a first run fills it). The start-up is the cluster run's
wall time less the in-process run's, plus the members' own work (the sum of the
manifest's wall_s) less the busiest worker's share of it: the worker processes, each
importing the package and loading the compiled kernels, and their stopping. Prints each
round and the median.

Usage: python bench/bench_cluster_start.py [--rounds 5] [--workers N]
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from gear_vib_node.batch.cluster import CLUSTER_START_S, default_workers

SPEC = {"base": {"parameters": {"model.fractal": False}},
        "factors": {"operating.speed_rpm": [900, 1000, 1100, 1200]},
        "duration_s": 0.05, "transient_s": 0.01, "format": "npz"}


def made(spec: Path, out: Path, workers: int) -> float:
    """Wall seconds of ``gear-vib dataset`` in a new process."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gear_vib_node", "dataset", "--spec", str(spec),
                    "--out", str(out), "--workers", str(workers)], check=True,
                   capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=default_workers())
    args = ap.parse_args()
    n = args.workers
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.yaml"
        spec.write_text(yaml.safe_dump(SPEC))
        members = 1
        for values in SPEC["factors"].values():
            members *= len(values)
        made(spec, Path(tmp) / "warm", 0)
        starts = []
        for r in range(args.rounds):
            alone = made(spec, Path(tmp) / f"r{r}w0", 0)
            with open(Path(tmp) / f"r{r}w0" / "manifest.csv", newline="") as fh:
                work = sum(float(row["wall_s"]) for row in csv.DictReader(fh))
            cluster = made(spec, Path(tmp) / f"r{r}w{n}", n)
            starts.append(cluster - alone + work - work * math.ceil(members / n) / members)
            print(f"  round {r + 1}: in a process {alone:5.2f} s ({work:4.2f} s of members), "
                  f"on {n} workers {cluster:5.2f} s: start-up {starts[-1]:5.2f} s", flush=True)
    print(f"start-up of a local cluster of {n} workers: median {statistics.median(starts):.2f}"
          f" s ({min(starts):.2f} to {max(starts):.2f}); CLUSTER_START_S is "
          f"{CLUSTER_START_S:g} s")


if __name__ == "__main__":
    main()
