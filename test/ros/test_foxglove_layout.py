"""The shipped Foxglove layout parses and reads only what a demo recording holds: every topic
is in the recorder's table, every message field exists in that topic's type, and every frame
it names is one the sim or the localizer publishes."""

import json

import pytest

from touch_localizer.replay.foxglove_layout import (
    layout_frames,
    layout_path,
    layout_topics,
    load_layout,
)
from touch_localizer.ros.map_estimate_tf import ESTIMATE_FRAME
from touch_localizer.ros.msgdefs import TOPIC_TYPES, get_message
from touch_sim_fr3.robot_description import ARM_LINKS, PROBE_FRAME, TIP_FRAME
from touch_sim_fr3.ros.tf_publisher import TRUE_MAP_FRAME, WORLD_FRAME


def _field_exists(type_name: str, fields: str) -> bool:
    """Does the dotted field path exist in the message type (arrays count as fields)?"""
    cls = get_message(type_name)
    for name in filter(None, fields.split(".")):
        types = cls.get_fields_and_field_types()
        if name not in types:
            return False
        t = types[name].removeprefix("sequence<").split(",")[0].rstrip(">")
        cls = get_message(t) if "/" in t else None
        if cls is None:
            return name == fields.split(".")[-1]  # a primitive ends the path
    return True


def test_layout_parses_and_has_the_promised_panels():
    layout = load_layout()
    kinds = sorted(p.split("!")[0] for p in layout["configById"])
    assert kinds.count("3D") == 1 and kinds.count("Plot") >= 2 and "RawMessages" in kinds
    topics = layout_topics(layout)
    assert {"/robot_description", "/touch/markers", "/touch/belief"} <= set(topics)
    assert "wrench.force.z" in topics["/probe/wrench"]
    assert "candidate_area" in topics["/touch/search_state"]
    assert "" in topics["/touch/search_state"]  # the raw-message panel shows the last one
    assert {ESTIMATE_FRAME, TRUE_MAP_FRAME} <= layout_frames(layout)


def test_layout_names_only_recorded_topics_fields_and_published_frames():
    assert not _field_exists("geometry_msgs/msg/WrenchStamped", "wrench.force.w")  # the check bites
    layout = load_layout()
    for topic, paths in layout_topics(layout).items():
        assert topic in TOPIC_TYPES, f"{topic} is not recorded (touch-record's topic table)"
        for fields in paths:
            assert _field_exists(TOPIC_TYPES[topic], fields), (topic, fields)
    published = set(ARM_LINKS) | {PROBE_FRAME, TIP_FRAME, WORLD_FRAME}
    assert layout_frames(layout) <= published | {ESTIMATE_FRAME, TRUE_MAP_FRAME}


def test_a_broken_layout_is_refused_with_its_name(tmp_path):
    bad = tmp_path / "bad.json"
    layout = json.loads(layout_path().read_text())
    layout["layout"] = {"first": "3D!touch", "second": "Plot!missing", "direction": "row"}
    bad.write_text(json.dumps(layout))
    with pytest.raises(ValueError, match="bad.json"):
        load_layout(bad)
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable JSON layout"):
        load_layout(bad)
