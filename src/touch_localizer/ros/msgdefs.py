"""ROS 2 message definitions as MCAP `ros2msg` schemas, and the topic table of a run.

A `ros2msg` schema is the full text of the top-level .msg file followed by every nested
message type it uses, each exactly once, as

    ================================================================================
    MSG: geometry_msgs/Point
    <text of Point.msg>

(the name without `/msg/`: Foxglove rejects that form). This is what rosbag2's MCAP
storage writes, so Foxglove, rosbag2 and `rosbags` all decode the recordings.
"""

from __future__ import annotations

import importlib
import re
from functools import cache
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from touch_localizer.replay.bag_metadata import type_description_hash

# The topics of ARCHITECTURE.md ("ROS topics") and their types; the recorder records these.
TOPIC_TYPES: dict[str, str] = {
    "/touch/probe_target": "touch_msgs/msg/ProbeTarget",
    "/touch/contact": "touch_msgs/msg/Contact",
    "/touch/force_trace": "touch_msgs/msg/ForceTrace",
    "/touch/search_state": "touch_msgs/msg/SearchState",
    "/touch/belief": "nav_msgs/msg/OccupancyGrid",
    "/touch/markers": "visualization_msgs/msg/MarkerArray",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/probe/wrench": "geometry_msgs/msg/WrenchStamped",
    "/probe/tip_pose": "geometry_msgs/msg/PoseStamped",
    "/ground_truth/object_pose": "geometry_msgs/msg/PoseStamped",
    "/ground_truth/hole": "geometry_msgs/msg/PointStamped",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/robot_description": "std_msgs/msg/String",
}

_SEPARATOR = "=" * 80
_NESTED = re.compile(r"([A-Za-z0-9_]+)/([A-Za-z0-9_]+)")


def normalize_type(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    parts = type_name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[1] == "msg":
        return type_name.strip()
    raise ValueError(f"not a ROS message type name: {type_name!r} (expected pkg/msg/Type)")


def get_message(type_name: str):
    """The Python class of a message type ('pkg/msg/Type'); rosidl_runtime_py is not on PyPI."""
    pkg, _, name = normalize_type(type_name).split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"message type {type_name} is not installed ({e})") from None


def short_type(type_name: str) -> str:
    """'pkg/msg/Type' -> 'pkg/Type' (the form used after `MSG:` in a ros2msg schema)."""
    pkg, _, name = normalize_type(type_name).split("/")
    return f"{pkg}/{name}"


@cache
def msg_file_text(type_name: str) -> str:
    """The text of the installed .msg file of a message type (share/<pkg>/msg/<Type>.msg)."""
    pkg, _, name = normalize_type(type_name).split("/")
    path = Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"
    if not path.is_file():
        raise FileNotFoundError(f"no message definition {path} for {type_name}")
    return path.read_text()


@cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash of an installed message type ("" when unknown)."""
    full = normalize_type(type_name)
    try:
        share = Path(get_package_share_directory(full.split("/")[0]))
    except PackageNotFoundError:
        return ""
    return type_description_hash(share, full)


def nested_types(type_name: str) -> list[str]:
    """Message types used by the fields of `type_name` (direct only), in field order."""
    cls = get_message(normalize_type(type_name))
    found: list[str] = []
    for field_type in cls.get_fields_and_field_types().values():
        for pkg, name in _NESTED.findall(field_type):
            full = f"{pkg}/msg/{name}"
            if full not in found:
                found.append(full)
    return found


@cache
def ros2msg_schema(type_name: str) -> str:
    """The `ros2msg` schema text of a type: its .msg text, then each dependency once.

    Dependencies come depth first."""
    top = normalize_type(type_name)
    order: list[str] = []

    def visit(t: str) -> None:
        for dep in nested_types(t):
            if dep not in order and dep != top:
                order.append(dep)
                visit(dep)

    visit(top)
    parts = [msg_file_text(top).rstrip("\n")]
    for dep in order:
        parts.append(f"{_SEPARATOR}\nMSG: {short_type(dep)}\n{msg_file_text(dep).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
