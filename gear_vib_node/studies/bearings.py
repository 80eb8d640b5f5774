"""``make bearings``: the figures of docs/BEARINGS.md.

On the Table 2 pair with the ``ball`` supports, the pinion's 6205 under its static load:
the ball loads of the load zone and the bearing's radial stiffness as the balls pass (the
varying compliance of a healthy bearing); then at 1500 rpm a healthy bearing and one with
a 0.356 mm defect on the outer race, the inner race and a ball, each seen by the
accelerometer on the pinion's bearing (time signal over four shaft revolutions, and the
squared-envelope spectrum with the fault frequencies marked).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.model.ball_supports import static_loads
from gear_vib_node.model.bearing import static_load, stiffness_at
from gear_vib_node.model.bearing_table import bearing_of
from gear_vib_node.model.packing import pack
from gear_vib_node.model.slots import B
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.plots.envelope import plot_envelope
from gear_vib_node.plots.style import new_figure, save_figure

RPM = 1500.0
DEFECT_MM = 0.356
LOCATIONS = ("none", "outer", "inner", "ball")
START_S, RUN_S = 0.3, 2.0
SENSOR = "pinion_bearing.y"


def load_zone(out: Path) -> Path:
    """Ball loads at the static load, and the radial stiffness over one ball pass."""
    params = Params.resolve(overrides={"supports.bearing_model": "ball"})
    m = pack(params)
    row = m.bearings[0].copy()
    journal = (params["bearing.pinion_journal_kg"], params["bearing.gear_journal_kg"])
    load = static_loads(m.p, journal)[0]
    z = int(row[B.Z])
    fig = new_figure(figsize=(10, 4.2), layout="constrained")
    ax, bx = fig.add_subplot(1, 2, 1, projection="polar"), fig.add_subplot(1, 2, 2)
    u = static_load(row, load, row[B.PHI0])
    angles = row[B.PHI0] + 2 * np.pi * np.arange(z) / z
    delta = u[0] * np.cos(angles) + u[1] * np.sin(angles) - row[B.CR]
    q = row[B.KC] * np.clip(delta, 0.0, None) ** 1.5
    ax.bar(angles, q, width=0.15, color="C0")
    ax.set_title(f"ball loads (N) under {np.hypot(*load):.0f} N, ball 0 at the load's centre",
                 fontsize=9)
    pitch = 2 * math.pi / z
    shifts = np.linspace(0.0, pitch, 61)
    ks = []
    for s in shifts:
        r = row.copy()
        r[B.PHI0] = row[B.PHI0] + s
        ks.append(stiffness_at(r, load)[1])
    bx.plot(np.degrees(shifts), np.array(ks) / 1e6, color="C1")
    bx.set_xlabel("cage angle past ball 0 at the load's centre (deg)")
    bx.set_ylabel("tangent radial stiffness along the load (MN/m)")
    bx.set_title(f"6205, {params['bearing.clearance_um']:g} um clearance: the compliance "
                 "varies at the ball-pass rate", fontsize=9)
    bx.grid(alpha=0.3)
    return save_figure(fig, out / "load_zone.png")


def sensor_signal(location: str) -> tuple[np.ndarray, float, Params]:
    """The pinion bearing's accelerometer, RUN_S after START_S, and its rate (Hz)."""
    over = {"supports.bearing_model": "ball", "operating.speed_rpm": RPM,
            "sensor.locations": [SENSOR]}
    if location != "none":
        over.update({"fault.bearing_location": location,
                     "fault.bearing_defect_mm": DEFECT_MM})
    params = Params.resolve(overrides=over)
    sim, chain = Simulation(params), SensorChain.of(params)
    start = sim.run_for(START_S)
    chain.process(start.first_index, start.states, start.values)
    chunk = sim.run_for(RUN_S)
    return chain.process(chunk.first_index, chunk.states, chunk.values).table[:, 1], \
        chain.rate_hz, params


def defects(out: Path) -> list[Path]:
    """Per location: its time signal over four revolutions, and its envelope spectrum."""
    paths = []
    fig = new_figure(figsize=(10, 7), layout="constrained")
    shaft_hz = RPM / 60.0
    for i, loc in enumerate(LOCATIONS):
        x, fs, params = sensor_signal(loc)
        n = int(round(4 * fs / shaft_hz))
        ax = fig.add_subplot(len(LOCATIONS), 1, i + 1)
        ax.plot(np.arange(n) / fs * 1e3, x[:n], lw=0.5)
        ax.set_ylabel(f"{loc} (m/s$^2$)")
        ax.grid(alpha=0.3)
        orders = bearing_of(params, "pinion").frequencies()
        paths.append(plot_envelope(
            x, fs, shaft_hz, orders, out / f"envelope_{loc}.png",
            f"{'healthy' if loc == 'none' else f'{DEFECT_MM} mm {loc}'} 6205, {RPM:g} rpm",
            SENSOR, "m/s^2", 0.4 * fs))
    fig.axes[-1].set_xlabel("t (ms), four shaft revolutions")
    fig.suptitle(f"{SENSOR} at {RPM:g} rpm: healthy, then a {DEFECT_MM} mm defect on the "
                 "outer race, the inner race and a ball", fontsize=10)
    paths.insert(0, save_figure(fig, out / "defects_time.png"))
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gear_vib_node.studies.bearings",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/figures/bearings", help="the figures' folder")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for p in [load_zone(out), *defects(out)]:
        print(f"wrote {p}")
    print(f"{time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
