"""docs/PARAMETERS.md, generated from the schema (``gear-vib params --format markdown``);
a test keeps it current."""

from __future__ import annotations

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params


def parameters_markdown(params: Params) -> str:
    """The parameter reference (docs/PARAMETERS.md), generated from the schema."""
    lines = [
        "# Parameters",
        "",
        "Generated from the schema by `gear-vib params --format markdown`; a test keeps it",
        "current. Live keys may change while the node streams; the others are read-only",
        "there. Units are SI unless the key's suffix says otherwise.",
        "",
        "| key | type | default | unit | range | live | description |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, spec in SCHEMA.items():
        live = "yes" if spec.live else ""
        lines.append(f"| `{key}` | {spec.type} | {show_value(params[key])} | {spec.unit} | "
                     f"{spec.range_text()} | {live} | {spec.description} |")
    return "\n".join(lines) + "\n"


def show_value(value: object) -> str:
    """A value as the parameter reference writes it (YAML-like: true, [1, 2], %.6g)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(show_value(v) for v in value) + "]"
    return str(value)
