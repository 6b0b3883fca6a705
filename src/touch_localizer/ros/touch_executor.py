"""touch_executor: the guarded touch over a real robot's ROS 2 Cartesian impedance interface.

Subscribes  /touch/probe_target        touch_msgs/ProbeTarget (reliable, as the localizer)
            <pose_topic>               geometry_msgs/PoseStamped (the controlled frame)
            <wrench_topic>             geometry_msgs/WrenchStamped
Publishes   /touch/contact             touch_msgs/Contact (one per target, same target_id)
            <command_topic>            geometry_msgs/PoseStamped (the controller's target)

The node only translates: the touch is ``touch_localizer.executor.guarded_touch`` (ROS-free)
run on a ``StreamedRobot`` (command checks, feedback watchdog, hold). Topics, QoS, frames,
the probe tip offset, the wrench's frame and sign and the limits come from a robot preset
(config/robots/*.yaml; docs/real-robot.md). Requests run one at a time on a worker thread.
"""

from __future__ import annotations

import queue
import threading

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from touch_localizer.core.frames import quaternion_from_rotation, rotation_from_quaternion
from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness, MotionConfig
from touch_localizer.executor.preset import load_preset, preset_defaults, preset_path
from touch_localizer.executor.result import FAULT, TouchResult
from touch_localizer.executor.streamed_robot import SafetyLimits, StreamedRobot
from touch_localizer.executor.sweep import run_sweep
from touch_localizer.ros.convert import point_array
from touch_localizer.ros.entrypoint import run_node
from touch_localizer.ros.probe_reply import AnsweredTargets, contact_for, seconds_of
from touch_msgs.msg import Contact, ProbeTarget

SPIN_SLICE = 0.1  # s
# N/m across the approach that MotionConfig's sweep lags are tuned for (the sim's controller,
# touch_sim_fr3.controller.ImpedanceGains.k_lateral)
SWEEP_LAG_STIFFNESS = 20000.0
PRESET_TEXT = (
    "robot preset: a name in config/robots/ (franka_ros2, cartesian_controllers) or a .yaml "
    "path; its values are this node's defaults (empty: the defaults below)"
)

PARAMETERS = {  # name: (default, description)
    "command_topic": (
        "/cartesian_impedance_example_controller/equilibrium_pose",
        "PoseStamped target of the robot's Cartesian impedance controller",
    ),
    "pose_topic": (
        "/franka_robot_state_broadcaster/current_pose",
        "PoseStamped feedback of the controlled frame",
    ),
    "wrench_topic": (
        "/franka_robot_state_broadcaster/external_wrench_in_base_frame",
        "WrenchStamped feedback (external wrench)",
    ),
    "feedback_reliability": ("best_effort", "QoS of both feedback topics: best_effort|reliable"),
    "command_reliability": ("reliable", "QoS of the command topic: best_effort|reliable"),
    "base_frame": ("fr3_link0", "frame_id of targets, commands and pose feedback"),
    "wrench_frame": ("fr3_link0", "frame_id the wrench feedback must carry"),
    "wrench_in_tool": (
        False,
        "true: the wrench is expressed in a frame fixed to the tool "
        "(a F/T sensor), rotated by sensor_orientation; false: in base_frame",
    ),
    "sensor_orientation": (
        [0.0, 0.0, 0.0, 1.0],
        "x y z w: sensor frame in the controlled frame (wrench_in_tool only)",
    ),
    "wrench_sign": (
        "on_robot",
        "on_robot: the wrench is the force ON the robot (libfranka's "
        "O_F_ext_hat_K); by_robot: the force the tool exerts",
    ),
    "tip_offset": ([0.0, 0.0, 0.1], "m: probe tip sphere centre in the controlled frame"),
    "tip_radius": (0.0005, "m: probe tip sphere radius"),
    "tool_orientation": (
        [1.0, 0.0, 0.0, 0.0],
        "x y z w: controlled frame orientation held during touches (base frame)",
    ),
    "feedback_rate": (1000.0, "Hz: the robot's pose feedback rate"),
    "command_rate": (
        500.0,
        "Hz: control cycles of the guarded touch, one command each "
        "(at most feedback_rate; a cycle takes the feedback sample one period on)",
    ),
    "approach_stiffness": (
        2000.0,
        "N/m: the controller's translational stiffness (the "
        "setpoint runs 1.5 threshold / K beyond max_travel)",
    ),
    "lateral_stiffness": (
        2000.0,
        "N/m: the controller's translational stiffness across the approach (the sweep's "
        "climb detection scales with it; the sim's low-level mode plays it)",
    ),
    "rotational_stiffness": (
        100.0,
        "Nm/rad: the controller's rotational stiffness (not used by the touch; the sim's "
        "low-level mode plays it)",
    ),
    "workspace_min": ([0.2, -0.4, 0.0], "m: tip workspace box, lower corner (base frame)"),
    "workspace_max": ([0.8, 0.4, 0.6], "m: tip workspace box, upper corner (base frame)"),
    "max_command_speed": (0.3, "m/s: limit of the commanded tip speed"),
    "max_step": (0.002, "m: limit of the commanded tip motion per cycle"),
    "max_angular_speed": (
        1.0,
        "rad/s: limit of the commanded tool rotation (max_angular_speed / command_rate per "
        "cycle); the approach moves turn the tool at half of it at most",
    ),
    "force_limit": (30.0, "N: absolute contact force limit (stop, retract, FAULT)"),
    "watchdog": (0.1, "s without pose or wrench feedback: hold and FAULT"),
    "startup_timeout": (2.0, "s to wait for first feedback before a FAULT naming the topic"),
    "move_speed": (0.1, "m/s: peak speed of the approach moves"),
    "retract_speed": (0.05, "m/s: peak speed of the retract"),
    "settle_time": (0.2, "s: rest before the tare"),
    "descent_lead": (
        0.004,
        "m: the stiff approach stops this far above the target's start, the compliant "
        "descent at the approach speed covers the rest (the localizer's start is only "
        "approach_clearance above the face; a fixed-gain controller overshoots its stiff moves)",
    ),
    "debounce_time": (0.01, "s the force must stay above the threshold"),
    "retract_tolerance": (
        0.002,
        "m: the tip must be back this close to the start after a "
        "retract (a soft controller's static error against friction)",
    ),
    "max_tracking_error": (0.02, "m: a larger tip tracking error is a FAULT"),
}


def _reliability(name: str) -> ReliabilityPolicy:
    if name == "best_effort":
        return ReliabilityPolicy.BEST_EFFORT
    if name == "reliable":
        return ReliabilityPolicy.RELIABLE
    raise ValueError(f"reliability must be best_effort or reliable, got {name!r}")


def _rotation(xyzw, what: str) -> np.ndarray:
    try:
        return rotation_from_quaternion(xyzw)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


class TouchExecutorNode(Node):
    def __init__(self):
        super().__init__("touch_executor")
        preset = self.declare_parameter(
            "preset", "", ParameterDescriptor(description=PRESET_TEXT, read_only=True)
        ).value
        # the preset's values are the defaults: --params-file and -p overrides still win
        defaults = {n: d for n, (d, _text) in PARAMETERS.items()}
        if preset:
            defaults = preset_defaults(load_preset(preset), defaults)
        p = {
            name: self.declare_parameter(
                name, defaults[name], ParameterDescriptor(description=text, read_only=True)
            ).value
            for name, (_default, text) in PARAMETERS.items()
        }
        self.p = p
        self.base_frame = p["base_frame"]
        self.R_sensor = _rotation(p["sensor_orientation"], "sensor_orientation")
        self.R_tool = _rotation(p["tool_orientation"], "tool_orientation")
        self.sign = {"on_robot": -1.0, "by_robot": 1.0}.get(p["wrench_sign"])
        if self.sign is None:
            raise ValueError(f"wrench_sign must be on_robot or by_robot, got {p['wrench_sign']!r}")
        gains = ("approach_stiffness", "lateral_stiffness", "rotational_stiffness")
        rates = [p[k] for k in ("feedback_rate", "command_rate", *gains)]
        if not (np.all(np.isfinite(rates)) and min(rates) > 0):
            raise ValueError(
                f"feedback_rate, command_rate and {', '.join(gains)} must be finite and > 0"
            )
        lo, hi = np.asarray(p["workspace_min"], float), np.asarray(p["workspace_max"], float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
            raise ValueError("workspace_min/max: 3 values each, min < max on every axis")
        if p["max_angular_speed"] <= 0:
            raise ValueError("max_angular_speed must be > 0")
        limits = SafetyLimits(
            lo,
            hi,
            p["max_command_speed"],
            p["max_step"],
            p["max_angular_speed"],
            p["watchdog"],
            p["startup_timeout"],
        )
        fb = QoSProfile(depth=10, reliability=_reliability(p["feedback_reliability"]))
        cmd = QoSProfile(depth=10, reliability=_reliability(p["command_reliability"]))
        self.pub_cmd = self.create_publisher(PoseStamped, p["command_topic"], cmd)
        self.pub_contact = self.create_publisher(Contact, "/touch/contact", 10)
        self.robot = StreamedRobot(
            self._send,
            1.0 / min(p["command_rate"], p["feedback_rate"]),
            p["tip_offset"],
            limits,
            p["pose_topic"],
            p["wrench_topic"],
            sample_period=1.0 / p["feedback_rate"],
        )
        lag_scale = max(1.0, SWEEP_LAG_STIFFNESS / p["lateral_stiffness"])
        motion = MotionConfig(
            move_speed=p["move_speed"],
            # half the limit: the min-jerk's peak step stays clear of the refusal
            move_angular_speed=0.5 * p["max_angular_speed"],
            retract_speed=p["retract_speed"],
            settle_time=p["settle_time"],
            descent_lead=p["descent_lead"],
            debounce_time=p["debounce_time"],
            max_contact_force=p["force_limit"],
            max_move_force=p["force_limit"],
            retract_tolerance=p["retract_tolerance"],
            max_tracking_error=p["max_tracking_error"],
            # the sweep's climb thresholds are tip lags meaning a lateral push k * lag, set for
            # the sim's k_lateral: on a softer controller, sliding friction alone would read
            # as a step up (0.4 mm is 8 N at 20000 N/m, 0.8 N at 2000 N/m)
            sweep_climb_lag=MotionConfig.sweep_climb_lag * lag_scale,
            sweep_climb_done_lag=MotionConfig.sweep_climb_done_lag * lag_scale,
        )
        k = p["approach_stiffness"]
        self.touching = GuardedTouch(
            self.robot,
            motion,
            ApproachStiffness(k, k),
            p["tip_radius"],
            (lo, hi),
            orientation=lambda a: self.R_tool,
        )
        self.answered = AnsweredTargets()
        self._warned: set[str] = set()
        self._last_R = self._last_q = None
        # the wrench first: of a pose and a wrench both waiting, the wrench is taken first
        self.create_subscription(WrenchStamped, p["wrench_topic"], self._on_wrench, fb)
        self.create_subscription(PoseStamped, p["pose_topic"], self._on_pose, fb)
        self.create_subscription(ProbeTarget, "/touch/probe_target", self._on_target, 10)
        self._requests: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self.worker = threading.Thread(target=self._serve_forever, name="touch_worker", daemon=True)
        self.worker.start()
        self.get_logger().info(
            f"touch_executor ready: command {p['command_topic']}, feedback {p['pose_topic']} + "
            f"{p['wrench_topic']} ({p['feedback_reliability']}), frame {self.base_frame}"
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
        if not self._frame_ok(msg.header.frame_id, self.base_frame, self.p["pose_topic"]):
            return
        o = msg.pose.orientation
        try:
            R = rotation_from_quaternion([o.x, o.y, o.z, o.w])
        except ValueError:
            self.robot.feedback_error(f"pose on {self.p['pose_topic']}: invalid orientation")
            return
        self.robot.on_pose(point_array(msg.pose.position), R, seconds_of(msg.header.stamp))

    def _on_wrench(self, msg: WrenchStamped) -> None:
        if not self._frame_ok(msg.header.frame_id, self.p["wrench_frame"], self.p["wrench_topic"]):
            return
        f, t = point_array(msg.wrench.force), point_array(msg.wrench.torque)
        if self.p["wrench_in_tool"]:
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

    def _serve(self, msg: ProbeTarget) -> None:
        again = self.answered.repeat_of(msg)
        if again is not None:
            self.get_logger().info(f"target {msg.target_id} again: re-sending its contact")
            self.pub_contact.publish(again)
            return
        self.answered.begin(msg)
        n0, t0 = self.robot.cycles, self.robot.cycle_time
        res = self._execute(msg)
        n = self.robot.cycles - n0
        period = (self.robot.cycle_time - t0) / n * 1e3 if n else float("nan")
        if self._stop.is_set():
            return
        self._answer(msg, res)
        level = self.get_logger().warning if res.status == FAULT else self.get_logger().info
        level(
            f"target {msg.target_id}: {res.status_name} point {np.round(res.point, 5).tolist()}"
            f" force {res.force:.2f} N in {res.sim_time:.2f} s, control cycle {period:.2f} ms"
            f" (planned {self.robot.dt * 1e3:.2f})" + (f": {res.reason}" if res.reason else "")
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
        missing = self.robot.wait_for_feedback(self.p["startup_timeout"])
        if missing:
            why = self.robot.error or self._no_feedback_reason(missing)
            return TouchResult(FAULT, why, stamp=now)
        start, a = point_array(msg.start), point_array(msg.approach)
        args = (start, a, msg.max_travel, msg.approach_speed, msg.force_threshold)
        if msg.mode == ProbeTarget.MODE_TOUCH:
            return self.touching.touch(*args, msg.move_clearance)
        if msg.mode == ProbeTarget.MODE_SWEEP:
            wps = [point_array(w) for w in msg.waypoints]
            return run_sweep(
                self.touching, *args, wps, msg.press_force, msg.sample_spacing, msg.drop_depth
            )
        return TouchResult(
            FAULT, f"unknown mode {msg.mode} (MODE_TOUCH=0, MODE_SWEEP=1)", stamp=now
        )

    def _no_feedback_reason(self, missing: list[str]) -> str:
        parts = []
        for topic in missing:
            n = self.count_publishers(topic)
            hint = (
                f"{n} publisher(s) but no data: QoS mismatch? the preset subscribes "
                f"{self.p['feedback_reliability']}"
                if n
                else "no publisher: is the robot's controller running?"
            )
            parts.append(f"{topic} ({hint})")
        why = f"no feedback after {self.p['startup_timeout']:.0f} s on " + "; ".join(parts)
        self.get_logger().error(why)
        return why

    def _answer(self, msg: ProbeTarget, res: TouchResult) -> None:
        c = contact_for(msg, res, self.base_frame)
        self.pub_contact.publish(c)
        self.answered.answered(c)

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
