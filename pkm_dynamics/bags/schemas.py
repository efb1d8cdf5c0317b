"""ROS 2 message definitions for MCAP schemas (``ros2msg`` with the full dependency text).

The text of a type is its ``.msg`` file followed, for every message type it uses (recursively,
depth first, each once), by a line of exactly 80 ``=``, ``MSG: pkg/Type`` and that type's
``.msg`` text: the layout rosbag2 writes and mcap_ros2 / rosbags parse.

Where the ``.msg`` files come from:
- ``pkm_dynamics`` (this package): ``msg_schemas/msg/*.msg`` of this repository (the single source of
  truth), else the installed interface package;
- every other package: ``<prefix>/share/<pkg>/msg/<Type>.msg`` of the ROS installation
  (the prefixes of ``AMENT_PREFIX_PATH``, then the Python prefix, where the Jazzy wheels put them).

Type hashes (``RIHS01_...``, rosbag2's ``type_description_hash``) are read from the ``.json``
type descriptions that rosidl installs next to the ``.msg`` files; without one (interface package
not built) the hash is computed from the definition text with ``rosbags``.
"""

from functools import lru_cache
import json
import os
from pathlib import Path
import re
import sys

from pkm_dynamics.bags.errors import BagError

SEPARATOR = "=" * 80
OWN_PACKAGE = "pkm_dynamics"      # the interface package (pkm_dynamics.ros.interfaces)
REPO_MSG_DIR = Path(__file__).resolve().parents[2] / "msg_schemas" / "msg"
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
_INFINITE = {"sec": 9223372036, "nsec": 854775807}   # rmw's "infinite" duration as rosbag2 writes it


def split_type(type_name):
    """'geometry_msgs/msg/Pose' or 'geometry_msgs/Pose' -> ('geometry_msgs', 'Pose')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f"not a ROS 2 message type name: {type_name!r} (expected pkg/msg/Type)")


def full_name(type_name):
    pkg, name = split_type(type_name)
    return f"{pkg}/msg/{name}"


def _prefixes():
    seen = []
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if p and p not in seen:
            seen.append(p)
    for p in (os.environ.get("PKM_ROS_WS") and str(Path(os.environ["PKM_ROS_WS"]) / "install" / OWN_PACKAGE),
              str(REPO_MSG_DIR.parents[1] / ".ros_ws" / "install" / OWN_PACKAGE), sys.prefix):
        if p and p not in seen:
            seen.append(p)
    return seen


def _share_file(pkg, name, suffix):
    for prefix in _prefixes():
        f = Path(prefix) / "share" / pkg / "msg" / f"{name}{suffix}"
        if f.is_file():
            return f
    return None


@lru_cache(maxsize=None)
def msg_text(type_name):
    """The ``.msg`` text of one type (no dependencies)."""
    pkg, name = split_type(type_name)
    f = REPO_MSG_DIR / f"{name}.msg" if pkg == OWN_PACKAGE else None
    if f is None or not f.is_file():
        f = _share_file(pkg, name, ".msg")
    if f is None:
        raise BagError(f"no message definition for {pkg}/msg/{name}: {name}.msg not found in "
                       f"share/{pkg}/msg of {', '.join(_prefixes())}")
    return f.read_text()


def _dependencies(pkg, text):
    """Message types used by the fields of a .msg text, in field order (pkg/Type)."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split()
        if len(fields) < 2 or "=" in fields[1] or "=" in fields[0]:
            continue                                  # constant definition or malformed
        base = re.sub(r"\[.*\]$", "", fields[0])      # arrays: T[], T[3], T[<=3]
        base = re.sub(r"<=\d+$", "", base)            # bounded strings
        if base in PRIMITIVES:
            continue
        if base == "Header":
            base = "std_msgs/Header"
        dep_pkg, dep_name = split_type(base) if "/" in base else (pkg, base)
        out.append(f"{dep_pkg}/{dep_name}")
    return out


@lru_cache(maxsize=None)
def message_definition(type_name):
    """Full ``ros2msg`` schema text of ``type_name`` (with every dependency)."""
    pkg, name = split_type(type_name)
    top = msg_text(type_name)
    parts, seen = [top.rstrip("\n")], set()

    def visit(p, text):
        for dep in _dependencies(p, text):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = msg_text(dep)
            parts.append(f"{SEPARATOR}\nMSG: {dep}\n{dep_text.rstrip(chr(10))}")
            visit(dep.split("/")[0], dep_text)

    visit(pkg, top)
    return "\n".join(parts) + "\n"


@lru_cache(maxsize=None)
def type_hash(type_name):
    """The RIHS01 type description hash of ``type_name`` ('' if it cannot be determined)."""
    pkg, name = split_type(type_name)
    f = _share_file(pkg, name, ".json")
    if f is not None:
        try:
            for entry in json.loads(f.read_text()).get("type_hashes", []):
                if entry.get("type_name") == f"{pkg}/msg/{name}":
                    return entry["hash_string"]
        except (ValueError, KeyError, TypeError):
            pass
    try:   # not built/installed: compute it from the definition text
        from rosbags.typesys import get_types_from_msg, get_typestore, Stores   # rosbags: optional (log message types)

        store = get_typestore(Stores.EMPTY)
        types = {}
        for i, chunk in enumerate(message_definition(type_name).split(SEPARATOR + "\n")):
            if i == 0:
                types.update(get_types_from_msg(chunk, full_name(type_name)))
            else:
                head, body = chunk.split("\n", 1)
                types.update(get_types_from_msg(body, full_name(head[len("MSG: "):])))
        store.register(types)
        return store.hash_rihs01(full_name(type_name))
    except Exception:  # noqa: BLE001 - the hash is optional metadata
        return ""


def qos_profile(reliability="reliable", depth=10, durability="volatile", history="keep_last"):
    """A QoS profile as a dict in rosbag2's (metadata version 9) vocabulary."""
    return {"history": history, "depth": int(depth), "reliability": reliability, "durability": durability,
            "deadline": dict(_INFINITE), "lifespan": dict(_INFINITE), "liveliness": "automatic",
            "liveliness_lease_duration": dict(_INFINITE), "avoid_ros_namespace_conventions": False}


def qos_yaml(profiles):
    """``offered_qos_profiles`` channel metadata: the YAML list rosbag2 writes."""
    lines = []
    for p in profiles:
        first = True
        for key in ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
                    "liveliness_lease_duration", "avoid_ros_namespace_conventions"):
            v = p[key]
            lead = "- " if first else "  "
            first = False
            if isinstance(v, dict):
                lines += [f"{lead}{key}:", f"    sec: {v['sec']}", f"    nsec: {v['nsec']}"]
            else:
                lines.append(f"{lead}{key}: {str(v).lower() if isinstance(v, bool) else v}")
    return "\n".join(lines)
