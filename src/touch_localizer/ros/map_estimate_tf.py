"""The localizer's estimated map frame on /tf: robot base -> touch_map_estimate, after every touch.

A viewer then draws the estimated map frame beside the sim's true one (touch_map_true on
/tf_static) and the gap between the two is the localization error.

The methods estimate the hole relative to the first touch (docs/ARCHITECTURE.md, "Method
interface"); the map frame follows from it: the hole opening (goal centroid, map frame) sits at
the estimated hole, the map's orientation is the one the goal gave, turned by the estimated
yaw about the map normal (as the sim places a yawed object: R_map @ Rz(yaw)), and the map
datum lies the map's highest face below the estimate (the localizer puts its estimate at
the top face's height along the normal).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from touch_localizer.core.frames import check_rotation, quaternion_from_rotation

ESTIMATE_FRAME = "touch_map_estimate"


def estimated_map_pose(hole_robot, R, yaw: float, goal_xy, top_height: float):
    """(t (3,), q xyzw (4,)) of the map frame in the robot frame from a hole estimate.

    hole_robot: (3,) m, the estimated hole opening at the top face's height, robot frame;
    R: (3, 3) the map orientation given with the goal; yaw: rad about the map normal;
    goal_xy: (2,) m the goal centroid in the map frame; top_height: m the highest face's
    height in the map datum."""
    c, s = np.cos(yaw), np.sin(yaw)
    R_est = check_rotation(R) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    hole = np.asarray(hole_robot, dtype=float).reshape(3)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    t = hole - R_est[:, :2] @ goal - float(top_height) * R_est[:, 2]
    return t, quaternion_from_rotation(R_est)


class MapEstimatePublisher:
    """Publishes ``frame_id -> touch_map_estimate`` on /tf for a node (one call per touch)."""

    def __init__(self, node):
        self._pub = node.create_publisher(TFMessage, "/tf", 10)

    def publish(self, header, R, yaw: float, region_map, hole_robot) -> None:
        t, q = estimated_map_pose(
            hole_robot,
            R,
            yaw,
            region_map.goal_centroid(),
            float(np.max(region_map.region_heights)),
        )
        msg = TransformStamped()
        msg.header = header
        msg.child_frame_id = ESTIMATE_FRAME
        tr, rot = msg.transform.translation, msg.transform.rotation
        tr.x, tr.y, tr.z = (float(v) for v in t)
        rot.x, rot.y, rot.z, rot.w = (float(v) for v in q)
        self._pub.publish(TFMessage(transforms=[msg]))
