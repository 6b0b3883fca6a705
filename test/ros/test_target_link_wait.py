"""TargetLink.wait_for_answer counts touch_timeout on the robot's clock (the sim's /clock
under use_sim_time), from the clock's first reading, and ends when that clock stands still
for touch_timeout of wall time."""

import itertools

import pytest
import rclpy
from rclpy.qos import QoSProfile

from touch_localizer.ros.target_link import TargetLink
from touch_msgs.msg import Contact, ProbeTarget


@pytest.fixture
def link(rclpy_context):
    """A TargetLink with a pending target."""
    node = rclpy.create_node("target_link_wait", context=rclpy_context)
    link = TargetLink(node, QoSProfile(depth=10), None)
    link.send(ProbeTarget())
    yield link
    node.destroy_node()


def _never_stop():
    pass


@pytest.mark.parametrize(
    "readings, timeout, upto",
    [
        # 1 ms of robot time per reading: a slow clock is waited for in robot seconds
        ((0.001 * k for k in itertools.count()), 0.01, 0.0125),
        # 0 until the first /clock, then a sim already 1000 s in: not a 1000 s wait
        (itertools.chain([0.0], (1000.0 + 0.1 * k for k in itertools.count())), 0.5, 0.65),
    ],
    ids=["slow_clock", "from_the_first_reading"],
)
def test_the_wait_counts_robot_seconds(link, readings, timeout, upto):
    waited = link.wait_for_answer(timeout, _never_stop, readings.__next__)
    assert waited.contact is None and timeout <= waited.robot_s < upto


def test_a_clock_that_stands_still_for_the_timeout_ends_the_wait(link):
    # it moved once (5 -> 5.125 s), then stopped: the stand-still counts from that move
    readings = itertools.chain([5.0, 5.125], itertools.repeat(5.125))
    waited = link.wait_for_answer(0.3, _never_stop, readings.__next__)
    assert waited.contact is None and waited.robot_s == 0.125
    assert waited.stalled_s >= 0.3 and waited.wall_s >= waited.stalled_s


def test_the_answer_ends_the_wait(link):
    target_id = link._pending_id
    link._on_contact(Contact(target_id=target_id))
    waited = link.wait_for_answer(1.0, _never_stop, lambda: 5.0)
    assert waited.contact is not None and waited.contact.target_id == target_id
