"""ContactReplies: a retract that fails after its touch was answered at the trigger is the
next target's answer, once; a new localizer run (ids going down) forgets it."""

import rclpy

from touch_localizer.executor.result import FAULT, TouchResult
from touch_localizer.ros.probe_reply import ContactReplies
from touch_msgs.msg import ProbeTarget


def _target(tid: int) -> ProbeTarget:
    t = ProbeTarget()
    t.target_id = tid
    return t


def test_a_failed_retract_answers_the_next_target_once(rclpy_context):
    node = rclpy.create_node("replies_stuck", context=rclpy_context)
    try:
        replies = ContactReplies(node, "fr3_link0")
        replies.begin(_target(5))
        assert replies.stuck() is None
        replies.retract_failed(_target(5), TouchResult(FAULT, "collision while backing out"))
        replies.begin(_target(6))
        stuck = replies.stuck()
        assert stuck.status == FAULT
        assert stuck.reason == "after target 5: collision while backing out"
        assert replies.stuck() is None  # told once
    finally:
        node.destroy_node()


def test_a_new_localizer_run_forgets_a_failed_retract(rclpy_context):
    node = rclpy.create_node("replies_restart", context=rclpy_context)
    try:
        replies = ContactReplies(node, "fr3_link0")
        replies.begin(_target(900))
        replies.retract_failed(_target(900), TouchResult(FAULT, "stuck probe"))
        assert replies.begin(_target(3))  # ids went down: a new run
        assert replies.stuck() is None
    finally:
        node.destroy_node()
