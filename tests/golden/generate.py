"""The golden outputs: digests of every array of the cases the house move must not change.

Run through the command line only (``gear_vib_node.cli:main``), so that the same script
works on any commit that has the CLI: ``python tests/golden/generate.py --out DIGESTS``
from a checkout writes the digests of that checkout's outputs. ``digests.json`` beside
this file was made so from a worktree of 9adc240 (see tests/golden/README.md);
tests/test_golden.py makes the same outputs with the tree under test and compares.

A digest is the SHA-256 of an array's dtype, shape and bytes (npz), or of a topic's
messages in order, each its log time and CDR payload (MCAP), so a single flipped bit
anywhere fails, and the report names the array or topic.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
START = "2026-12-01T08:00:00Z"

PE = ["mesh.stiffness_model=potential_energy"]
FAULTS = [*PE, "fault.crack_depth_mm=1.0", "fault.crack_tooth=2",
          "fault.spall_depth_um=40", "fault.spall_gear=gear", "fault.spall_tooth=5",
          "fault.pitting_area=0.1", "fault.pitting_tooth=9", "fault.pitting_teeth=2",
          "fault.pinion_eccentricity_um=15", "fault.gear_eccentricity_um=10",
          "fault.gear_eccentricity_phase_deg=30", "tacho.shafts=both",
          "tacho.pulses_per_rev=3", "sensor.locations=pinion_bearing.y,gear_bearing.x,pinion.z",
          "sensor.output=both"]
WEAR_BREAKAGE = [*PE, "fault.wear_depth_um=5", "fault.wear_gear=gear",
                 "fault.tip_loss_mm=0.8", "fault.breakage_tooth=4",
                 "gear.helix_angle_deg=0"]
MISSING = [*PE, "fault.missing_tooth=true", "fault.breakage_gear=gear",
           "fault.breakage_tooth=1"]
TRADITIONAL = ["model.kind=traditional", "model.friction=false", "model.fractal=false"]
RANDOM_LOAD = ["operating.torque_noise_nm=3", "operating.torque_noise_seed=7",
               "operating.speed_ramp_rpm_per_s=4000"]
SCENARIO = """\
end: hold
steps:
  - at: 0.0
    set: {operating.speed_rpm: 900, operating.pinion_torque: 30}
  - at: 0.05
    set: {operating.pinion_torque: 60}
  - at: 0.08
    set: {operating.speed_rpm: 1100}
  - at: 0.12
    ramp: {operating.pinion_torque: 40, surface.ra_um: 0.3}
    over: 0.06
"""

# name -> (simulate duration s, transient s, --set assignments, scenario text or None)
CASES: dict[str, tuple[float, float, list[str], str | None]] = {
    "defaults": (0.2, 0.0, [], None),
    "faults_pe": (0.12, 0.02, FAULTS, None),
    "wear_breakage_spur": (0.06, 0.0, WEAR_BREAKAGE, None),
    "missing_tooth": (0.06, 0.0, MISSING, None),
    "scenario_random_load": (0.2, 0.0, RANDOM_LOAD, SCENARIO),
    "traditional": (0.1, 0.0, TRADITIONAL, None),
}
# name -> --set assignments of `gear-vib stiffness --json`
STIFFNESS = {
    "healthy": PE,
    "crack": [*PE, "fault.crack_depth_mm=1.5", "fault.crack_extent=0.6"],
    "spall": [*PE, "fault.spall_depth_um=30"],
    "pitting": [*PE, "fault.pitting_area=0.2", "fault.pitting_teeth=3"],
    "breakage": [*PE, "fault.tip_loss_mm=1.0"],
    "wear": [*PE, "fault.wear_depth_um=8"],
    "contact_lines": [],
}


def _cli(argv: list[str]) -> str:
    """Run ``gear-vib ARGV`` in this process; its stdout (fails on a non-zero exit)."""
    from gear_vib_node.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    if code != 0:
        raise RuntimeError(f"gear-vib {' '.join(argv)}: exit {code}")
    return out.getvalue()


def _sha(*parts: bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()


def npz_digest(path: Path) -> dict[str, str]:
    """Array name -> digest of dtype, shape and bytes."""
    out = {}
    with np.load(path, allow_pickle=False) as z:
        for name in sorted(z.files):
            a = z[name]
            out[name] = _sha(a.dtype.str.encode(), repr(a.shape).encode(),
                             np.ascontiguousarray(a).tobytes())
    return out


def mcap_digest(path: Path) -> dict[str, str]:
    """Per topic: its schema and the digest of its messages (log time, payload) in order;
    per metadata record (but the version): the digest of its items."""
    from mcap.reader import make_reader

    topics: dict[str, list[bytes]] = {}
    schemas: dict[str, str] = {}
    out: dict[str, str] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            topics.setdefault(channel.topic, []).append(
                message.log_time.to_bytes(8, "little") + message.data)
            schemas[channel.topic] = schema.name if schema is not None else ""
        f.seek(0)
        for record in make_reader(f).iter_metadata():
            items = {k: v for k, v in record.metadata.items() if k != "version"}
            out[f"metadata:{record.name}"] = _sha(json.dumps(items, sort_keys=True).encode())
    for topic in sorted(topics):
        out[f"topic:{topic}"] = f"{schemas[topic]} {len(topics[topic])} " + _sha(*topics[topic])
    return out


def cli_surface() -> dict[str, str]:
    """Every verb of the command line, its arguments (flags, choices, defaults), and
    every parameter key with its resolved default: what users type must not move."""
    import argparse as ap

    from gear_vib_node.cli import build_parser

    out = {}
    sub = next(a for a in build_parser()._actions if isinstance(a, ap._SubParsersAction))
    for verb, parser in sorted(sub.choices.items()):
        for a in parser._actions:
            out[f"arg:{verb}:{a.dest}"] = json.dumps(
                [a.option_strings, repr(a.choices), repr(a.default), repr(a.nargs),
                 a.required])
    for key, value in json.loads(_cli(["params", "--format", "json"])).items():
        out[f"param:{key}"] = json.dumps(value)
    return out


def generate(work: Path, cases: list[str] | None = None) -> dict[str, dict[str, str]]:
    """Run every case into ``work``; name -> its digests."""
    digests: dict[str, dict[str, str]] = {}
    for name, (duration, transient, sets, scenario) in CASES.items():
        if cases is not None and name not in cases:
            continue
        extra: list[str] = []
        if scenario is not None:
            # relative: the path is in params_json, which is compared too
            (work / f"{name}.yaml").write_text(scenario)
            extra = ["--scenario", f"{name}.yaml"]
        for suffix in ("npz", "mcap"):
            out = work / f"{name}.{suffix}"
            argv = ["simulate", "--duration", str(duration), "--transient", str(transient),
                    "--start-time", START, "--quiet", "--out", str(out), *extra]
            for s in sets:
                argv += ["--set", s]
            with contextlib.chdir(work):
                _cli(argv)
            digests[f"{name}.{suffix}"] = (npz_digest(out) if suffix == "npz"
                                           else mcap_digest(out))
    for name, sets in STIFFNESS.items():
        if cases is not None and f"stiffness_{name}" not in cases:
            continue
        argv = ["stiffness", "--json", "--points", "64"]
        for s in sets:
            argv += ["--set", s]
        figures = json.loads(_cli(argv))
        digests[f"stiffness_{name}"] = {k: json.dumps(v, sort_keys=True)
                                        for k, v in sorted(figures.items())}
    if cases is None or "cli" in cases:
        digests["cli"] = cli_surface()
    return digests


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "digests.json")
    ap.add_argument("--tree", type=Path, default=ROOT,
                    help="the checkout whose gear_vib_node runs (default: this one)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(args.tree.resolve()))
    with tempfile.TemporaryDirectory() as tmp:
        digests = generate(Path(tmp))
    args.out.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.out}: {sum(len(d) for d in digests.values())} digests of "
          f"{len(digests)} outputs", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
