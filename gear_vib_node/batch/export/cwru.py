"""CWRU: one .mat per member in the layout of the Case Western Reserve University bearing
data centre's files, so code written for those reads these unchanged.

A member of index i (m00012: 12) is ``<id>.mat`` with ``<id>`` = i in at least three
digits (``012.mat``), holding
- ``X<id>_DE_time``: the drive end's accelerometer, an (N, 1) float64 column: here the
  pinion-bearing accelerometer along y (sensor.locations ``pinion_bearing.y``; the
  pinion is the driving shaft);
- ``X<id>_FE_time``: the fan end's, (N, 1): the gear-bearing accelerometer along y
  (``gear_bearing.y``);
- ``X<id>RPM``: the shaft speed, 1 x 1: the pinion's (the ``speed_rpm`` label, rpm).

Both columns are resampled from the sensor's rate to ``--rate`` (12000 or 48000 Hz, the
CWRU rates) by ``scipy.signal.resample_poly``: a polyphase FIR with its Kaiser-windowed
low-pass at the lower Nyquist frequency, so nothing aliases. Above the sensor's own
Nyquist frequency a 48 kHz file holds nothing. The values stay in m/s^2 (the sensor's
unit; divide by 9.80665 for g). ``_index.csv`` maps each id to its member, split, fault
label, speed, rate and unit; ``_manifest.csv`` has every label.
"""

from __future__ import annotations

import csv
from fractions import Fraction
from pathlib import Path

import numpy as np

from gear_vib_node.batch.export.kind import ExportFormat, Member, Plan, Settings
from gear_vib_node.batch.export.members import Stream, recorded_streams
from gear_vib_node.errors import UserError

RATES = (12000.0, 48000.0)  # the CWRU files' rates (Hz)
ENDS = {"DE": "sensor_pinion_bearing_y", "FE": "sensor_gear_bearing_y"}
PLACES = {"DE": "pinion_bearing.y", "FE": "gear_bearing.y"}
INDEX = "_index.csv"


def cwru_id(index: int) -> str:
    """The CWRU-style number of a member (12 -> ``012``)."""
    return f"{index:03d}"


def ratio(rate_hz: float, source_hz: float) -> tuple[int, int]:
    """(up, down): the smallest integers with up / down = rate / source (Hz / Hz)."""
    r = (Fraction(rate_hz) / Fraction(source_hz)).limit_denominator(10_000)
    return r.numerator, r.denominator


class Cwru(ExportFormat):
    """The CWRU format (module docstring)."""

    name = "cwru"
    help = "one .mat per member in the CWRU bearing data's layout (X097_DE_time ...)"
    options = frozenset({"rate_hz"})
    default_dtype = "float64"  # as the CWRU files

    def channels(self, recorded: list[str], member: str) -> list[str]:
        """The drive end's and fan end's accelerometers, or one line naming the missing."""
        missing = [f"{PLACES[e]} ({e})" for e, n in ENDS.items() if n not in recorded]
        if missing:
            raise UserError(f"--format cwru: member {member} has no accelerometer at "
                            f"{' and '.join(missing)}; the CWRU layout needs "
                            f"{PLACES['DE']} (DE) and {PLACES['FE']} (FE) in "
                            "sensor.locations, with sensor.output acceleration or both")
        return list(ENDS.values())

    def check_options(self, settings: Settings) -> None:
        """The CWRU rates only."""
        super().check_options(settings)
        if settings.rate_hz is not None and settings.rate_hz not in RATES:
            raise UserError(f"--rate {settings.rate_hz:g}: allowed 12000 or 48000 (Hz, the "
                            "CWRU files' rates)")

    def write(self, plan: Plan, folder: Path) -> dict[str, dict[str, str]]:
        """One .mat per member (module docstring); member id -> its file and id."""
        from scipy.io import savemat

        rate = plan.settings.rate_hz or RATES[0]
        cells = {}
        for m in plan.members:
            streams = recorded_streams(m.path, m.params)
            ends = {e: streams[n] for e, n in zip(ENDS, self.channels(list(streams), m.id),
                                                   strict=True)}
            i = cwru_id(m.index)
            columns = {f"X{i}_{e}_time": resampled(s, rate)[:, None] for e, s in ends.items()}
            savemat(folder / f"{i}.mat", {**columns, f"X{i}RPM": np.array([[rpm(m)]])})
            cells[m.id] = {"export_file": f"{i}.mat", "cwru_id": i, "cwru_rate_hz": repr(rate),
                           "unit": ends["DE"].unit}
        _write_index(folder / INDEX, plan, cells)
        return cells


def resampled(s: Stream, rate_hz: float) -> np.ndarray:
    """A stream at ``rate_hz`` (Hz), float64, through resample_poly's anti-alias FIR."""
    from scipy.signal import resample_poly

    up, down = ratio(rate_hz, s.rate_hz)
    return resample_poly(np.asarray(s.values, dtype=np.float64), up, down)


def rpm(m: Member) -> float:
    """The pinion's speed (rpm): the member's label, else its parameter."""
    return float(m.labels.get("speed_rpm", m.params["operating.speed_rpm"]))


def _write_index(path: Path, plan: Plan, cells: dict[str, dict[str, str]]) -> None:
    """The small table of ids: file, member, split, fault, rpm, rate (Hz), unit."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["cwru_id", "file", "member", "split", "fault", "rpm", "rate_hz", "unit"])
        for m in plan.members:
            c = cells[m.id]
            w.writerow([c["cwru_id"], c["export_file"], m.id, m.split, m.labels.get("fault", ""),
                        repr(rpm(m)), c["cwru_rate_hz"], c["unit"]])


FORMAT = Cwru()
