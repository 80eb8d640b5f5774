"""Reading YAML that users hand us (parameter files, scenarios, dataset specs), bounded.

A parameter file is a small mapping of keys to scalars and short lists. Anything else is
refused with one clear line, quickly and in bounded memory, whatever the file holds:

- at most MAX_FILE_BYTES, UTF-8 text (binary content and other encodings are named);
- no anchors or aliases (they are how a few hundred bytes become gigabytes: the "billion
  laughs" and list bombs), at most MAX_DEPTH levels of nesting;
- no duplicate keys in a mapping (YAML would keep the last one silently);
- numbers of at most MAX_NUMBER_CHARS characters (Python refuses to convert integers of
  more than 4300 digits, and no parameter needs more than a few);
- at most MAX_NODES values in all (a list of 300,000 zeros fits in a megabyte, and would
  take seconds to build before anything could refuse it).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from gear_vib_node.errors import ParamError, shorten

MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 8
MAX_NUMBER_CHARS = 100
MAX_NODES = 10_000  # scalars, lists and mappings in one file: a parameter file has ~100


class _Refused(yaml.YAMLError):
    """A construct we do not accept, at a place in the file."""

    def __init__(self, problem: str, mark: yaml.Mark | None):
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader without anchors and aliases, with a depth limit, duplicate-key detection
    and bounded numbers."""

    def __init__(self, stream: str, max_nodes: int = MAX_NODES):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0
        self._max_nodes = max_nodes

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(f"aliases (*{event.anchor[:20]}) are not allowed",
                           event.start_mark)
        if getattr(event, "anchor", None) is not None:
            raise _Refused(f"anchors (&{event.anchor[:20]}) are not allowed",
                           event.start_mark)
        self._depth += 1
        self._nodes += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(f"nesting deeper than {MAX_DEPTH} levels", event.start_mark)
        if self._nodes > self._max_nodes:
            raise _Refused(f"more than {self._max_nodes} values (the limit of this kind of "
                           "file)", event.start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                dup = key in seen
            except TypeError as exc:  # an unhashable key: a list or mapping used as a key
                raise _Refused("a key must be a name, not a list or mapping",
                               key_node.start_mark) from exc
            if dup:
                raise _Refused(f"duplicate key {shorten(key, 40)}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)

    def _bounded_number(self, node, convert):
        if len(node.value) > MAX_NUMBER_CHARS:
            raise _Refused(f"a number of {len(node.value)} characters; allowed at most "
                           f"{MAX_NUMBER_CHARS}", node.start_mark)
        return convert(self, node)

    def construct_yaml_int(self, node):
        return self._bounded_number(node, yaml.SafeLoader.construct_yaml_int)

    def construct_yaml_float(self, node):
        return self._bounded_number(node, yaml.SafeLoader.construct_yaml_float)


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)
_BoundedLoader.add_constructor("tag:yaml.org,2002:float", _BoundedLoader.construct_yaml_float)
_BoundedLoader.add_constructor("tag:yaml.org,2002:map", yaml.SafeLoader.construct_yaml_map)


def read_text(path: str | Path, what: str = "parameter file") -> str:
    """The file's text: bounded in size, UTF-8, not binary; ParamError otherwise."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ParamError(f"{what} {path}: is a directory; allowed: a YAML file")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ParamError(f"{what} {path}: {size} bytes; allowed at most "
                             f"{MAX_FILE_BYTES} bytes of YAML")
        data = path.read_bytes()
    except OSError as exc:
        raise ParamError(f"{what} {path}: cannot read ({exc.strerror or exc})") from exc
    nul = data.find(b"\x00")
    if nul >= 0:
        raise ParamError(f"{what} {path}: binary content (a NUL byte at offset {nul}); "
                         "allowed: YAML text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParamError(f"{what} {path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                         f"offset {exc.start}); allowed: YAML in UTF-8") from exc


def parse(text: str, source: str, max_nodes: int = MAX_NODES) -> Any:
    """YAML text -> Python data with the bounds of this module; ParamError on any problem.
    ``max_nodes``: the values a file of this kind may hold (a scenario's steps need more
    than a parameter file)."""
    loader = _BoundedLoader(text, max_nodes)
    try:
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        raise ParamError(f"{source}: malformed YAML: {_problem(exc)}") from exc
    except (ValueError, OverflowError, RecursionError) as exc:
        raise ParamError(f"{source}: malformed YAML: {str(exc)[:200]}") from exc
    finally:
        loader.dispose()


def _problem(exc: yaml.YAMLError) -> str:
    """PyYAML's error on one line: what and where (line:column, 1-based)."""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    return f"{problem[:200]}{where}"


def load_mapping(path: str | Path, what: str = "parameter file") -> Mapping[str, Any]:
    """A YAML file whose top level is a mapping (an empty file is an empty mapping)."""
    doc = parse(read_text(path, what), f"{what} {path}")
    if doc is None:
        return {}
    if not isinstance(doc, Mapping):
        raise ParamError(f"{what} {path}: expected a mapping at top level, "
                         f"got {type(doc).__name__}")
    return doc
