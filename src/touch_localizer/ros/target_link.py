"""The localizer's link to the robot: ProbeTargets out, Contacts matched back by target id.

Targets are volatile (a restarted robot must never execute an old one). One target is pending
at a time; the Contact with its id answers it, any other id is ignored and counted as
"duplicate" (already answered), "stale" (an earlier target) or "unknown". A new subscriber of
/touch/probe_target while a target is pending (a robot restarted mid-search) is sent the
pending target again with the same id; robots must answer a repeated target_id once.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from typing import NamedTuple

import numpy as np
from rclpy.event_handler import PublisherEventCallbacks

from touch_msgs.msg import Contact, ProbeTarget

TARGET_TOPIC = "/touch/probe_target"
CONTACT_TOPIC = "/touch/contact"


class Wait(NamedTuple):
    """How a wait for an answer ended: the Contact (None: not answered), the seconds waited
    on the robot's clock and on the wall clock, and the wall seconds since that robot clock
    last moved."""

    contact: Contact | None
    robot_s: float
    wall_s: float
    stalled_s: float


class TargetLink:
    """Publishes targets and matches contacts for ``node`` (its callbacks in ``group``)."""

    def __init__(self, node, qos, group):
        self.node = node
        self._lock = threading.Lock()
        self.wake = threading.Event()  # set by a contact, a cancel or a shutdown
        self._pending_id: int | None = None
        self._pending_msg = None
        self._pending_contact = None
        self._pending_subscribers = 0
        self._answered: deque[int] = deque(maxlen=4096)
        self._issued: deque[int] = deque(maxlen=4096)
        # target ids unique across restarts of the node, so a late answer to a target of a
        # previous node instance is recognised as unknown (random base, 31 bits).
        self._next_id = int.from_bytes(np.random.default_rng().bytes(4), "little") % (2**31)
        self._contact_arrival = None
        self.latencies: deque[float] = deque(maxlen=10000)  # s: contact in -> next target out
        self.ignored = {"duplicate": 0, "stale": 0, "unknown": 0}
        self.resent = 0
        self._pub = node.create_publisher(
            ProbeTarget,
            TARGET_TOPIC,
            qos,
            callback_group=group,
            event_callbacks=PublisherEventCallbacks(matched=self._on_subscriber),
        )
        node.create_subscription(
            Contact, CONTACT_TOPIC, self._on_contact, qos, callback_group=group
        )

    def robot_connected(self) -> bool:
        """A Contact publisher exists and the target publisher has a subscriber (a target
        sent before discovery completes would be lost)."""
        return (
            self.node.count_publishers(CONTACT_TOPIC) > 0 and self._pub.get_subscription_count() > 0
        )

    def send(self, msg):
        """Give ``msg`` the next target id, make it the pending target and publish it."""
        with self._lock:
            self._next_id = (self._next_id + 1) % (2**32)
            msg.target_id = self._next_id
            self._pending_id = msg.target_id
            self._pending_msg = msg
            self._pending_contact = None
            self._issued.append(msg.target_id)
            self.wake.clear()
            arrival, self._contact_arrival = self._contact_arrival, None
            self._pending_subscribers = self._pub.get_subscription_count()
        self._pub.publish(msg)
        if arrival is not None:
            self.latencies.append(time.monotonic() - arrival)
        return msg

    def wait_for_answer(self, timeout: float, check, robot_time) -> Wait:
        """The Contact answering the pending target, or the end of the wait without one:
        ``timeout`` s on the robot's clock (``robot_time()``, s: the node's clock, the sim's
        /clock under use_sim_time, so a sim slower than real time is not taken for a dead
        robot), or ``timeout`` s of wall time in which that clock did not advance (a robot
        whose clock stopped; counted from its first reading, as a sim clock reads 0 until
        its first /clock). ``check()`` runs at least every 50 ms (it raises to end the
        wait: a cancel, a shutdown)."""
        wall0 = time.monotonic()
        robot0, last, last_wall = None, None, wall0
        while True:
            with self._lock:
                contact = self._pending_contact
            now, wall = robot_time(), time.monotonic()
            if now != last:
                last, last_wall = now, wall
            robot0 = now if robot0 is None and now > 0 else robot0
            waited = Wait(
                contact, 0.0 if robot0 is None else now - robot0, wall - wall0, wall - last_wall
            )
            if contact is not None:
                return waited
            check()
            if waited.robot_s >= timeout or waited.stalled_s >= timeout:
                return waited
            # woken by a contact or a cancel request; the timeout bounds the check for
            # cancels that race the wait, and the robot clock's reading
            self.wake.wait(0.05)

    def clear(self):
        """No target pending (a goal ended; its last contact has no next target)."""
        with self._lock:
            self._contact_arrival = None
            self._pending_id = None
            self._pending_msg = None
            self._pending_contact = None

    def _on_subscriber(self, info):
        if info.current_count_change <= 0:
            return
        n_now = self._pub.get_subscription_count()
        with self._lock:
            # only a subscriber that matched after the target went out needs it again (the
            # event may be handled after a match that preceded the publication)
            msg = (
                self._pending_msg
                if self._pending_contact is None and n_now > self._pending_subscribers
                else None
            )
            if msg is not None:
                self.resent += 1
                self._pending_subscribers = n_now
        if msg is not None:
            self.node.get_logger().info(
                f"new subscriber on {TARGET_TOPIC}: re-sent pending target {msg.target_id}"
            )
            self._pub.publish(msg)

    def _on_contact(self, msg):
        arrival = time.monotonic()
        with self._lock:
            tid = msg.target_id
            if tid == self._pending_id and self._pending_contact is None:
                self._pending_contact = msg
                self._contact_arrival = arrival
                self._answered.append(tid)
                self.wake.set()
                return
            kind = (
                "duplicate"
                if tid in self._answered
                else "stale"
                if tid in self._issued
                else "unknown"
            )
            self.ignored[kind] += 1
            pending = self._pending_id
        self.node.get_logger().warn(
            f"ignored a Contact with {kind} target id {tid} (waiting for {pending})"
        )
