"""A run's parameters: the schema's defaults, then a preset, files and overrides, each
key coerced and range-checked by the schema (``config.keys``), then the cross-key rules
(``config.rules``).

Values are SI unless the key's suffix says otherwise (``_mm``, ``_deg``, ``_um``, ``_rpm``,
``_cp``, ``_kgmm2``). Geometry keys keep the units gear tables are written in, because that
is how users copy them from drawings; the model converts once, in ``model.geometry``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gear_vib_node.config import rules
from gear_vib_node.config.files import load_yaml
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.presets import preset_values
from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.schema import tree

__all__ = ["SCHEMA", "ParamError", "Params", "defaults", "suggest"]


ALIASES = {a.lower(): k for k, p in SCHEMA.items() for a in p.aliases}


def suggest(key: str) -> str:
    """A ' Did you mean ...?' hint with the closest keys of the schema (by their aliases,
    then by spelling), or ''."""
    return tree.suggest(key, SCHEMA.keys(), ALIASES)


def defaults() -> dict[str, Any]:
    """Every key's schema default."""
    return {k: p.default for k, p in SCHEMA.items()}


@dataclass
class Params:
    """A resolved, validated parameter set (dotted key -> typed value); reads as a
    mapping, so ``dict(params)`` is its values."""

    values: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def resolve(
        cls,
        preset: str | None = None,
        files: Iterable[str | Path] = (),
        overrides: Mapping[str, Any] | None = None,
    ) -> Params:
        """Schema defaults, then the preset, then files in order, then overrides."""
        # cross-key rules hold for the result, not for each layer: a file may set a fault
        # whose stiffness model comes from the command line
        params = cls(defaults())
        params = params._applied(preset_values(preset))
        for f in files:
            params = params._applied(load_yaml(f))
        return params.updated(overrides or {})

    def updated(self, changes: Mapping[str, Any]) -> Params:
        """A new validated Params with ``changes`` applied; self is left untouched."""
        new = self._applied(changes)
        new.check_consistency()
        return new

    def _applied(self, changes: Mapping[str, Any]) -> Params:
        """``changes`` coerced and range-checked key by key, without the cross-key rules."""
        values = dict(self.values)
        for key, raw in changes.items():
            if key not in SCHEMA:
                raise ParamError(f"unknown parameter {shorten(key)}.{suggest(key)}")
            spec = SCHEMA[key]
            value = spec.coerce(raw)
            spec.check(value)
            values[key] = value
        return Params(values)

    def check_consistency(self) -> None:
        """Cross-key rules the single-key ranges cannot state (``config.rules``)."""
        rules.check(self.values)

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def __contains__(self, key: object) -> bool:
        return key in self.values

    def __iter__(self) -> Iterator[str]:
        return iter(self.values)

    def __len__(self) -> int:
        return len(self.values)

    def keys(self) -> Iterable[str]:
        """The dotted keys (``dict(params)`` reads them)."""
        return self.values.keys()

    @property
    def samples_per_chunk(self) -> int:
        """Output samples in one chunk: output.chunk_s at output.sample_rate_hz, >= 1."""
        return max(1, int(round(self["output.chunk_s"] * self["output.sample_rate_hz"])))

    def to_json(self) -> str:
        """The resolved parameters as JSON (sorted dotted keys), stored with every output."""
        return json.dumps(self.values, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Params:
        """Rebuild (and re-validate) from ``to_json`` output."""
        return cls(defaults()).updated(json.loads(text))
