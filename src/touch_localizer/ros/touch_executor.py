"""touch_executor: the guarded touch over a real robot's ROS 2 Cartesian impedance interface.

Subscribes  /touch/probe_target        touch_msgs/ProbeTarget (reliable, as the localizer)
            <pose_topic>               geometry_msgs/PoseStamped (the controlled frame)
            <wrench_topic>             geometry_msgs/WrenchStamped
Publishes   /touch/contact             touch_msgs/Contact (one per target, same target_id)
            /touch/force_trace         touch_msgs/ForceTrace (each descent, before its Contact)
            <command_topic>            geometry_msgs/PoseStamped (the controller's target)

The node only translates: the touch is ``touch_localizer.executor.guarded_touch`` (ROS-free)
run on a ``StreamedRobot`` (command checks, feedback watchdog, hold). Topics, QoS, frames,
the probe tip offset, the wrench's frame and sign and the limits come from a robot preset
(config/robots/*.yaml; docs/real-robot.md), as the parameters of ``touch_executor_params``.
Requests run one at a time on a worker thread; ``probe_reply.ContactReplies`` answers them,
a touch at its trigger (before the retract: the localizer decides while the arm backs out).
One clock: what the node publishes is stamped with its node clock (sim time under
``use_sim_time``, as every node of a sim run), while the feedback watchdog and the control
cycles stay on the steady clock and the robot's feedback stamps (``StreamedRobot``).
"""

from __future__ import annotations

import queue
import threading

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from touch_localizer.core.frames import quaternion_from_rotation, rotation_from_quaternion
from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness
from touch_localizer.executor.preset import preset_path
from touch_localizer.executor.result import FAULT, TouchFault, TouchResult
from touch_localizer.executor.streamed_robot import StreamedRobot
from touch_localizer.executor.sweep import execute
from touch_localizer.ros.convert import point_array, touch_target
from touch_localizer.ros.entrypoint import run_node
from touch_localizer.ros.force_trace_publisher import ForceTracePublisher
from touch_localizer.ros.probe_reply import ContactReplies, seconds_of
from touch_localizer.ros.touch_executor_params import declare_parameters, topic_qos
from touch_msgs.msg import ProbeTarget

SPIN_SLICE = 0.1  # s


class TouchExecutorNode(Node):
    def __init__(self):
        super().__init__("touch_executor")
        preset, p = declare_parameters(self)
        self.p = p
        self.base_frame = p.base_frame
        self.R_sensor, self.R_tool, self.sign = (
            p.sensor_rotation,
            p.tool_rotation,
            p.wrench_sign_factor,
        )
        limits = p.safety_limits()
        fb, cmd = topic_qos(p)
        self.pub_cmd = self.create_publisher(PoseStamped, p.command_topic, cmd)
        self.replies = ContactReplies(self, self.base_frame)
        self.force_trace = ForceTracePublisher(self, self.base_frame)
        self.robot = StreamedRobot(
            self._send,
            p.control_period,
            p.tip_offset,
            limits,
            p.pose_topic,
            p.wrench_topic,
            sample_period=1.0 / p.feedback_rate,
        )
        k = p.approach_stiffness
        self.touching = GuardedTouch(
            self.robot,
            p.motion_config(),
            ApproachStiffness(k, k),
            p.tip_radius,
            (limits.workspace_min, limits.workspace_max),
            orientation=lambda a: self.R_tool,
        )
        # the trace ends at the trigger (or the end of travel), as the sim's does
        self.touching.on_trigger = self.robot.force_trace.stop
        self._warned: set[str] = set()
        self._last_R = self._last_q = None
        # the wrench first: of a pose and a wrench both waiting, the wrench is taken first
        self.create_subscription(WrenchStamped, p.wrench_topic, self._on_wrench, fb)
        self.create_subscription(PoseStamped, p.pose_topic, self._on_pose, fb)
        self.create_subscription(ProbeTarget, "/touch/probe_target", self._on_target, 10)
        self._requests: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self.worker = threading.Thread(target=self._serve_forever, name="touch_worker", daemon=True)
        self.worker.start()
        self.get_logger().info(
            f"touch_executor ready: command {p.command_topic}, feedback {p.pose_topic} + "
            f"{p.wrench_topic} ({p.feedback_reliability}), frame {self.base_frame}"
            + (f", preset {preset_path(preset)}" if preset else "")
        )

    # ---- feedback -------------------------------------------------------------------------------
    def _frame_ok(self, got: str, want: str, topic: str) -> bool:
        if got == want:
            return True
        why = f"feedback on {topic} is in frame '{got}', the preset expects '{want}'"
        self.robot.feedback_error(why)
        if why not in self._warned:
            self._warned.add(why)
            self.get_logger().error(why)
        return False

    def _on_pose(self, msg: PoseStamped) -> None:
        if not self._frame_ok(msg.header.frame_id, self.base_frame, self.p.pose_topic):
            return
        o = msg.pose.orientation
        try:
            R = rotation_from_quaternion([o.x, o.y, o.z, o.w])
        except ValueError:
            self.robot.feedback_error(f"pose on {self.p.pose_topic}: invalid orientation")
            return
        self.robot.on_pose(point_array(msg.pose.position), R, seconds_of(msg.header.stamp))

    def _on_wrench(self, msg: WrenchStamped) -> None:
        if not self._frame_ok(msg.header.frame_id, self.p.wrench_frame, self.p.wrench_topic):
            return
        f, t = point_array(msg.wrench.force), point_array(msg.wrench.torque)
        if self.p.wrench_in_tool:
            try:
                _, R = self.robot.tool_pose()
            except Exception:  # noqa: BLE001 - no pose yet: the sample cannot be rotated
                return
            R = R @ self.R_sensor
            f, t = R @ f, R @ t
        self.robot.on_wrench(self.sign * np.concatenate([f, t]))

    def _send(self, p, R) -> None:
        msg = PoseStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.base_frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
        if self._last_R is None or not np.array_equal(R, self._last_R):
            # the held tool orientation rarely changes: convert once (1 kHz of commands)
            self._last_R, self._last_q = R.copy(), quaternion_from_rotation(R)
        q = self._last_q
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q)
        self.pub_cmd.publish(msg)

    # ---- requests -------------------------------------------------------------------------------
    def _on_target(self, msg: ProbeTarget) -> None:
        self._requests.put(msg)

    def _serve_forever(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self._requests.get(timeout=0.05)
            except queue.Empty:
                continue
            try:
                self._serve(msg)
            except Exception as exc:  # noqa: BLE001 - the node must keep serving
                self.get_logger().error(f"target {msg.target_id}: internal error: {exc!r}")
                self.robot.hold()
                self._answer(msg, TouchResult(FAULT, f"internal error: {exc!r}"))

    def _answer(self, msg: ProbeTarget, res: TouchResult) -> None:
        """The descent's force trace, then the Contact, both stamped with the node's clock."""
        stamp = self.get_clock().now().nanoseconds * 1e-9
        trace = self.robot.force_trace.take(tare=self.touching.tare)
        self.force_trace.publish(trace, msg, res, stamp)
        self.replies.answer(msg, res, stamp)

    def _serve(self, msg: ProbeTarget) -> None:
        if self.replies.resent(msg):
            return
        self.replies.begin(msg)
        stuck = self.replies.stuck()  # the last touch's retract failed after its answer
        if stuck is not None:
            self._answer(msg, stuck)
            return
        n0, t0 = self.robot.cycles, self.robot.cycle_time
        # a touch is answered at its trigger, before the retract (GuardedTouch.on_contact):
        # the localizer decides while the arm backs out
        early: list[TouchResult] = []

        def answer_at_trigger(r: TouchResult) -> None:
            self._answer(msg, r)
            early.append(r)

        self.touching.on_contact = answer_at_trigger
        try:
            res = self._execute(msg)
        finally:
            self.touching.on_contact = None
        n = self.robot.cycles - n0
        period = (self.robot.cycle_time - t0) / n * 1e3 if n else float("nan")
        if self._stop.is_set():
            return
        if not early:
            self._answer(msg, res)
        elif res.status == FAULT:  # the retract failed: the next target learns it
            self.replies.retract_failed(msg, res)
        level = self.get_logger().warning if res.status == FAULT else self.get_logger().info
        phases = " ".join(f"{k}={v:.3f}" for k, v in (res.phases or {}).items())
        level(
            f"target {msg.target_id}: {res.status_name} point {np.round(res.point, 5).tolist()}"
            f" force {res.force:.2f} N in {res.sim_time:.2f} s ({phases}), control cycle"
            f" {period:.2f} ms (planned {self.robot.dt * 1e3:.2f})"
            + (f": {res.reason}" if res.reason else "")
        )

    def _execute(self, msg: ProbeTarget) -> TouchResult:
        now = self.robot.now()
        if msg.header.frame_id not in ("", self.base_frame):
            return TouchResult(
                FAULT,
                f"target in frame '{msg.header.frame_id}', this robot works in '{self.base_frame}'",
                stamp=now,
            )
        self.robot.clear_error()
        missing = self.robot.wait_for_feedback(self.p.startup_timeout)
        if missing:
            why = self.robot.error or self._no_feedback_reason(missing)
            return TouchResult(FAULT, why, stamp=now)
        try:
            target = touch_target(msg)
        except TouchFault as exc:
            return TouchResult(FAULT, str(exc), stamp=now)
        return execute(self.touching, target)

    def _no_feedback_reason(self, missing: list[str]) -> str:
        parts = []
        for topic in missing:
            n = self.count_publishers(topic)
            hint = (
                f"{n} publisher(s) but no data: QoS mismatch? the preset subscribes "
                f"{self.p.feedback_reliability}"
                if n
                else "no publisher: is the robot's controller running?"
            )
            parts.append(f"{topic} ({hint})")
        why = f"no feedback after {self.p.startup_timeout:.0f} s on " + "; ".join(parts)
        self.get_logger().error(why)
        return why

    def close(self) -> None:
        """Stop: a running touch faults and holds; then hold the current pose once more."""
        self._stop.set()
        self.robot.stop()
        if self.worker.is_alive():
            self.worker.join(timeout=5.0)
        self.robot.hold()


def main(args=None) -> int:
    return run_node(
        lambda stop: TouchExecutorNode(),
        prog="touch_executor",
        argv=args,
        # rclpy's C++ events executor: the feedback is 2 x feedback_rate messages a second,
        # and the default executor's Python dispatch costs ~190 us of CPU each (37 % of a
        # core at 1 kHz, measured on this machine; the events executor ~87 us, 17 %), time the
        # touch's worker thread then waits for (the GIL) and misses its cycles by
        make_executor=EventsExecutor,
        on_stop=lambda node, _spin: node.close(),
        spin_slice=SPIN_SLICE,
    )


if __name__ == "__main__":
    raise SystemExit(main())
