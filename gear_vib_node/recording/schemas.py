"""ros2msg schema text (with dependencies) and RIHS01 type hashes, from the installed
message packages' share/ folders (the .msg and .json files rosidl installs).

The text follows rosbag2: the type's own .msg, then for every type it depends on, in
order of first use, a line of 80 '=' and ``MSG: pkg/Type`` followed by that type's .msg.
"""

from __future__ import annotations

import json
import re
import sys
from functools import cache
from pathlib import Path

from gear_vib_node.contract.topics import msgs_doc_dir
from gear_vib_node.host.extras import install_command

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
}
SEPARATOR = "=" * 80


@cache
def share_dir() -> Path:
    """The share/ folder that holds the message packages (the venv's, for PyPI ROS)."""
    candidates = [Path(sys.prefix) / "share", Path(sys.base_prefix) / "share"]
    candidates += [Path(p).parents[2] / "share" for p in sys.path if p.endswith("site-packages")]
    for c in candidates:
        if (c / "std_msgs" / "msg" / "Float64MultiArray.msg").exists():
            return c
    raise ModuleNotFoundError("the ROS message definitions (share/std_msgs/msg) are not "
                              f"installed: {install_command('mcap')}", name="std_msgs")


# message packages that ROS does not install here, carried by the project (msgs_doc/)
PROJECT_MSGS = msgs_doc_dir()


def _msg_path(type_name: str) -> Path:
    pkg, _, name = _split(type_name)
    own = PROJECT_MSGS / pkg / "msg" / f"{name}.msg"
    return own if own.exists() else share_dir() / pkg / "msg" / f"{name}.msg"


def _split(type_name: str) -> tuple[str, str, str]:
    parts = type_name.split("/")
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    raise ValueError(f"not a ROS type name: {type_name!r}")


def _dependencies(text: str, package: str) -> list[str]:
    """Types (pkg/msg/Name) that the fields of a .msg text use, in order."""
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        if "=" in line.split(None, 1)[-1] and len(line.split()) >= 2 and \
                re.match(r"^\w+\s+[A-Z0-9_]+\s*=", line):
            continue  # a constant
        base = re.sub(r"(\[.*\]|<=\d+)$", "", field_type)
        base = re.sub(r"<=\d+", "", base)
        if base in PRIMITIVES:
            continue
        if base == "Header":
            deps.append("std_msgs/msg/Header")
        elif "/" in base:
            pkg, name = base.split("/")[0], base.split("/")[-1]
            deps.append(f"{pkg}/msg/{name}")
        else:
            deps.append(f"{package}/msg/{base}")
    return deps


@cache
def message_definition(type_name: str) -> str:
    """The ros2msg schema text of ``type_name`` (e.g. std_msgs/msg/Float64MultiArray)."""
    root = _msg_path(type_name).read_text()
    order: list[str] = []
    texts: dict[str, str] = {}

    def visit(t: str) -> None:
        pkg = _split(t)[0]
        for dep in _dependencies(texts.get(t) or _msg_path(t).read_text(), pkg):
            if dep not in texts:
                texts[dep] = _msg_path(dep).read_text()
                order.append(dep)
                visit(dep)

    texts[type_name] = root
    visit(type_name)
    parts = [root.rstrip("\n")]
    for dep in order:
        pkg, _, name = _split(dep)
        parts.append(f"{SEPARATOR}\nMSG: {pkg}/{name}\n{texts[dep].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


@cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash rosidl computed for ``type_name``, or ''."""
    pkg, _, name = _split(type_name)
    path = share_dir() / pkg / "msg" / f"{name}.json"
    if not path.exists():
        return ""
    for entry in json.loads(path.read_text()).get("type_hashes", []):
        if entry.get("type_name") == f"{pkg}/msg/{name}":
            return str(entry.get("hash_string", ""))
    return ""
