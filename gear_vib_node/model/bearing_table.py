"""The built-in deep-groove ball bearings, by designation: the ISO 15 boundary dimensions
(bore, outside diameter) and the ball set (balls, ball and pitch diameters, contact
angle), each row with its source.

Two rows are measured ball sets: the Case Western Reserve University Bearing Data
Center's drive-end and fan-end bearings (SKF 6205-2RS JEM and 6203-2RS JEM, on its
"Bearing specifications" page; their fault frequencies there follow from these
numbers). The others are estimates, not a maker's data: the pitch diameter is the mean
of bore and outside diameter, and the ball set is the series' usual complement (balls of
a standard inch size, ISO 3290, about 0.3 of the ring section). Makers differ by a ball
or a size: for a real machine set ``bearing.<body>_balls``, ``_ball_mm``, ``_pitch_mm``
and ``_contact_deg`` from the maker's data, which override the row.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gear_vib_node.errors import ParamError
from gear_vib_node.model.bearing_geometry import BallBearing

CWRU = "CWRU Bearing Data Center, bearing specifications (SKF {}-2RS JEM), measured"
ESTIMATE = ("estimate: ISO 15 bore and outside diameter, pitch their mean, the series' "
            "usual ball complement; not a maker's data")


@dataclass(frozen=True)
class Row:
    """One designation: bore and outside diameter (mm), its ball set, its source."""

    designation: str
    bore_mm: float
    outside_mm: float
    balls: int
    ball_mm: float
    pitch_mm: float | None = None  # None: the mean of bore and outside diameter
    contact_deg: float = 0.0
    source: str = ESTIMATE

    @property
    def bearing(self) -> BallBearing:
        pitch = self.pitch_mm if self.pitch_mm is not None else 0.5 * (
            self.bore_mm + self.outside_mm)
        return BallBearing(self.balls, self.ball_mm, pitch, self.contact_deg)


ROWS: tuple[Row, ...] = (
    Row("6200", 10, 30, 8, 4.762),
    Row("6201", 12, 32, 7, 5.953),
    Row("6202", 15, 35, 8, 5.953),
    Row("6203", 17, 40, 8, 6.7462, 28.4988, source=CWRU.format("6203")),
    Row("6204", 20, 47, 8, 7.938),
    Row("6205", 25, 52, 9, 7.94, 39.04, source=CWRU.format("6205")),
    Row("6206", 30, 62, 9, 9.525),
    Row("6207", 35, 72, 9, 11.112),
    Row("6208", 40, 80, 9, 12.7),
    Row("6209", 45, 85, 10, 12.7),
    Row("6210", 50, 90, 10, 12.7),
    Row("6300", 10, 35, 7, 6.35),
    Row("6301", 12, 37, 7, 6.747),
    Row("6302", 15, 42, 7, 7.144),
    Row("6303", 17, 47, 7, 8.731),
    Row("6304", 20, 52, 7, 9.525),
    Row("6305", 25, 62, 7, 11.509),
    Row("6306", 30, 72, 8, 12.303),
    Row("6307", 35, 80, 8, 13.494),
    Row("6308", 40, 90, 8, 15.081),
    Row("6309", 45, 100, 8, 17.462),
    Row("6310", 50, 110, 8, 19.05),
)
TABLE: dict[str, Row] = {r.designation: r for r in ROWS}
DESIGNATIONS: tuple[str, ...] = tuple(TABLE)


def markdown_table() -> str:
    """The table in markdown, for docs/BEARINGS.md, with each row's frequencies."""
    head = ("| designation | bore x OD (mm) | balls | ball (mm) | pitch (mm) | contact | "
            "FTF | BPFO | BPFI | BSF | k_c (N/m^1.5) | source |\n" + "|---" * 12 + "|\n")
    lines = []
    for r in ROWS:
        b = r.bearing
        f = b.frequencies()
        lines.append(
            f"| {r.designation} | {r.bore_mm:g} x {r.outside_mm:g} | {b.balls} | "
            f"{b.ball_mm:g} | {b.pitch_mm:g} | {b.contact_deg:g} deg | {f['ftf']:.4f} | "
            f"{f['bpfo']:.4f} | {f['bpfi']:.4f} | {f['bsf']:.4f} | "
            f"{b.contact_constants()[2]:.3g} | {r.source} |")
    return head + "\n".join(lines) + "\n"


OVERRIDES = ("balls", "ball_mm", "pitch_mm")


def bearing_of(params: Mapping[str, Any], body: str) -> BallBearing:
    """``body``'s bearing: its designation's ball set (``bearing.<body>``), with the
    override keys that are set (non-zero) in its place; ParamError naming the key when
    it cannot be."""
    row = TABLE[params[f"bearing.{body}"]].bearing
    given = {name: params[f"bearing.{body}_{name}"] for name in OVERRIDES}
    bearing = BallBearing(
        int(given["balls"]) or row.balls, given["ball_mm"] or row.ball_mm,
        given["pitch_mm"] or row.pitch_mm, params[f"bearing.{body}_contact_deg"])
    problem = bearing.problem()
    if problem:
        key = next((f"bearing.{body}_{n}" for n in OVERRIDES if given[n]), f"bearing.{body}")
        raise ParamError(f"{key}: {params[key]}: {problem}")
    return bearing
