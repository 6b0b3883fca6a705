"""The ``rosbag2`` metadata record of an MCAP recording, as rosbag2 Jazzy's MCAP plugin writes it.

rosbag2's MCAP storage (``rosbag2_storage_mcap``, ``MCAPStorage::update_metadata``) stores the
bag's metadata as an MCAP Metadata record named ``rosbag2`` with one key,
``serialized_metadata``: the YAML of ``rosbag2_storage::BagMetadata`` without the
``rosbag2_bagfile_information`` wrapper that a bag directory's ``metadata.yaml`` has. Without
it, ``ros2 bag info`` and ``ros2 bag play`` warn and assume bag version 8.

Version 9 (Jazzy, ``rosbag2_storage/bag_metadata.hpp``) writes each topic's
``offered_qos_profiles`` as a YAML list of maps with the policies as strings
(``rosbag2_storage/qos.cpp``), the same form as the recorder's channel metadata, and a
``type_description_hash`` per topic (RIHS01, from the interface package's ``msg/<Type>.json``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import yaml

#: BagMetadata version of rosbag2 Jazzy.
ROSBAG2_VERSION = 9
ROS_DISTRO = "jazzy"


@dataclass
class TopicStats:
    """One recorded topic: what rosbag2 keeps of it."""

    name: str
    type: str  # 'pkg/msg/Type'
    offered_qos_yaml: str  # the channel's `offered_qos_profiles` (YAML list)
    type_hash: str  # RIHS01_..., "" when unknown
    message_count: int


def type_description_hash(share_dir: Path, type_name: str) -> str:
    """The RIHS01 hash of ``pkg/msg/Type`` from ``<share_dir>/msg/<Type>.json`` ("" if absent).

    rosidl writes that file next to the .msg for every interface it generates; rosbag2 stores
    the same string as the channel's ``topic_type_hash``."""
    name = type_name.split("/")[-1]
    path = Path(share_dir) / "msg" / f"{name}.json"
    try:
        hashes = json.loads(path.read_text())["type_hashes"]
    except (OSError, ValueError, KeyError):
        return ""
    for entry in hashes:
        if entry.get("type_name") == type_name:
            return str(entry.get("hash_string", ""))
    return ""


def serialized_metadata(
    file_name: str, topics: list[TopicStats], start_ns: int, end_ns: int
) -> str:
    """The ``serialized_metadata`` YAML for a one-file MCAP bag.

    ``start_ns`` and ``end_ns`` are the first and last log times (0, 0 for an empty file)."""
    duration = max(0, int(end_ns) - int(start_ns))
    count = sum(t.message_count for t in topics)
    meta = {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": yaml.safe_load(t.offered_qos_yaml) or [],
                    "type_description_hash": t.type_hash,
                },
                "message_count": int(t.message_count),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": {},
        "ros_distro": ROS_DISTRO,
    }
    return yaml.safe_dump(meta, sort_keys=False)


def as_metadata_yaml(serialized: str) -> str:
    """A bag directory's ``metadata.yaml`` for the same bag (the wrapped form)."""
    return yaml.safe_dump(
        {"rosbag2_bagfile_information": yaml.safe_load(serialized)}, sort_keys=False
    )
