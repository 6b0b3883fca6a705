"""How a robot answers /touch/probe_target: one Contact per target, the same target_id.

Shared by the sim node and the touch executor (docs/ARCHITECTURE.md, "Delivery of targets"):
a target_id received again (a localizer re-sends a pending target to a robot it thinks
restarted) is answered with the stored Contact, never touched twice; ids that go down mean a
new localizer run.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time

from touch_localizer.executor.result import FAULT, TouchResult
from touch_localizer.ros.convert import fill_point
from touch_msgs.msg import Contact, ProbeTarget


def stamp_of(t: float) -> Time:
    # whole nanoseconds first: splitting seconds off first turned t = 2.9999999999 into 2.0 s
    # (the rounded fraction wrapped to 0), a stamp one second in the past
    ns = round(t * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds_of(stamp) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


class AnsweredTargets:
    """The last target and its Contact."""

    def __init__(self):
        self.last_id: int | None = None
        self.last_contact: Contact | None = None

    def repeat_of(self, msg: ProbeTarget) -> Contact | None:
        """The stored answer if ``msg`` is the last target again, else None."""
        if msg.target_id == self.last_id and self.last_contact is not None:
            return self.last_contact
        return None

    def begin(self, msg: ProbeTarget) -> bool:
        """Start serving ``msg``; True if its id went down (a new localizer run)."""
        restarted = self.last_id is not None and msg.target_id < self.last_id
        self.last_id = msg.target_id
        self.last_contact = None
        return restarted

    def answered(self, contact: Contact) -> None:
        self.last_contact = contact


def contact_for(
    msg: ProbeTarget, res: TouchResult, frame: str, stamp: float | None = None
) -> Contact:
    """The Contact answering ``msg``, stamped ``stamp`` (s; default the result's)."""
    c = Contact()
    c.header.stamp = stamp_of(res.stamp if stamp is None else stamp)
    c.header.frame_id = frame
    c.target_id = msg.target_id
    c.status = int(res.status)
    c.reason = res.reason if res.status == FAULT else ""
    if np.all(np.isfinite(res.point)):
        fill_point(c.point, res.point)
    c.force = float(res.force) if math.isfinite(res.force) else 0.0
    c.travel = float(res.travel) if math.isfinite(res.travel) else 0.0
    c.samples = [fill_point(type(c.point)(), p) for p in res.samples]
    c.dropped = bool(res.dropped)
    return c


class ContactReplies:
    """A robot node's side of /touch/contact: one Contact per target (``answer``), and the
    stored one again for a target received again (``resent``)."""

    def __init__(self, node, frame: str):
        self.node, self.frame = node, frame
        self.publisher = node.create_publisher(Contact, "/touch/contact", 10)
        self.answered = AnsweredTargets()
        # a retract's FAULT after its touch was answered at the trigger: the next answer
        self._stuck: TouchResult | None = None

    def resent(self, msg: ProbeTarget) -> bool:
        """True when ``msg`` is the last target again: its stored Contact was re-sent (a
        localizer re-sends a pending target to a robot it thinks restarted; it is not
        touched twice)."""
        again = self.answered.repeat_of(msg)
        if again is None:
            return False
        self.node.get_logger().info(f"target {msg.target_id} again: re-sending its contact")
        self.publisher.publish(again)
        return True

    def begin(self, msg: ProbeTarget) -> bool:
        """Start serving ``msg``; True if its id went down (a new localizer run, which
        forgets a failed retract of the last one)."""
        restarted = self.answered.begin(msg)
        if restarted:
            self._stuck = None
        return restarted

    def stuck(self) -> TouchResult | None:
        """The FAULT of a retract that failed after its touch was answered at the trigger
        (``retract_failed``), once: it answers the next target, so no fault goes unseen
        although the localizer had its Contact before the arm backed out."""
        res, self._stuck = self._stuck, None
        return res

    def retract_failed(self, msg: ProbeTarget, res: TouchResult) -> None:
        """``res``, a FAULT after ``msg`` was answered at its trigger, for ``stuck``."""
        res.reason = f"after target {msg.target_id}: {res.reason}"
        self._stuck = res

    def answer(self, msg: ProbeTarget, res: TouchResult, stamp: float | None = None) -> None:
        """Publish the Contact of ``res``; ``stamp`` (s): its header stamp, when the node's
        clock is not the result's (the touch executor: the robot's feedback stamps)."""
        c = contact_for(msg, res, self.frame, stamp)
        self.publisher.publish(c)
        self.answered.answered(c)
