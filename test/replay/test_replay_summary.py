"""touch-replay's per-touch pairing on recordings whose topics were logged out of order.

The recorder logs each topic from its own subscription, so a contact can be logged before the
target it answers and a search state before its contact. The pairing must not care: contacts
go with targets by target id, states with touches by goal id and touch count.
"""

from __future__ import annotations

import pytest
from rclpy.serialization import serialize_message

from touch_localizer.replay.recording import read_recording
from touch_localizer.replay.summary import goal_summaries, touch_rows
from touch_localizer.ros.msgdefs import TOPIC_TYPES
from touch_localizer.ros.recorder import McapSink
from touch_msgs.msg import Contact, ProbeTarget, SearchState

QOS = "- {}\n"
REGIONS = {1: "housing", 2: "socket", 3: "hole"}


def _stamp(header, ms: int) -> None:
    header.stamp.sec, header.stamp.nanosec = ms // 1000, (ms % 1000) * 1_000_000
    header.frame_id = "fr3_link0"


def target(tid: int, ms: int, x: float) -> ProbeTarget:
    t = ProbeTarget(target_id=tid)
    _stamp(t.header, ms)
    t.start.x, t.start.z = x, 0.2
    t.approach.z = -1.0
    return t


def contact(tid: int, x: float) -> Contact:
    c = Contact(target_id=tid, status=Contact.CONTACT, force=5.0)
    c.point.x, c.point.z = x, 0.1
    return c


def state(goal: str, k: int, ms: int, region: str) -> SearchState:
    s = SearchState(goal_id=goal, method="alg1", touches=k, last_region=region)
    _stamp(s.header, ms)
    s.estimate.x = 0.5
    s.candidate_area = 1e-6 * (10 - k)
    return s


def localizer_timeline(goal: str, first_id: int, touches: int, t0_ms: int):
    """What the localizer publishes for one goal, by its own clock: target k+1 leaves before
    touch k's state (the next target is issued first, then the feedback)."""
    targets, contacts, states = [], [], []
    ms = t0_ms
    targets.append(target(first_id, ms, x=first_id * 1e-3))
    for k in range(1, touches + 1):
        tid = first_id + k - 1
        contacts.append(contact(tid, x=tid * 1e-3))
        if k < touches:
            ms += 10
            targets.append(target(tid + 1, ms, x=(tid + 1) * 1e-3))
        ms += 10
        states.append(state(goal, k, ms, REGIONS[3] if k == touches else REGIONS[1 + k % 2]))
    return targets, contacts, states


def write(path, entries) -> None:
    sink = McapSink(path)
    for topic in ("/touch/probe_target", "/touch/contact", "/touch/search_state"):
        sink.add_channel(topic, TOPIC_TYPES[topic], QOS)
    for topic, msg in entries:
        sink.write(topic, serialize_message(msg))
    sink.finish()


@pytest.fixture
def scrambled(tmp_path):
    """Two goals (a restart between them: new target ids), each topic in its own order but
    the topics interleaved as badly as a loaded recorder can: every contact before its target,
    every state before its contact."""
    a = localizer_timeline("goal-a", first_id=900, touches=4, t0_ms=1_000)
    b = localizer_timeline("goal-b", first_id=17, touches=3, t0_ms=5_000)
    entries = []
    for targets, contacts, states in (a, b):
        entries += [("/touch/search_state", s) for s in states]
        entries += [("/touch/contact", c) for c in contacts]
        entries += [("/touch/probe_target", t) for t in targets]
    path = tmp_path / "scrambled.mcap"
    write(path, entries)
    return read_recording(path)


def test_contacts_logged_before_their_targets_are_paired_by_id(scrambled):
    rows = touch_rows(scrambled)
    assert [r.target_id for r in rows] == [900, 901, 902, 903, 17, 18, 19]
    for r in rows:  # the contact of target i was made at x = i mm
        assert r.contact[0] == pytest.approx(r.target_id * 1e-3)
        assert r.start[0] == pytest.approx(r.target_id * 1e-3)


def test_states_go_with_their_goal_and_touch_count(scrambled):
    rows = touch_rows(scrambled)
    assert [(r.goal_id, r.touch) for r in rows] == [
        ("goal-a", 1),
        ("goal-a", 2),
        ("goal-a", 3),
        ("goal-a", 4),
        ("goal-b", 1),
        ("goal-b", 2),
        ("goal-b", 3),
    ]
    goals = goal_summaries(scrambled, rows, goal_regions={"hole"})
    assert [(g.goal_id, g.touches, g.final_region, g.found) for g in goals] == [
        ("goal-a", 4, "hole", True),
        ("goal-b", 3, "hole", True),
    ]


def test_a_one_touch_goal_whose_next_target_went_unanswered(tmp_path):
    """The goal ended while waiting for touch 2: touch 1's state follows target 2."""
    entries = [
        ("/touch/contact", contact(5, x=5e-3)),
        ("/touch/search_state", state("g", 1, 1_020, "housing")),
        ("/touch/probe_target", target(5, 1_000, x=5e-3)),
        ("/touch/probe_target", target(6, 1_010, x=6e-3)),
    ]
    path = tmp_path / "one.mcap"
    write(path, entries)
    rows = touch_rows(read_recording(path))
    assert [(r.target_id, r.goal_id, r.touch, r.region) for r in rows] == [(5, "g", 1, "housing")]
