"""TargetLink.wait_for_answer counts touch_timeout on the robot's clock (the sim's /clock
under use_sim_time), from the clock's first reading, and ends when that clock stands still
for touch_timeout of wall time."""

import itertools

import rclpy
from rclpy.qos import QoSProfile

from touch_localizer.ros.target_link import TargetLink
from touch_msgs.msg import Contact, ProbeTarget


def _link(rclpy_context):
    node = rclpy.create_node("target_link_wait", context=rclpy_context)
    return node, TargetLink(node, QoSProfile(depth=10), None)


def _never_stop():
    pass


def test_a_slow_robot_clock_is_waited_for_in_robot_seconds(rclpy_context):
    node, link = _link(rclpy_context)
    try:
        link.send(ProbeTarget())
        ticks = (0.001 * k for k in itertools.count())  # 1 ms of robot time per reading
        waited = link.wait_for_answer(0.01, _never_stop, ticks.__next__)
        assert waited.contact is None and 0.01 <= waited.robot_s < 0.0125
    finally:
        node.destroy_node()


def test_the_clock_counts_from_its_first_reading_not_from_zero(rclpy_context):
    node, link = _link(rclpy_context)
    try:
        link.send(ProbeTarget())
        # 0 until the first /clock, then a sim already 1000 s in: not a 1000 s wait
        readings = itertools.chain([0.0], (1000.0 + 0.1 * k for k in itertools.count()))
        waited = link.wait_for_answer(0.5, _never_stop, readings.__next__)
        assert waited.contact is None and 0.5 <= waited.robot_s < 0.65
    finally:
        node.destroy_node()


def test_a_clock_that_stands_still_for_the_timeout_ends_the_wait(rclpy_context):
    node, link = _link(rclpy_context)
    try:
        link.send(ProbeTarget())
        # it moved once (5 -> 5.125 s), then stopped: the stand-still counts from that move
        readings = itertools.chain([5.0, 5.125], itertools.repeat(5.125))
        waited = link.wait_for_answer(0.3, _never_stop, readings.__next__)
        assert waited.contact is None and waited.robot_s == 0.125
        assert waited.stalled_s >= 0.3 and waited.wall_s >= waited.stalled_s
    finally:
        node.destroy_node()


def test_the_answer_ends_the_wait(rclpy_context):
    node, link = _link(rclpy_context)
    try:
        target = link.send(ProbeTarget())
        link._on_contact(Contact(target_id=target.target_id))
        waited = link.wait_for_answer(1.0, _never_stop, lambda: 5.0)
        assert waited.contact is not None and waited.contact.target_id == target.target_id
    finally:
        node.destroy_node()
