"""Parameter files: nested YAML, dotted keys, or the ROS 2 params-file form
``<node or /**>: ros__parameters: {...}``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gear_vib_node.errors import ParamError
from gear_vib_node.schema.tree import flatten
from gear_vib_node.schema.yaml_input import load_mapping


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a parameter file: dotted keys to raw values (``Params`` validates them).

    The file is read with the bounds of ``schema.yaml_input`` (size, encoding, no aliases,
    depth, duplicate keys); a key given twice, once nested and once dotted, is an error too.
    """
    doc = load_mapping(path)
    body = _strip_ros_wrapper(doc)
    if body is None:
        return {}
    if not isinstance(body, Mapping):
        raise ParamError(f"parameter file {path}: ros__parameters must be a mapping, "
                         f"got {type(body).__name__}")
    try:
        return flatten(body, strict=True)
    except ParamError as exc:
        raise ParamError(f"parameter file {path}: {exc}") from exc


def _strip_ros_wrapper(doc: Mapping[str, Any]) -> Mapping[str, Any]:
    """Unwrap ``<node or /**>: ros__parameters: {...}`` (ROS 2 params-file form)."""
    if len(doc) == 1:
        (inner,) = doc.values()
        if isinstance(inner, Mapping) and "ros__parameters" in inner:
            return inner["ros__parameters"]
    return doc
