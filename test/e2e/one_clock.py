"""Checks of a recording made on sim time (scripts/demo.sh, touch-record --use-sim-time): one
clock for every publisher, summaries in seconds from the start, a force trace per descent."""

from __future__ import annotations

from pathlib import Path

from touch_localizer.replay.recording import read_recording
from touch_localizer.replay.summary import touch_rows
from touch_localizer.ros.header_stamps import stamp_reader

# s: how far a header stamp may lie from its log time (the recorder's sim time on receipt).
# A publisher on another clock is off by far more (wall time: 1.7e9 s; a steady clock: the
# machine's uptime). Within it: delivery, not clocks. A reliable sample lost in transport is
# resent at the writer's next heartbeat (Fast DDS: every 3 s), and a loaded machine can miss
# several; a node starved of CPU takes /clock late, so a busy publisher stamps behind and a
# busy recorder logs behind or ahead (6.45 s seen in a demo's /touch/search_state).
MAX_STAMP_LAG_S = 20.0
CONTACT, NO_CONTACT = 0, 1  # touch_msgs/Contact status


def assert_one_clock(topic: str, stamp_ns: int, log_time_ns: int) -> None:
    """Assert a message's header stamp is on its recorder's clock (MAX_STAMP_LAG_S)."""
    assert abs(log_time_ns - stamp_ns) * 1e-9 <= MAX_STAMP_LAG_S, (
        f"{topic}: stamp {stamp_ns * 1e-9:.3f} s, logged at {log_time_ns * 1e-9:.3f} s"
    )


def check_one_clock(mcap: Path) -> dict[str, int]:
    """Assert the recording's clocks agree; returns the stamped messages counted per topic."""
    rec = read_recording(mcap)
    assert rec.complete, rec.cut_reason
    counted: dict[str, int] = {}
    for m in rec.messages:
        stamp = stamp_reader(m.msgtype)(m.data)
        if stamp is None:
            continue
        assert_one_clock(m.topic, stamp, m.log_time)
        counted[m.topic] = counted.get(m.topic, 0) + 1
    # summaries count seconds from the first message, not from 1970
    rows = touch_rows(rec)
    assert rows, "no answered touch in the recording"
    last = max(max(r.t_target, r.t_contact) for r in rows)
    assert 0.0 <= min(r.t_target for r in rows) and last < 3600.0, last
    # every descent's force trace, paired with its Contact by target_id
    contacts = {}
    for m in rec.on("/touch/contact"):
        c = rec.decode(m)
        contacts.setdefault(int(c.target_id), c)
    traces = {int(t.target_id): t for t in map(rec.decode, rec.on("/touch/force_trace"))}
    descended = {tid for tid, c in contacts.items() if int(c.status) in (CONTACT, NO_CONTACT)}
    assert descended and descended <= set(traces), (sorted(descended), sorted(traces))
    assert set(traces) <= set(contacts), "a force trace without its Contact"
    for tid in descended:
        tr, c = traces[tid], contacts[tid]
        assert int(tr.status) == int(c.status) and len(tr.force) > 0, tid
        stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in (tr, c)]
        assert stamps[0] == stamps[1], (tid, stamps)
    return counted
