"""`--ros-args` as ROS 2 reads them (`-p name:=value`, `-r __ns:=`, `-r __node:=`, `-r from:=to`) and ROS 2's name
resolution (`lfjax_ros2.dds`); plain Python, no DDS."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Sequence
from typing import Any

_BOOLS = {"true": True, "yes": True, "on": True, "false": False, "no": False, "off": False}
_INT = re.compile(r"[-+]?(0|[1-9][0-9]*)$")


def parse_value(text: str) -> Any:
    """A parameter value as ROS 2 reads `-p name:=value`: YAML bool, int, float, quoted or plain string, or a
    flow list of those (`[4.0, 4.0]`)."""
    s = text.strip()
    if s.startswith("[") and s.endswith("]"):
        inner = s[1:-1].strip()
        return [parse_value(item) for item in _split_list(inner)] if inner else []
    if len(s) >= 2 and s[0] == s[-1] and s[0] in "'\"":
        return s[1:-1]
    if s.lower() in _BOOLS:
        return _BOOLS[s.lower()]
    if _INT.match(s):
        return int(s)
    special = {".inf": math.inf, "+.inf": math.inf, "-.inf": -math.inf, ".nan": math.nan}
    if s.lower() in special:
        return special[s.lower()]
    try:
        return float(s)
    except ValueError:
        return s


def _split_list(inner: str) -> list[str]:
    """Split a flow list's items on commas outside quotes."""
    items, quote, start = [], "", 0
    for i, ch in enumerate(inner):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == ",":
            items.append(inner[start:i])
            start = i + 1
    items.append(inner[start:])
    return [item for item in items if item.strip()]


@dataclasses.dataclass
class RosArgs:
    """What `--ros-args` set: parameters, remaps (from → to), the node's namespace and name (None: the code's)."""

    params: dict[str, Any] = dataclasses.field(default_factory=dict)
    remaps: dict[str, str] = dataclasses.field(default_factory=dict)
    namespace: str | None = None
    node_name: str | None = None


def parse_ros_args(argv: Sequence[str] | None) -> RosArgs:
    """The ROS arguments in `argv` (those after `--ros-args`, up to `--`) → RosArgs. Unknown flags are refused."""
    out, argv = RosArgs(), list(argv or [])
    if "--ros-args" not in argv:
        return out
    rest = argv[argv.index("--ros-args") + 1:]
    i = 0
    while i < len(rest):
        flag = rest[i]
        if flag == "--":
            break
        if flag == "--ros-args":
            i += 1
            continue
        if flag not in ("-p", "--param", "-r", "--remap") or i + 1 >= len(rest) or ":=" not in rest[i + 1]:
            raise ValueError(f"--ros-args: expected '-p name:=value' or '-r from:=to', got {' '.join(rest[i:i + 2])!r}")
        key, value = rest[i + 1].split(":=", 1)
        if flag in ("-p", "--param"):
            out.params[key] = parse_value(value)
        elif key == "__ns":
            out.namespace = value
        elif key == "__node":
            out.node_name = value
        else:
            out.remaps[key] = value
        i += 2
    return out


def resolve_name(name: str, namespace: str, node_name: str, remaps: dict[str, str] | None = None) -> str:
    """A topic or service name as ROS 2 resolves it: absolute stays, `~/x` is under the node, relative under the
    namespace; a remap of the given or the resolved name wins."""
    remaps = remaps or {}
    if name in remaps:
        name = remaps[name]
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    if name.startswith("/"):
        full = name
    elif name.startswith("~"):
        full = f"{ns}/{node_name}{name[1:]}"
    else:
        full = f"{ns}/{name}"
    full = re.sub("/+", "/", full)
    return remaps.get(full, full)
