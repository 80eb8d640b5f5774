"""What one parameter is: its key, type, default, unit, range and description, and how a
value given as text or YAML becomes that type and is checked against the range.

The project's keys are declared with ``Param`` by their owners (config/keys/, and each
fault kind in model/faults/); ``config.params`` puts them into the one schema. Nothing
here knows a key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.schema.yaml_input import parse


@dataclass(frozen=True)
class Param:
    """One schema entry.

    ``lo``/``hi`` bound the value (or every element of a list); ``lo_open``/``hi_open``
    make a bound exclusive. ``choices`` restricts strings. ``live`` marks keys that may
    change while the node streams (ROS read-only is ``not live``).
    """

    key: str
    type: str  # "float" | "int" | "bool" | "str" | "float_list" | "str_list"
    default: Any
    unit: str
    description: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    live: bool = False
    why: str = ""  # the reason for the range, appended to range errors
    aliases: tuple[str, ...] = ()  # other names users give it (z1, n1): "Did you mean"

    def range_text(self) -> str:
        """The allowed range in interval notation, e.g. ``(1, 2)`` or ``[0, 1.154) um``."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.type == "bool":
            return "true or false"
        if self.lo is None and self.hi is None:
            return "any"
        left = "(" if self.lo_open or self.lo is None else "["
        right = ")" if self.hi_open or self.hi is None else "]"
        lo = "-inf" if self.lo is None else self.fmt(self.lo)
        hi = "inf" if self.hi is None else self.fmt(self.hi)
        text = f"{left}{lo}, {hi}{right}"
        return f"{text} {self.unit}" if self.unit not in ("", "-") else text

    def fmt(self, x: float) -> str:
        """A bound or value as text: integers as integers, floats in %g."""
        if self.type == "int" and float(x).is_integer():
            return str(int(x))
        return f"{x:g}"

    def coerce(self, value: Any) -> Any:
        """Convert ``value`` (a YAML scalar, a string from ``--set``) to this key's type."""
        try:
            return _COERCE[self.type](value)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ParamError(
                f"{self.key}: {shorten(value)} is not a valid {self.type}"
                f" (expected {self.type}, range {self.range_text()})"
            ) from exc

    def check(self, value: Any) -> None:
        """Raise ParamError unless the (already coerced) value lies in range."""
        if self.type == "str_list":
            self._check_strings(value)
            return
        if self.choices and value not in self.choices:
            raise ParamError(f"{self.key}: {shorten(value)} is not allowed; "
                             f"{self.range_text()}")
        values = value if self.type == "float_list" else [value]
        if self.type in ("bool", "str"):
            return
        if self.type == "float_list" and len(values) > MAX_LIST:
            raise ParamError(f"{self.key}: {len(values)} values; allowed at most {MAX_LIST}")
        for v in values:
            if not math.isfinite(v):
                raise ParamError(f"{self.key}: {v!r} is not finite; allowed {self.range_text()}")
            low_bad = self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)
            high_bad = self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi)
            if low_bad or high_bad:
                unit = "" if self.unit in ("", "-") else f" {self.unit}"
                reason = f" ({self.why})" if self.why else ""
                raise ParamError(f"{self.key}: {self.fmt(v)}{unit} is out of range; allowed "
                                 f"{self.range_text()}{reason}")

    def _check_strings(self, values: list[str]) -> None:
        if len(values) > MAX_LIST:
            raise ParamError(f"{self.key}: {len(values)} values; allowed at most {MAX_LIST}")
        for v in values:
            if self.choices and v not in self.choices:
                raise ParamError(f"{self.key}: {shorten(v)} is not allowed; "
                                 f"{self.range_text()}")


MAX_LIST = 64  # elements of a list parameter


def _to_bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.strip().lower() in ("true", "1", "yes", "on"):
        return True
    if isinstance(v, str) and v.strip().lower() in ("false", "0", "no", "off"):
        return False
    raise ValueError(v)


MAX_NUMBER_CHARS = 100  # a number written with more characters is no parameter value


def _to_float(v: Any) -> float:
    if isinstance(v, bool) or (isinstance(v, str) and len(v) > MAX_NUMBER_CHARS):
        raise ValueError(v)
    if isinstance(v, int) and abs(v) > 1 << 1023:
        raise OverflowError(v)
    return float(v)


def _to_int(v: Any) -> int:
    f = _to_float(v)
    if not f.is_integer():
        raise ValueError(v)
    return int(f)


def _to_str(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError(v)
    return v


def _as_list(v: Any) -> list:
    """A list value from a list, a scalar, or text (``--set k=[1, 2]``, ``k=a,b``)."""
    if isinstance(v, str):
        text = v.strip()
        if not text:
            return []
        if text.startswith("["):
            try:
                v = parse(text, "list value")
            except ParamError as exc:
                raise ValueError(v) from exc
        else:
            v = [x.strip() for x in text.split(",")] if "," in text else [text]
    if not isinstance(v, (list, tuple)):
        v = [v]
    return list(v)


def _to_float_list(v: Any) -> list[float]:
    return [_to_float(x) for x in _as_list(v)]


def _to_str_list(v: Any) -> list[str]:
    return [_to_str(x) for x in _as_list(v)]


_COERCE = {
    "float": _to_float,
    "int": _to_int,
    "bool": _to_bool,
    "str": _to_str,
    "float_list": _to_float_list,
    "str_list": _to_str_list,
}
