"""A long soak of the node at factor 1 while recording: resident memory, drift, overruns.

The node runs in its own process (as `make run` starts it, recording every topic into a
temporary bag that is removed at the end unless --keep); this process samples the node's
resident memory (/proc/<pid>/status VmRSS) every --every seconds and reads /diagnostics.
It prints a line per sample and, at the end:
- RSS after the first minute and at the end; the growth after the first minute, as the
  median of the last five minutes less the median of minutes 1 to 6 (a single sample
  also counts the chunks in flight at that moment: their range is printed too); and the
  slope of a straight line through the samples after the first minute (kB/min);
- drift: simulated time minus wall time over the run (s), from the arrival times of the
  `dte` chunks at this subscriber (each chunk's end time against the wall clock);
- overruns and saturated chunks, from /diagnostics;
- what was recorded (files, GB).

Usage (inside a loopback-only network namespace; `make soak` does this):
    python bench/soak_node.py [--duration-s 3600] [--every 10] [--keep] [--set KEY=VALUE ...]
--set overrides the node's parameters after the soak's own (e.g. realtime.factor=0 or
record.split_size_mb=20, to see whether memory follows chunks or files).
A full recording takes about 12.7 MB per simulated second (46 GB an hour); with less than
--duration-s x 14 MB free, the soak records `dte` and `/diagnostics` only, and says so.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BYTES_PER_S = 14e6  # a full recording at the defaults (763 MB a minute), with margin


def rss_kb(pid: int) -> int:
    """Resident set size of a process (kB)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


class Probe:
    """The node's latest /diagnostics key-values, and the first and latest arrival of a
    `dte` chunk: (wall time, simulated end time of the chunk)."""

    def __init__(self, ns: str):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("soak_probe")
        self.values: dict[str, str] = {}
        self.level = 0
        self.first: tuple[float, float] | None = None
        self.last: tuple[float, float] | None = None
        hardware_id = f"{ns}/gear_vib_node"

        def on_dte(msg):
            dt = msg.data[4] - msg.data[0]  # one sample period (4 columns)
            self.last = (time.monotonic(), msg.data[-4] + dt)
            self.first = self.first or self.last

        self.node.create_subscription(Float64MultiArray, f"{ns}/dte", on_dte, QoSProfile(
            depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))

        def on_diag(msg):
            for s in msg.status:
                if s.hardware_id == hardware_id:
                    self.values = {kv.key: kv.value for kv in s.values}
                    self.level = s.level[0] if isinstance(s.level, bytes) else int(s.level)

        self.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag,
                                      QoSProfile(depth=10))

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.05)

    def close(self) -> None:
        self.node.destroy_node()
        if self.rclpy.ok():  # Ctrl-C may have shut the context down already
            self.rclpy.shutdown()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=3600.0)
    ap.add_argument("--every", type=float, default=10.0, help="sampling period (s)")
    ap.add_argument("--keep", action="store_true", help="keep the recording")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a node parameter, after the soak's own (repeatable)")
    args = ap.parse_args()
    out = Path(tempfile.mkdtemp(prefix="gear_vib_soak_", dir="/var/tmp"))
    free = shutil.disk_usage(out).free
    sets = ["realtime.factor=1", "record.enabled=true", f"record.path={out}",
            "node.status_period_s=0"]
    what = "every topic"
    if free < args.duration_s * BYTES_PER_S:
        sets.append("record.topics=dte,/diagnostics")
        what = "dte and /diagnostics (not enough disk for every topic)"
    sets += args.set
    ns = "/soak"
    cmd = [sys.executable, "-m", "gear_vib_node"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.Popen([*cmd, "--ros-args", "-r", f"__ns:={ns}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        diag = Probe(ns)
    except BaseException:  # no node may outlive the soak
        proc.kill()
        raise
    print(f"soak: {args.duration_s:g} s, recording {what} into {out}; parameters "
          f"{' '.join(sets)}", flush=True)
    samples: list[tuple[float, int, float]] = []  # (wall since start, RSS kB, drift s)
    try:
        while (not diag.values or diag.first is None) and proc.poll() is None:
            diag.spin_for(0.5)
        t0 = time.monotonic()
        while time.monotonic() - t0 < args.duration_s and proc.poll() is None:
            diag.spin_for(args.every)
            wall = time.monotonic() - t0
            drift = (diag.last[1] - diag.first[1]) - (diag.last[0] - diag.first[0])
            samples.append((wall, rss_kb(proc.pid), drift))
            print(f"  {wall:7.0f} s  RSS {samples[-1][1] / 1024:7.1f} MB  drift "
                  f"{drift:+7.4f} s  overruns {diag.values.get('overruns')}  "
                  f"saturated {diag.values.get('saturated_chunks')}  recording "
                  f"{diag.values.get('recording')}", flush=True)
    except KeyboardInterrupt:
        print("soak: interrupted; the figures of what ran", flush=True)
    finally:
        final = dict(diag.values)
        proc.terminate()
        proc.wait(120)
        diag.close()
        report(samples, final, out)
        if not args.keep:
            shutil.rmtree(out, ignore_errors=True)
    return 0


def report(samples: list[tuple[float, int, float]], final: dict[str, str], out: Path) -> None:
    """The figures of the soak."""
    wall = np.array([s[0] for s in samples])
    rss = np.array([s[1] for s in samples], dtype=float) / 1024.0
    after = wall >= 60.0
    files = list(out.rglob("*.mcap"))
    size = sum(f.stat().st_size for f in files) / 1e9
    print("soak figures")
    if after.sum() >= 2:
        slope = np.polyfit(wall[after] / 60.0, rss[after] * 1024.0, 1)[0]
        early = rss[after & (wall < 360.0)]  # minutes 1 to 6
        late = rss[wall >= wall[-1] - 300.0]  # the last 5 minutes
        print(f"  RSS after 1 min {rss[after][0]:.1f} MB, at the end {rss[-1]:.1f} MB; "
              f"growth after 1 min (median of the last 5 min - median of min 1-6) "
              f"{np.median(late) - np.median(early):+.2f} MB; slope {slope:+.1f} kB/min")
        print(f"  samples after 1 min within [{rss[after].min():.1f}, {rss[after].max():.1f}] "
              f"MB (largest above the first {rss[after].max() - rss[after][0]:+.2f} MB: a "
              "sample counts the chunks in flight at that moment)")
    drift = np.array([s[2] for s in samples])
    if samples:
        print(f"  drift (simulated - wall, at the subscriber) over {wall[-1]:.0f} s: "
              f"{drift[-1] * 1e3:+.2f} ms at the end, within [{drift.min() * 1e3:+.2f}, "
              f"{drift.max() * 1e3:+.2f}] ms")
    print(f"  overruns {final.get('overruns')}, saturated {final.get('saturated_chunks')}, "
          f"errors {final.get('errors')}, recording {final.get('recording')}")
    print(f"  recorded {len(files)} files, {size:.2f} GB")


if __name__ == "__main__":
    raise SystemExit(main())
