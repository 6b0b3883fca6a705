"""The sim's transforms and robot model for viewers (Foxglove's 3D panel, rviz).

Publishes
  /tf                 tf2_msgs/TFMessage  fr3_link0 -> fr3_link1 .. fr3_link7 -> fr3_probe ->
                      fr3_probe_tip, from MuJoCo's kinematics of the current step, stamped in
                      sim time (touch_sim_fr3.robot_description)
  /tf_static          tf2_msgs/TFMessage, transient-local: world -> fr3_link0 (the robot base is
                      the sim's world) and, EVALUATION ONLY, fr3_link0 -> touch_map_true (the
                      object's true map frame; the localizer publishes its estimate as
                      touch_map_estimate). All static transforms go in ONE message: a
                      transient-local publisher of depth 1 keeps only its last message.
  /robot_description  std_msgs/String, transient-local: the URDF text

A viewer draws a message only where a transform path from its frame exists at its header
stamp, so everything here is stamped on the sim's clock, like every other sim topic.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import TransformStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from touch_sim_fr3.robot_description import LinkPoses, urdf_text

WORLD_FRAME = "world"
TRUE_MAP_FRAME = "touch_map_true"


def _transform(stamp, parent: str, child: str, t, q_xyzw) -> TransformStamped:
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    tr, rot = msg.transform.translation, msg.transform.rotation
    tr.x, tr.y, tr.z = (float(v) for v in t)
    rot.x, rot.y, rot.z, rot.w = (float(v) for v in q_xyzw)
    return msg


class SimTfPublisher:
    """/tf, /tf_static and /robot_description of one sim node (see the module docstring)."""

    def __init__(self, node, sim, base_frame: str):
        latched = QoSProfile(
            depth=1,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
            reliability=ReliabilityPolicy.RELIABLE,
        )
        self._sim = sim
        self._base = base_frame
        self._poses = LinkPoses(sim.robot.model)
        self._pub_tf = node.create_publisher(TFMessage, "/tf", 100)
        self._pub_static = node.create_publisher(TFMessage, "/tf_static", latched)
        self._pub_description = node.create_publisher(String, "/robot_description", latched)
        self._pub_description.publish(String(data=urdf_text(sim.probe)))

    def publish_static(self, stamp) -> None:
        t, q = self._sim.object_pose()
        self._pub_static.publish(
            TFMessage(
                transforms=[
                    _transform(stamp, WORLD_FRAME, self._base, np.zeros(3), (0.0, 0.0, 0.0, 1.0)),
                    _transform(stamp, self._base, TRUE_MAP_FRAME, t, q),
                ]
            )
        )

    def publish(self, stamp) -> None:
        """The links' transforms now (call with the stamp of the state just published)."""
        self._pub_tf.publish(
            TFMessage(
                transforms=[
                    _transform(stamp, lt.parent, lt.child, lt.translation, lt.rotation_xyzw)
                    for lt in self._poses.transforms(self._sim.robot.data)
                ]
            )
        )
