"""The parameter bridge: the schema as ROS parameters, both ways.

- every schema key is declared with a descriptor (description with unit and range,
  bounds, read-only unless live);
- a set from outside (the parameter services, ``gear-vib param set``, ``ros2 param set``)
  is answered in the schema's words: an unknown key names itself and the closest keys, a
  read-only key says so, an out-of-range value names the key, the value and the range;
- an integer for a double key (what ``ros2 param set ... 1200`` sends) is taken as the
  double it means, before rclpy's type check sees it;
- accepted live values go to ``LiveParams``, the one latest accepted set, which the
  compute thread applies between chunks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params, suggest
from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.runtime.pipeline import LiveParams
from gear_vib_node.schema.param import Param

_ROS_TYPES = {
    "float": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "bool": ParameterType.PARAMETER_BOOL,
    "str": ParameterType.PARAMETER_STRING,
    "float_list": ParameterType.PARAMETER_DOUBLE_ARRAY,
    "str_list": ParameterType.PARAMETER_STRING_ARRAY,
}
_PARAM_TYPES = {
    "float": Parameter.Type.DOUBLE,
    "int": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "str": Parameter.Type.STRING,
    "float_list": Parameter.Type.DOUBLE_ARRAY,
    "str_list": Parameter.Type.STRING_ARRAY,
}
ROS_OWN = ("use_sim_time",)  # rclpy declares these itself


def descriptor(spec: Param) -> ParameterDescriptor:
    """The ROS descriptor of a schema key: type, description with unit and range, bounds
    (closed; open ends are enforced by the schema's own check), read-only unless live."""
    text = f"{spec.description} Unit: {spec.unit}. Allowed: {spec.range_text()}."
    d = ParameterDescriptor(name=spec.key, type=_ROS_TYPES[spec.type], description=text,
                            read_only=not spec.live)
    if spec.type == "float" and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    elif spec.type == "int" and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                        step=1)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    return d


def _empty_list(spec: Param, value: Any) -> bool:
    return spec.type.endswith("_list") and not value


class ParameterBridge:
    """Declares the schema on ``node`` and answers sets; see the module docstring."""

    def __init__(self, node: Node, preset: str | None, files: Sequence[str],
                 cli_overrides: dict[str, Any], check: Callable[[Params], None]):
        self.node = node
        self.check = check
        self.live = LiveParams(self._declare(preset, files, cli_overrides))
        node.add_pre_set_parameters_callback(self._coerce_types)
        node.add_on_set_parameters_callback(self._on_set)

    def _declare(self, preset: str | None, files: Sequence[str],
                 cli_overrides: dict[str, Any]) -> Params:
        """Declare every schema key. Precedence: schema defaults < preset < our
        ``--params-file`` files < ROS overrides (``--ros-args -p`` / ``--params-file``)
        < ``--set``. rclpy keeps the ROS overrides in ``_parameter_overrides``; they are
        read there (rclpy has no public accessor) so that the schema validates and coerces
        them (an integer in a YAML file for a double key is a double) before declaring."""
        overrides = {name: p.value for name, p in self.node._parameter_overrides.items()
                     if name not in ROS_OWN}
        unknown = sorted(set(overrides) - set(SCHEMA))
        if unknown:
            raise ParamError(f"unknown parameter {unknown[0]!r}.{suggest(unknown[0])}")
        merged = Params.resolve(preset, files, {**overrides, **cli_overrides})
        self.check(merged)
        for key, spec in SCHEMA.items():
            value = merged[key]
            if _empty_list(spec, value):
                # an empty list would be typed as a byte array: declare the type, no value
                self.node.declare_parameter(key, _PARAM_TYPES[spec.type], descriptor(spec),
                                            ignore_override=True)
            else:
                self.node.declare_parameter(key, value, descriptor(spec),
                                            ignore_override=True)
        return merged

    # ---- sets from outside -----------------------------------------------------------
    def refusal(self, parameters: Sequence[Parameter]) -> str | None:
        """The schema's reason to refuse these sets, or None if they are fine."""
        changes = {}
        for p in parameters:
            spec = SCHEMA.get(p.name)
            if spec is None:
                if p.name in ROS_OWN:
                    continue
                return f"unknown parameter {shorten(p.name)}.{suggest(p.name)}"
            if not spec.live:
                return (f"{p.name} is read-only while streaming; set it at start "
                        f"(--set {p.name}=VALUE or --ros-args -p {p.name}:=VALUE)")
            changes[p.name] = _value(spec, p)
        if not changes:
            return None
        try:
            self.check(self.live.latest.updated(changes))
        except ParamError as exc:
            return str(exc)
        return None

    def _coerce_types(self, parameters: list[Parameter]) -> list[Parameter]:
        """Pre-set: a value our schema accepts is given the declared type (1200 -> 1200.0
        for a double key), so that rclpy's type check agrees with the schema."""
        out = []
        for p in parameters:
            spec = SCHEMA.get(p.name)
            if spec is None or p.type_ == _PARAM_TYPES[spec.type]:
                out.append(p)
                continue
            try:
                value = spec.coerce(_value(spec, p))
            except ParamError:
                out.append(p)  # refused later, in the schema's words
                continue
            out.append(Parameter(p.name, _PARAM_TYPES[spec.type], value))
        return out

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        """Accepted by rclpy's descriptors: now by the schema, into LiveParams."""
        changes = {}
        for p in parameters:
            spec = SCHEMA.get(p.name)
            if spec is None:
                continue  # rclpy's own (use_sim_time, ...)
            if not spec.live:
                return SetParametersResult(successful=False,
                                           reason=f"{p.name} is read-only while streaming")
            changes[p.name] = _value(spec, p)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            self.live.propose(changes, self.check)
        except ParamError as exc:
            self.node.get_logger().warning(f"rejected parameter update: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)


def _value(spec: Param, p: Parameter) -> Any:
    """The raw value of a ROS parameter as the schema's coercion takes it."""
    value = p.value
    if value is None:
        return [] if spec.type.endswith("_list") else value
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        return list(value)
    return value
