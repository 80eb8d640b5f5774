"""The support model's switch and the ball bearings' keys: which bearing sits under each
body (a designation of model/bearing_table.py), the overrides of its ball set, its
clearance and its journal's mass. Read only with ``supports.bearing_model: ball``."""

from __future__ import annotations

from gear_vib_node.model.bearing_table import DESIGNATIONS
from gear_vib_node.model.damage import GEARS
from gear_vib_node.schema.param import Param

DEFAULT_BEARING = {"pinion": "6205", "gear": "6208"}
DEFAULT_JOURNAL_KG = {"pinion": 0.1, "gear": 0.2}


def _per_body(body: str) -> tuple[Param, ...]:
    name = body.capitalize()
    table = f"0 = the bearing.{body} row"
    return (
        Param(f"bearing.{body}", "str", DEFAULT_BEARING[body], "-",
              f"{name}'s ball bearing, a deep-groove designation of the built-in table "
              "(docs/BEARINGS.md; with supports.bearing_model ball).", choices=DESIGNATIONS),
        Param(f"bearing.{body}_balls", "int", 0, "-",
              f"{name} bearing: number of balls Z ({table}).", lo=0, hi=60,
              why="0 takes the table's; a bearing has at least 3"),
        Param(f"bearing.{body}_ball_mm", "float", 0.0, "mm",
              f"{name} bearing: ball diameter d ({table}).", lo=0.0, hi=200.0),
        Param(f"bearing.{body}_pitch_mm", "float", 0.0, "mm",
              f"{name} bearing: pitch diameter D ({table}).", lo=0.0, hi=2000.0),
        Param(f"bearing.{body}_contact_deg", "float", 0.0, "deg",
              f"{name} bearing: contact angle alpha (deep groove: 0).", lo=0.0, hi=45.0,
              hi_open=True),
        Param(f"bearing.{body}_journal_kg", "float", DEFAULT_JOURNAL_KG[body], "kg",
              f"{name} bearing: the journal's mass, its inner ring and the shaft's end "
              "between the shaft's spring and the balls.", lo=0.001, hi=100.0,
              why="below 1 g the journal's mode on the balls, above 50 kHz, sets the "
                  "solver's step"),
    )


BEARINGS: tuple[Param, ...] = (
    Param("supports.bearing_model", "str", "linear", "-",
          "linear: each radial support is a spring k_b in series with the shaft (Table 2); "
          "ball: a deep-groove ball bearing under a journal, Z Hertzian balls on a turning "
          "cage with a radial clearance (docs/BEARINGS.md). Bearing faults need ball.",
          choices=("linear", "ball")),
    *(p for body in GEARS for p in _per_body(body)),
    Param("bearing.clearance_um", "float", 10.0, "um",
          "Radial internal clearance of both bearings, the shaft's total radial play in "
          "the bearing (ISO 5753-1 group N for 10-50 mm bores: 2-28 um); each ball's "
          "contact starts at half of it.", lo=0.0, hi=200.0,
          why="beyond C5's largest (about 0.1 mm for these bores) a journal loose by "
              "half a millimetre rattles faster than the solver resolves"),
)
