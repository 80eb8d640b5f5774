"""The registry of fault kinds: one module each, listed here once, in the order of their
keys in the schema and of their channels in the condition topic.

Everything outside the kinds' own modules asks this registry (the schema for keys, the
rules for validation, the feasibility checks, the tables and the packed parameters for
effects, the condition topic and the datasets for labels, docs/FAULTS.md for the
sections) and names no kind.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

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
from gear_vib_node.model.faults import (
    bearing,
    breakage,
    crack,
    misalignment,
    pitting,
    runout,
    spall,
    unbalance,
    wear,
)
from gear_vib_node.model.faults.kind import FaultKind, Values
from gear_vib_node.schema.param import Param

KINDS: tuple[FaultKind, ...] = (crack.KIND, spall.KIND, pitting.KIND, breakage.KIND,
                                wear.KIND, runout.KIND, unbalance.KIND, bearing.KIND,
                                misalignment.KIND)
TOOTH_KINDS = tuple(k for k in KINDS if k.tooth_fault)
HEALTHY_LABEL = "healthy"  # the dataset's fault label without a fault


def keys() -> list[Param]:
    """Every kind's keys, for the schema."""
    return [p for kind in KINDS for p in kind.keys]


def condition_keys() -> list[Param]:
    """The keys of the condition channels (the live ones), in the registry's order."""
    return [p for kind in KINDS for p in kind.keys if p.live]


def tooth_fault_keys() -> tuple[str, ...]:
    """Every key of the kinds that change single teeth (the stiffness tables depend on
    them)."""
    return tuple(p.key for kind in TOOTH_KINDS for p in kind.keys)


def healthy_values() -> dict[str, Any]:
    """Every tooth fault's severity at its default: the healthy pair."""
    out: dict[str, Any] = {}
    for kind in TOOTH_KINDS:
        out.update(kind.healthy)
    return out


def present(params: Values) -> list[FaultKind]:
    """The kinds the parameters carry, in the registry's order."""
    return [kind for kind in KINDS if kind.present(params)]


def label(params: Values) -> str:
    """The dataset's fault label: the kinds present joined by ``+``, or ``healthy``."""
    return "+".join(kind.label(params) for kind in present(params)) or HEALTHY_LABEL


def tooth_fault_names(params: Values) -> list[str]:
    """What is wrong with the teeth, in words ("1 mm crack on pinion tooth 0", ...)."""
    return [kind.describe(params) for kind in present(params) if kind.tooth_fault]


def tooth_fault_variants(params: Values) -> dict[str, str]:
    """The models the present tooth faults are described by ({"crack_model": "tian",
    ...}), for reports."""
    return {k: v for kind in present(params) if kind.tooth_fault
            for k, v in kind.variant(params).items()}


def faulty_gears(params: Values) -> list[str]:
    """The gears ("pinion", "gear") with a tooth fault, in that order."""
    gears = {g for kind in present(params) if kind.tooth_fault for g in kind.gears(params)}
    return [g for g in GEARS if g in gears]


def validate(params: Values) -> None:
    """Tooth faults need the tooth-resolved stiffness; then each kind's own checks."""
    model = params["mesh.stiffness_model"]
    for kind in TOOTH_KINDS:
        if kind.present(params) and model != "potential_energy":
            shown = kind.shown_key(params)
            raise ParamError(
                f"{shown}: {params[shown]} needs mesh.stiffness_model potential_energy (a "
                "tooth fault changes single teeth, which only the tooth-resolved stiffness "
                f"knows); mesh.stiffness_model is {model}")
    for kind in KINDS:
        kind.validate(params)


def check_feasible(params: Values, p) -> None:
    """Each kind's feasibility limits, ``p`` the packed parameter vector."""
    for kind in KINDS:
        kind.check_feasible(params, p)


def tooth_effects(params: Values, flanks: Mapping[str, Flank]
                  ) -> tuple[list[ToothChange], list[FlankDeviation]]:
    """Every kind's changes of single teeth, and its deviations on every tooth of a gear."""
    changes = [c for kind in TOOTH_KINDS for c in kind.tooth_changes(params, flanks)]
    deviations = [d for kind in TOOTH_KINDS
                  if (d := kind.deviation(params, flanks)) is not None]
    return changes, deviations


def pitch_offsets(params: Values) -> dict[str, PitchOffset]:
    """The pitch-circle offset of each body that has one."""
    return _per_body(params, "pitch_offsets", "pitch offset of")


def rotating_forces(params: Values) -> dict[str, RotatingForce]:
    """The rotating force on each body that has one."""
    return _per_body(params, "rotating_forces", "rotating force on")


def coupling_forces(params: Values) -> dict[str, CouplingForce]:
    """The coupling's force on each body that has one."""
    return _per_body(params, "coupling_forces", "coupling force on")


def bearing_defects(params: Values) -> dict[str, BearingDefect]:
    """The defect in each body's ball bearing that has one."""
    return _per_body(params, "bearing_defects", "bearing defect in")


def cage_slip(params: Values) -> CageSlip:
    """How the ball bearings' cages slip (none: they do not)."""
    said = [s for kind in KINDS if (s := kind.cage_slip(params)) is not None]
    if len(said) > 1:
        raise ValueError("two fault kinds say how the cages slip")
    return said[0] if said else CageSlip(0.0, 0)


def _per_body(params: Values, effect: str, what: str) -> dict[str, Any]:
    """Every kind's ``effect`` (a method giving effects with a ``body``), by body; two
    kinds may not act on the same body that way (their effects would need adding as
    vectors)."""
    out: dict[str, Any] = {}
    for kind in KINDS:
        for item in getattr(kind, effect)(params):
            if item.body in out:
                raise ValueError(f"{kind.name}: a second {what} the {item.body}")
            out[item.body] = item
    return out


def doc_sections() -> str:
    """The fault models' sections of docs/FAULTS.md, in the registry's order."""
    return "\n\n".join(kind.doc.strip() for kind in KINDS) + "\n"
