"""Dotted keys and the trees users write them in: ``a: {b: 1}`` in YAML is ``a.b = 1``,
``--set a.b=1`` on the command line; and the hint for a key that is not there."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

from gear_vib_node.errors import ParamError, shorten


def flatten(tree: Mapping[str, Any], prefix: str = "", strict: bool = False
            ) -> dict[str, Any]:
    """Nested mapping -> dotted keys. Lists are values, not subtrees.

    ``strict``: a key reached twice (``a: {b: 1}`` beside ``a.b: 2``) is a ParamError, and
    keys must be text.
    """
    flat: dict[str, Any] = {}
    for k, v in tree.items():
        if strict and not isinstance(k, str):
            raise ParamError(f"key {shorten(k)} is not a name; allowed: dotted names "
                             "such as operating.speed_rpm")
        key = f"{prefix}{k}"
        sub = flatten(v, key + ".", strict) if isinstance(v, Mapping) else {key: v}
        if strict:
            for dup in sub.keys() & flat.keys():
                raise ParamError(f"{dup} is given twice (nested and dotted); give it once")
        flat.update(sub)
    return flat


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted keys -> nested mapping (the YAML form)."""
    tree: dict[str, Any] = {}
    for key, value in flat.items():
        node = tree
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def parse_assignment(text: str) -> tuple[str, str]:
    """Split a CLI ``key=value`` into its parts."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ParamError(f"--set {text!r}: expected key=value, e.g. operating.speed_rpm=1200")
    return key.strip(), value.strip()


def suggest(key: str, keys: Iterable[str], aliases: Mapping[str, str] | None = None) -> str:
    """A ' Did you mean ...?' hint with the closest of ``keys``, or ''. ``aliases``
    (another name -> key) suggests by meaning: ``gear.z1`` -> ``gear.teeth_pinion``."""
    if not isinstance(key, str) or len(key) > 200:  # no key is that long; nothing is close
        return ""
    keys = list(keys)
    leaf = key.rsplit(".", 1)[-1].lower()
    meant = [aliases[n] for n in (key.lower(), leaf) if aliases and n in aliases]
    if meant:
        return f" Did you mean: {meant[0]}?"
    close = difflib.get_close_matches(key, keys, n=3, cutoff=0.5)
    if not close:
        leaf = key.rsplit(".", 1)[-1]
        close = [k for k in keys if k.rsplit(".", 1)[-1] == leaf]
    return f" Did you mean: {', '.join(close)}?" if close else ""
