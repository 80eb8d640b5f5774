"""What every fault kind declares (docs/ARCHITECTURE.md, "A new fault kind").

A fault kind is one module of this package holding one ``FaultKind``, ``KIND``, and listed
once in the registry (``__init__``). It declares:

- its keys (``keys``: schema Params with units, ranges and descriptions; the schema
  collects them), those that say how severe it is (``severity``: all zero is the healthy
  gear, bit for bit) and those that say where it sits (a gear, a tooth);
- its validation (``validate``: cross-key checks such as a tooth index below the gear's
  number of teeth) and its feasibility limits (``check_feasible``: what the model cannot
  describe, with the packed parameters at hand);
- its condition channels and dataset label columns: its live keys (``condition_keys``),
  and its ``name`` in the dataset's fault label;
- its section of docs/FAULTS.md (``doc``);
- its effect, as the generic effects of model/damage.py: per-tooth changes
  (``tooth_changes``), a profile deviation on every tooth of a gear (``deviation``) and
  pitch circles moved off their shafts (``pitch_offsets``), forces turning with a body
  (``rotating_forces``), forces turning at twice a body's angle (``coupling_forces``),
  defects in a ball bearing (``bearing_defects``) and the cages' slip (``cage_slip``).
  The tables and the kernels consume those and know no kind by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from gear_vib_node.errors import ParamError
from gear_vib_node.model.damage import (
    GEARS,
    BearingDefect,
    CageSlip,
    CouplingForce,
    Flank,
    FlankDeviation,
    PitchOffset,
    RotatingForce,
    ToothChange,
)
from gear_vib_node.schema.param import Param

Values = Mapping[str, Any]  # a parameter set: dotted key -> value


class FaultKind:
    """One kind of fault: its keys, checks, labels, doc and effect."""

    name: str = ""  # the dataset's fault label, e.g. "crack"
    keys: tuple[Param, ...] = ()
    severity: tuple[str, ...] = ()  # present when any of these is non-zero (or true)
    tooth_fault: bool = True  # acts on single teeth: needs the potential-energy stiffness
    doc: str = ""  # its section of docs/FAULTS.md, in markdown

    def present(self, params: Values) -> bool:
        """Whether the parameters carry this fault."""
        return any(bool(params[k]) for k in self.severity)

    def shown_key(self, params: Values) -> str:
        """The severity key a refusal names: the first one set."""
        return next((k for k in self.severity if params[k]), self.severity[0])

    @property
    def condition_keys(self) -> tuple[str, ...]:
        """The keys of its condition channels and dataset labels: the live ones."""
        return tuple(p.key for p in self.keys if p.live)

    @property
    def healthy(self) -> dict[str, Any]:
        """Every severity at its default: the healthy gear."""
        return {p.key: p.default for p in self.keys if p.key in self.severity}

    def gears(self, params: Values) -> tuple[str, ...]:
        """The gears it sits on (when present)."""
        return (params[f"fault.{self.name}_gear"],)

    def label(self, params: Values) -> str:
        """Its part of the dataset's fault label (its name; a kind with classes of its own
        says which)."""
        return self.name

    def describe(self, params: Values) -> str:
        """What is wrong, in words: "1.5 mm crack on pinion tooth 0"."""
        raise NotImplementedError(f"{type(self).__name__} says what it is")

    def variant(self, params: Values) -> dict[str, str]:
        """Which of its models describes it (a kind with variants says, by key name)."""
        return {}

    def validate(self, params: Values) -> None:
        """Cross-key checks of a complete parameter set; ParamError naming the key."""

    def check_feasible(self, params: Values, p: np.ndarray) -> None:
        """What the model cannot describe, with ``p`` the packed parameter vector
        (model/slots.P); ParamError naming the key."""

    def tooth_changes(self, params: Values, flanks: Mapping[str, Flank]) -> list[ToothChange]:
        """Its changes of single teeth; ``flanks``: each gear's flanks."""
        return []

    def deviation(self, params: Values, flanks: Mapping[str, Flank]) -> FlankDeviation | None:
        """Its profile deviation on every tooth of a gear, if any."""
        return None

    def pitch_offsets(self, params: Values) -> list[PitchOffset]:
        """The pitch circles it moves off their shafts."""
        return []

    def rotating_forces(self, params: Values) -> list[RotatingForce]:
        """The forces it puts on the bodies' centres, turning with them."""
        return []

    def coupling_forces(self, params: Values) -> list[CouplingForce]:
        """The forces it puts on the bodies' centres at twice their angle (a coupling's)."""
        return []

    def bearing_defects(self, params: Values) -> list[BearingDefect]:
        """The defects it puts in the bodies' ball bearings."""
        return []

    def cage_slip(self, params: Values) -> CageSlip | None:
        """How the ball bearings' cages slip, if it says."""
        return None


def location_keys(name: str, what: str) -> tuple[Param, Param]:
    """The keys ``fault.<name>_gear`` and ``fault.<name>_tooth``: where a fault of one tooth
    sits; ``what`` names it in their descriptions ("root crack")."""
    return (Param(f"fault.{name}_gear", "str", "pinion", "-", f"Which gear carries the {what}.",
                  choices=GEARS),
            Param(f"fault.{name}_tooth", "int", 0, "-",
                  f"Index of the tooth with the {what} (tooth 0 enters the mesh at t = 0; "
                  "below the gear's number of teeth).", lo=0, hi=999))


def teeth_of(params: Values, gear: str) -> int:
    """The number of teeth of ``gear`` (pinion or gear)."""
    return params["gear.teeth_pinion" if gear == "pinion" else "gear.teeth_gear"]


def check_tooth(params: Values, name: str) -> None:
    """``fault.<name>_tooth`` exists on its gear."""
    gear = params[f"fault.{name}_gear"]
    z = teeth_of(params, gear)
    tooth = params[f"fault.{name}_tooth"]
    if tooth >= z:
        raise ParamError(f"fault.{name}_tooth: {tooth} is out of range for the {gear} "
                         f"({z} teeth); allowed 0 .. {z - 1}")
