"""sim_node: the simulated FR3 the localizer talks to (a thin ROS adapter around sim.Simulation).

Subscribes  /touch/probe_target  touch_msgs/ProbeTarget
Serves      /insert              touch_msgs/action/Insert (insertion after localization)
Publishes   /touch/contact       touch_msgs/Contact (one per target, same target_id)
            /joint_states        sensor_msgs/JointState
            /probe/wrench        geometry_msgs/WrenchStamped (tared F/T at the probe, robot frame)
            /probe/tip_pose      geometry_msgs/PoseStamped (tip centre, robot frame)
            /ground_truth/object_pose  geometry_msgs/PoseStamped  EVALUATION ONLY (latched)
            /ground_truth/hole         geometry_msgs/PointStamped EVALUATION ONLY (latched)
            /touch/force_trace   touch_msgs/ForceTrace (each descent at the control rate)
            /tf, /tf_static, /robot_description  the arm, probe and true map frame for viewers
                                 (touch_sim_fr3.ros.tf_publisher)
            /clock               rosgraph_msgs/Clock (sim time; stamps of everything above)
Serves      ~/error_recovery     std_srvs/Trigger: clears a reflex of the fr3 profile (the arm
                                 refuses motion until then), as franka's error_recovery action

Requests run one at a time on a worker thread, so the executor keeps serving while the arm
moves. Every physical and control detail lives in the ROS-free core (touch_sim_fr3.sim).
Settings: the parameters of ``sim_params``, defaults from config/sim.yaml (dotted names for
the grouped gains/motion/scene/error settings). real_time_factor 0 runs as fast as possible and
does not step the sim while idle.
"""

from __future__ import annotations

import math
import queue
import threading
import time

import numpy as np
from geometry_msgs.msg import Point, PointStamped, PoseStamped, WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from touch_localizer.core.frames import quaternion_from_rotation
from touch_localizer.executor.preset import RobotPreset
from touch_localizer.executor.result import FAULT, TouchFault, TouchResult
from touch_localizer.ros.convert import touch_target
from touch_localizer.ros.entrypoint import run_node
from touch_localizer.ros.force_trace_publisher import ForceTracePublisher
from touch_localizer.ros.probe_reply import ContactReplies, stamp_of
from touch_msgs.msg import ProbeTarget
from touch_sim_fr3.config import controller_gains
from touch_sim_fr3.robot_model import JOINT_NAMES
from touch_sim_fr3.ros.insert_server import InsertJob, InsertServer
from touch_sim_fr3.ros.low_level import LowLevelInterface
from touch_sim_fr3.ros.sim_params import declare_settings
from touch_sim_fr3.ros.tf_publisher import SimTfPublisher
from touch_sim_fr3.target_log import target_times

FRAME = "fr3_link0"
SPIN_SLICE = 0.1  # s
STATE_PERIOD_WALL = 0.01  # s: state topics at most every 10 ms of wall time
IDLE_PUBLISH_PERIOD = 0.05  # s of wall time between state messages while idle at RTF 0


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


class SimNode(Node):
    def __init__(self, stop: threading.Event):
        super().__init__("sim_node")
        self.stop = stop
        self.cfg = declare_settings(self)
        self.preset = None
        if self.cfg.interface == "touch" and self.cfg.setup.log_note():
            raise ValueError(
                "setup.* play a real robot's set-up mistakes in the low-level mode only: "
                "set interface:=<robot preset>"
            )
        if self.cfg.interface != "touch":
            if self.cfg.real_time_factor <= 0:
                raise ValueError("the low-level mode runs paced: set real_time_factor > 0")
            # the robot's controller as the preset sets it up: its stiffness, not the sim's
            self.preset = RobotPreset.from_file(self.cfg.interface)
            self.cfg.gains = controller_gains(self.preset.as_dict(), self.cfg.gains)
        self._last_state_wall = 0.0
        self._requests: queue.Queue = queue.Queue()
        self.replies = ContactReplies(self, FRAME)
        self._n_requests = 0
        self._arrivals: dict[int, float] = {}  # target id -> monotonic s of its arrival
        self._free_at: float | None = None  # monotonic s the arm was free after the last target
        latched = QoSProfile(
            depth=1,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
            reliability=ReliabilityPolicy.RELIABLE,
        )
        self.pub_joints = self.create_publisher(JointState, "/joint_states", 10)
        self.pub_wrench = self.create_publisher(WrenchStamped, "/probe/wrench", 10)
        self.pub_tip = self.create_publisher(PoseStamped, "/probe/tip_pose", 10)
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_gt_pose = self.create_publisher(PoseStamped, "/ground_truth/object_pose", latched)
        self.pub_gt_hole = self.create_publisher(PointStamped, "/ground_truth/hole", latched)

        from touch_sim_fr3.sim import (
            Simulation,  # MuJoCo/Pinocchio load here, after the node exists
        )

        self.sim = Simulation(self.cfg, hook=self._hook)
        self.renderer = None  # made on the worker thread: a GL context belongs to one thread
        self.tf = SimTfPublisher(self, self.sim, FRAME)
        self.force_trace = ForceTracePublisher(self, FRAME)
        self._publish_ground_truth()
        self._publish_state(force=True)
        self.low_level = None
        if self.preset is not None:
            preset = self.preset
            rate = self.cfg.feedback_rate or preset.feedback_rate
            self.low_level = LowLevelInterface(self, self.sim, preset, rate)
            self.sim.robot.hook_every = 2  # pace every 2 ms: a smooth feedback stream
        else:
            self.create_subscription(ProbeTarget, "/touch/probe_target", self._on_target, 10)
            self.insert_server = InsertServer(self, self._requests.put, FRAME, stop)
        self.create_timer(1.0, self._publish_ground_truth)
        self.create_service(Trigger, "~/error_recovery", self._on_error_recovery)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        q = self.sim.map_orientation_xyzw
        hole = self.sim.hole_position()
        self.get_logger().info(
            f"sim ready: map '{self.cfg.map_name}', "
            f"tip r = {self.sim.probe.tip_radius * 1e3:.2f} mm, "
            f"guess {np.round(self.cfg.guess, 4).tolist()} lands on map point "
            f"{np.round(self.sim.p0 * 1e3, 2).tolist()} mm, map orientation (x,y,z,w) "
            f"{np.round(q, 4).tolist()}, base height {self.cfg.base_height} m, "
            f"rtf {self.cfg.real_time_factor or 'max'}, robot profile {self.cfg.robot_profile}; "
            f"true hole (ground truth, where the robot must be commanded) "
            f"{np.round(hole, 4).tolist()}{self.cfg.errors.log_note()}"
            f"{self.cfg.setup.log_note()}"
        )
        self.worker = threading.Thread(target=self._work, name="sim_worker", daemon=True)
        self.worker.start()

    def _on_set_parameters(self, params):
        for p in params:
            if p.name == "real_time_factor":
                v = float(p.value)
                if not (math.isfinite(v) and v >= 0):
                    return SetParametersResult(
                        successful=False, reason="real_time_factor must be >= 0"
                    )
                self.sim.robot.real_time_factor = v
                self.sim.robot.restart_pacing()
        return SetParametersResult(successful=True)

    def _on_error_recovery(self, _request, response):
        """franka's error recovery: a stopped arm (reflex) accepts motion again."""
        was = self.sim.error_recovery()
        response.success = True
        response.message = (
            "recovered: the arm accepts motion again" if was else "no reflex to recover from"
        )
        self.get_logger().info(f"error recovery: {response.message}")
        return response

    # ---- publishing ---------------------------------------------------------------------------
    def _publish_ground_truth(self) -> None:
        """The latched topics, every second at the current sim time: a subscriber that comes
        late (a recorder) gets them stamped within a second of its clock, not at the sim's
        start (the low-level mode runs from the start, so that was seconds earlier)."""
        t, q = self.sim.object_pose()
        stamp = stamp_of(self.sim.robot.time)
        self.tf.publish_static(stamp)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, FRAME
        pose.pose.position = _point(t)
        pose.pose.orientation.x, pose.pose.orientation.y = float(q[0]), float(q[1])
        pose.pose.orientation.z, pose.pose.orientation.w = float(q[2]), float(q[3])
        self.pub_gt_pose.publish(pose)
        hole = PointStamped()
        hole.header.stamp, hole.header.frame_id = stamp, FRAME
        hole.point = _point(self.sim.hole_position())
        self.pub_gt_hole.publish(hole)

    def _publish_state(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_state_wall < STATE_PERIOD_WALL:
            return
        self._last_state_wall = now
        robot = self.sim.robot
        stamp = stamp_of(robot.time)
        self.pub_clock.publish(Clock(clock=stamp))
        q, dq, tau = robot.joint_state()
        js = JointState()
        js.header.stamp = stamp
        js.name = list(JOINT_NAMES)
        js.position, js.velocity, js.effort = q.tolist(), dq.tolist(), tau.tolist()
        self.pub_joints.publish(js)
        w = robot.contact_wrench()
        ws = WrenchStamped()
        ws.header.stamp, ws.header.frame_id = stamp, FRAME
        ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z = (float(v) for v in w[:3])
        ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z = (float(v) for v in w[3:])
        self.pub_wrench.publish(ws)
        p, R = robot.tip_pose()
        qx, qy, qz, qw = quaternion_from_rotation(R)
        ps = PoseStamped()
        ps.header.stamp, ps.header.frame_id = stamp, FRAME
        ps.pose.position = _point(p)
        ps.pose.orientation.x, ps.pose.orientation.y = float(qx), float(qy)
        ps.pose.orientation.z, ps.pose.orientation.w = float(qz), float(qw)
        self.pub_tip.publish(ps)
        self.tf.publish(stamp)

    def _hook(self, robot) -> None:
        """Called by the sim every 10 ms of sim time during a request."""
        if self.stop.is_set():
            raise TouchFault("sim_node is shutting down")
        self._publish_state()

    def _picture(self, robot) -> None:
        """At a touch's trigger: PNG snapshots and one GIF frame (software GL takes ~0.1-0.5 s
        a picture, so pictures are taken once per request, not during the motion)."""
        if self.renderer is None or self._n_requests % max(1, self.cfg.render_every) != 0:
            return
        self.renderer.snapshot(robot.data, f"target_{self.replies.answered.last_id:04d}")
        self.renderer.add_frame()  # the close-up just rendered

    # ---- requests -----------------------------------------------------------------------------
    def _on_target(self, msg: ProbeTarget) -> None:
        self._arrivals.setdefault(msg.target_id, time.monotonic())
        self._requests.put(msg)

    def _idle_before(self, msg: ProbeTarget) -> float:
        """s the arm stood free before ``msg`` arrived: its wait for the decision
        (touch_sim_fr3.target_log; 0 for a run's first target)."""
        arrival = self._arrivals.pop(msg.target_id, time.monotonic())
        if self._free_at is None:
            return 0.0
        return max(0.0, arrival - self._free_at)

    def _work(self) -> None:
        if self.cfg.render:
            # MuJoCo rendering (GL) loads only when pictures are asked for
            from touch_sim_fr3.render import SnapshotRenderer

            self.renderer = SnapshotRenderer(
                self.sim.scene.model, self.cfg.render_dir, log=self.get_logger().warning
            )
            self.sim.robot.on_trigger = self._picture
        try:
            if self.low_level is not None:
                self.low_level.run(self.stop)
            else:
                self._serve_forever()
        finally:
            if self.renderer is not None:
                gif = self.renderer.write_gif("sim_run")
                if gif is not None:
                    self.get_logger().info(f"wrote {gif}")
                self.renderer.close()

    def _serve_forever(self) -> None:
        last_idle_pub = 0.0
        while not self.stop.is_set():
            try:
                msg = self._requests.get(timeout=0.01)
            except queue.Empty:
                rtf = self.sim.robot.real_time_factor
                try:
                    if rtf > 0:
                        self.sim.robot.idle(0.01)  # hold position in (scaled) real time
                    elif time.monotonic() - last_idle_pub > IDLE_PUBLISH_PERIOD:
                        last_idle_pub = time.monotonic()
                        self._publish_state(force=True)
                except TouchFault:
                    pass
                except Exception as exc:  # noqa: BLE001 - keep serving
                    self.get_logger().error(f"idle step failed: {exc}")
                continue
            if isinstance(msg, InsertJob):
                msg.run(self.sim)  # never raises: its result says what went wrong
                continue
            try:
                self._serve(msg)
            except Exception as exc:  # noqa: BLE001 - the node must keep serving
                self.get_logger().error(f"target {msg.target_id}: internal error: {exc!r}")
                self.replies.answer(
                    msg,
                    TouchResult(
                        status=FAULT, reason=f"internal error: {exc!r}", stamp=self.sim.robot.time
                    ),
                )

    def _serve(self, msg: ProbeTarget) -> None:
        if self.replies.resent(msg):
            return
        if self.replies.begin(msg):
            self.sim.new_run()  # ids restart: a new localizer run (re-anchors the error knob)
            self._free_at = None
        idle = self._idle_before(msg)
        self._n_requests += 1
        stuck = self.replies.stuck()  # the last touch's retract failed after its answer
        if stuck is not None:
            self._answer(msg, stuck)
            return
        early: list[float] = []
        res = self._execute(msg, lambda r: early.append(self._answer(msg, r)))
        if self.stop.is_set():
            return
        if early:
            # answered at the trigger: the arm was free once its retract was done
            self._free_at = early[0] + res.phases.get("retract", 0.0)
            if res.status == FAULT:  # the retract failed: the next target learns it
                self.replies.retract_failed(msg, res)
        else:
            self._answer(msg, res)
            self._free_at = time.monotonic()
        level = self.get_logger().warning if res.status == FAULT else self.get_logger().info
        level(
            f"target {msg.target_id}: {res.status_name} "
            f"point {np.round(res.point, 5).tolist()} force {res.force:.2f} N "
            f"travel {res.travel * 1e3:.2f} mm {target_times(res.sim_time, res.phases, idle)}"
            + (
                f", sweep: {len(res.samples)} samples, dropped {res.dropped}"
                if msg.mode == ProbeTarget.MODE_SWEEP
                else ""
            )
            + (f": {res.reason}" if res.reason else "")
        )

    def _answer(self, msg: ProbeTarget, res: TouchResult) -> float:
        """Publish the target's force trace and Contact; the monotonic s it went out."""
        self.force_trace.publish(self.sim.robot.force_trace.take(), msg, res)
        self.replies.answer(msg, res)
        self._publish_state(force=True)
        return time.monotonic()

    def _execute(self, msg: ProbeTarget, on_contact=None) -> TouchResult:
        """Run a target; a touch calls ``on_contact(result)`` at the trigger, before its
        retract (the Contact goes out then: the localizer decides while the arm backs out)."""
        if msg.header.frame_id not in ("", FRAME):
            return TouchResult(
                status=FAULT,
                stamp=self.sim.robot.time,
                reason=f"unsupported frame '{msg.header.frame_id}' (use '{FRAME}')",
            )
        try:
            target = touch_target(msg)
        except TouchFault as exc:
            return TouchResult(status=FAULT, stamp=self.sim.robot.time, reason=str(exc))
        return self.sim.execute(target, on_contact)

    def close(self) -> None:
        self.stop.set()
        if self.worker.is_alive():
            self.worker.join(timeout=10.0)


def main(args=None):
    made = {}

    def make_node(stop):
        made["node"] = SimNode(stop.event)
        return made["node"]

    def make_executor():
        # Touch mode: two threads, since /insert's execute callback waits for the worker
        # while targets arrive. The low-level mode serves no action, and there a
        # multi-threaded executor's hand-offs of the 500 Hz command callbacks between its
        # threads starved the stepping thread of the GIL (the pose stream fell from 1000 to
        # a few samples a second once touch_executor's commands flowed).
        if made["node"].low_level is not None:
            return SingleThreadedExecutor()
        return MultiThreadedExecutor(num_threads=2)

    return run_node(
        make_node,
        prog="sim_node",
        argv=args,
        make_executor=make_executor,
        on_stop=lambda node, _spin: node.close(),
        spin_slice=SPIN_SLICE,
    )


if __name__ == "__main__":
    raise SystemExit(main())
