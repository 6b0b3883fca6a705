"""/touch/force_trace (touch_msgs/ForceTrace): each request's descent at the control rate.

The sim's core samples it (touch_sim_fr3.force_trace); this turns it into the message, stamped
in sim time at the Contact's stamp like every other sim topic, published just before the
request's Contact.
"""

from __future__ import annotations

import numpy as np
from rclpy.time import Time

from touch_msgs.msg import ForceTrace


class ForceTracePublisher:
    def __init__(self, node, frame_id: str):
        self._pub = node.create_publisher(ForceTrace, "/touch/force_trace", 10)
        self._frame = frame_id

    def publish(self, robot, target, result) -> None:
        """The trace of the request just served (nothing when it never descended)."""
        trace = robot.force_trace.take()
        if trace is None:
            return
        msg = ForceTrace(target_id=target.target_id, status=int(result.status))
        # stamped like the Contact (a header stamp near the time it is published: viewers and
        # the recorder put it where it happened), samples timed relative to it
        msg.header.frame_id = self._frame
        msg.header.stamp = Time(nanoseconds=round(result.stamp * 1e9)).to_msg()
        msg.force_threshold = float(target.force_threshold)
        msg.time = (trace.time - (result.stamp - trace.t0)).astype(np.float32)
        msg.force = trace.force.astype(np.float32)
        msg.travel = trace.travel.astype(np.float32)
        self._pub.publish(msg)
