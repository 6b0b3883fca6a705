"""touch_executor in its own process, with the franka_ros2 preset, against a stand-in arm that
speaks the preset's topics (best-effort feedback, force ON the robot): contacts by target_id,
one answer per id, and its bad-input FAULTs (target frame, feedback frame, no feedback, QoS)."""

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import call_with_retry, tool

rclpy = pytest.importorskip("rclpy")
touch_msgs = pytest.importorskip("touch_msgs.msg")
from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "executor"))
from spring_arm import R_DOWN, SpringArm  # noqa: E402

Contact, ProbeTarget = touch_msgs.Contact, touch_msgs.ProbeTarget
PRESET = Path(__file__).resolve().parents[2] / "config" / "robots" / "franka_ros2.yaml"
POSE = "/franka_robot_state_broadcaster/current_pose"
WRENCH = "/franka_robot_state_broadcaster/external_wrench_in_base_frame"
COMMAND = "/cartesian_impedance_example_controller/equilibrium_pose"
OFFSET = np.array([0.0, 0.0, 0.1])  # the preset's tip_offset
PERIOD = 0.004  # s: the stand-in publishes at 250 Hz
FLOOR = 0.1
TIMEOUT = 30.0


class StandInArm:
    """A SpringArm behind franka_ros2's topics, stepped by a timer of the test's node."""

    def __init__(self, node, frame="fr3_link0", reliability=ReliabilityPolicy.BEST_EFFORT):
        self.arm = SpringArm(floor_z=FLOOR, p0=(0.5, 0.0, 0.15), dt=PERIOD)
        self.frame, self.node, self.commands = frame, node, 0
        self.commanded_z: list[float] = []  # m: each command's tip height
        qos = QoSProfile(depth=10, reliability=reliability)
        self.pub_pose = node.create_publisher(PoseStamped, POSE, qos)
        self.pub_wrench = node.create_publisher(WrenchStamped, WRENCH, qos)
        node.create_subscription(PoseStamped, COMMAND, self._on_command, 10)
        self.timer = node.create_timer(PERIOD, self._tick)

    def _on_command(self, msg):
        self.commands += 1
        p = msg.pose.position
        self.arm.cmd = np.array([p.x, p.y, p.z]) + R_DOWN @ OFFSET
        self.commanded_z.append(float(self.arm.cmd[2]))

    def _tick(self):
        self.arm.step()
        stamp = self.node.get_clock().now().to_msg()
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, self.frame
        frame_p = self.arm.p - R_DOWN @ OFFSET
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = map(float, frame_p)
        pose.pose.orientation.x = 1.0  # z down (the preset's tool_orientation)
        pose.pose.orientation.w = 0.0
        self.pub_pose.publish(pose)
        w = WrenchStamped()
        w.header.stamp, w.header.frame_id = stamp, "fr3_link0"
        on_robot = -self.arm.force()
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = map(float, on_robot[:3])
        self.pub_wrench.publish(w)


def _target(tid, frame="fr3_link0"):
    t = ProbeTarget()
    t.header.frame_id = frame
    t.target_id = tid
    t.mode = ProbeTarget.MODE_TOUCH
    t.start.x, t.start.y, t.start.z = 0.5, 0.0, FLOOR + 0.01
    t.approach.z = -1.0
    t.max_travel = 0.02
    t.approach_speed = 0.02
    t.force_threshold = 4.0
    return t


@pytest.fixture
def rig(ros_env, rclpy_context, spin_until):
    procs = []
    node = rclpy.create_node("executor_tester", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    contacts = []
    node.create_subscription(Contact, "/touch/contact", contacts.append, 10)
    pub = node.create_publisher(ProbeTarget, "/touch/probe_target", 10)

    def start(*overrides):
        exe = tool("touch_executor")
        # the stand-in arm has a point tip (its floor contact is the tip centre)
        # (a watchdog of 0.5 s: a pause of this test process is not what these tests check;
        # the 100 ms watchdog is tested in test/executor and test/e2e/test_e2e_executor.py)
        args = ["-p", "feedback_rate:=250.0", "-p", "settle_time:=0.05", "-p", "tip_radius:=0.0"]
        args += ["-p", "watchdog:=0.5"]
        args += list(overrides)
        cmd = [exe, "--ros-args", "--params-file", str(PRESET), *args]
        proc = subprocess.Popen(
            cmd, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        procs.append(proc)
        up = spin_until(
            executor, lambda: pub.get_subscription_count() > 0 or proc.poll() is not None, TIMEOUT
        )
        assert up and proc.poll() is None, "touch_executor did not come up"
        return proc

    def ask(msg, n_before=None):
        n = len(contacts) if n_before is None else n_before
        pub.publish(msg)
        assert spin_until(executor, lambda: len(contacts) > n, TIMEOUT), "no answer"
        return contacts[-1]

    yield node, executor, contacts, start, ask, spin_until
    for proc in procs:
        proc.terminate()
        proc.communicate(timeout=10)
    node.destroy_node()


def test_touch_answered_once_per_target_id(rig):
    node, executor, contacts, start, ask, spin_until = rig
    arm = StandInArm(node)
    start()
    c = ask(_target(7))
    assert c.target_id == 7 and c.status == Contact.CONTACT, c.reason
    assert c.header.frame_id == "fr3_link0"
    assert -50e-6 < c.point.z - FLOOR < 0.0
    n_commands = arm.commands
    again = ask(_target(7))  # re-sent: the stored answer, no second touch
    assert again.target_id == 7 and again.point.z == c.point.z
    # The Contact goes out at the trigger, so the retract's commands (rising) follow it, and
    # the re-sent target waits for the retract's end. A second touch would descend again
    # (10 mm from its start); the descent's last commands may still be in flight when its
    # Contact arrives (another topic: DDS orders nothing between them), 0.04 mm apart.
    after = np.array(arm.commanded_z[n_commands:])
    assert after.size and np.max(np.maximum.accumulate(after) - after) < 1e-3
    c8 = ask(_target(8))
    assert c8.target_id == 8 and c8.status == Contact.CONTACT


def test_with_sim_time_what_it_publishes_is_stamped_with_the_node_clock(rig):
    """use_sim_time: the Contact, its force trace (same target_id, same stamp) and the
    commands carry the /clock time, while the robot's feedback stamps and the
    watchdog stay on their own clocks (the touch still works)."""
    from rosgraph_msgs.msg import Clock

    node, executor, contacts, start, ask, spin_until = rig
    arm = StandInArm(node)  # stamps its feedback with this node's (wall) clock
    sim_t = [1000.0]
    clock = node.create_publisher(Clock, "/clock", 10)

    def tick():
        sim_t[0] += PERIOD
        ns = round(sim_t[0] * 1e9)
        clock.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))

    node.create_timer(PERIOD, tick)
    traces, commands = [], []
    node.create_subscription(touch_msgs.ForceTrace, "/touch/force_trace", traces.append, 10)
    node.create_subscription(PoseStamped, COMMAND, commands.append, 100)
    start("-p", "use_sim_time:=true")
    c = ask(_target(11))
    assert c.status == Contact.CONTACT, c.reason
    assert arm.commands > 0
    stamp = c.header.stamp.sec + 1e-9 * c.header.stamp.nanosec
    assert 1000.0 < stamp < sim_t[0] + 1.0, stamp  # the /clock time, not the wall's 1.8e9 s
    assert spin_until(executor, lambda: bool(traces), TIMEOUT), "no force trace"
    tr = traces[-1]
    assert tr.target_id == 11 and tr.header.stamp == c.header.stamp
    assert tr.force[-1] > 4.0 and tr.time[-1] == pytest.approx(0.0, abs=1e-6)
    cmd = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in commands]
    assert cmd and all(0.0 <= t < sim_t[0] + 1.0 for t in cmd), (min(cmd), max(cmd))


def test_target_and_feedback_in_the_wrong_frame_fault_naming_both(rig):
    node, executor, contacts, start, ask, spin_until = rig
    StandInArm(node, frame="world")
    start()
    c = ask(_target(1, frame="panda_link0"))
    assert c.status == Contact.FAULT
    assert "'panda_link0'" in c.reason and "'fr3_link0'" in c.reason
    c = ask(_target(2))
    assert c.status == Contact.FAULT
    assert "'world'" in c.reason and "'fr3_link0'" in c.reason and POSE in c.reason


def test_no_feedback_faults_after_2_s_naming_the_topic(rig):
    node, executor, contacts, start, ask, spin_until = rig
    start()  # no arm at all
    c = ask(_target(3))
    assert c.status == Contact.FAULT
    assert POSE in c.reason and "no publisher" in c.reason


def test_reliable_subscriber_to_best_effort_feedback_is_named_as_a_qos_mismatch(rig):
    node, executor, contacts, start, ask, spin_until = rig
    StandInArm(node)  # best-effort, as franka_ros2 >= 3.3.0
    start("-p", "feedback_reliability:=reliable")
    c = ask(_target(4))
    assert c.status == Contact.FAULT
    assert "QoS mismatch" in c.reason and WRENCH in c.reason


def test_shutdown_mid_touch_holds_the_measured_pose_and_exits(rig):
    node, executor, contacts, start, ask, spin_until = rig
    arm = StandInArm(node)
    sent = []
    node.create_subscription(PoseStamped, COMMAND, sent.append, 100)
    proc = start()
    pub = node.create_publisher(ProbeTarget, "/touch/probe_target", 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0, TIMEOUT)
    pub.publish(_target(9))
    assert spin_until(executor, lambda: len(sent) > 100, TIMEOUT)  # moving
    proc.send_signal(signal.SIGINT)
    assert spin_until(executor, lambda: proc.poll() is not None, TIMEOUT)
    assert proc.returncode == 0
    spin_until(executor, lambda: False, 0.5)  # the last commands arrive
    last = sent[-1].pose.position
    held_tip = np.array([last.x, last.y, last.z]) + R_DOWN @ OFFSET
    assert np.linalg.norm(held_tip - arm.arm.p) < 1e-3  # the arm stays where it was stopped
    assert 9 not in [c.target_id for c in contacts]  # no answer from a stopped executor


def _parameters(node, executor, spin_until, names):
    """The executor's parameter values, asked through its get_parameters service."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    client = node.create_client(GetParameters, "/touch_executor/get_parameters")
    assert spin_until(executor, client.service_is_ready, TIMEOUT), "no get_parameters service"

    # "ready" means the request reached a server; its reply can still be lost while the
    # server's response writer has not yet discovered this client's reader (volatile DDS
    # topics): ask again until one reply comes (the request only reads)
    def ask():
        return client.call_async(GetParameters.Request(names=names))

    future = call_with_retry(executor, spin_until, ask, TIMEOUT, per_try=2.0)
    assert future is not None, "no reply from get_parameters"
    values = [parameter_value_to_python(v) for v in future.result().values]
    return dict(zip(names, values, strict=True))


def test_preset_by_name_sets_the_defaults_and_overrides_still_win(
    ros_env, rclpy_context, spin_until
):
    import yaml

    path = PRESET.parent / "cartesian_controllers.yaml"
    preset = yaml.safe_load(path.read_text())["touch_executor"]["ros__parameters"]
    cmd = [tool("touch_executor"), "--ros-args", "-p", "preset:=cartesian_controllers"]
    cmd += ["-p", "command_rate:=250.0"]
    proc = subprocess.Popen(
        cmd, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    node = rclpy.create_node("preset_tester", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    try:
        names = ["command_topic", "wrench_topic", "wrench_in_tool", "rotational_stiffness"]
        got = _parameters(node, executor, spin_until, names + ["command_rate", "preset"])
        for name in names:
            assert got[name] == preset[name], name
        assert got["command_rate"] == 250.0 != preset["command_rate"]  # the override
        assert got["preset"] == "cartesian_controllers"
    finally:
        node.destroy_node()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, out
    assert f"preset {path}" in out, out


def test_unknown_preset_exits_2_naming_the_known_ones(ros_env):
    cmd = [tool("touch_executor"), "--ros-args", "-p", "preset:=ur5e"]
    p = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "unknown robot preset 'ur5e'" in p.stderr and "franka_ros2" in p.stderr, p.stderr


@pytest.mark.parametrize("exe", ["touch_executor", "sim_node"])
def test_a_bad_preset_value_exits_2_naming_key_value_and_what_is_allowed(ros_env, tmp_path, exe):
    """The executor and the sim's low-level mode read one checked RobotPreset: a typo in the
    wrench sign is refused by both (the sim used to read it as by_robot)."""
    import yaml

    doc = yaml.safe_load(PRESET.read_text())
    doc["touch_executor"]["ros__parameters"]["wrench_sign"] = "on-robot"
    bad = tmp_path / "typo.yaml"
    bad.write_text(yaml.safe_dump(doc))
    which = "preset" if exe == "touch_executor" else "interface"
    cmd = [tool(exe), "--ros-args", "-p", f"{which}:={bad}"]
    if exe == "sim_node":
        cmd += ["-p", "real_time_factor:=1.0"]
    p = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    line = f"{bad}: wrench_sign = 'on-robot': one of on_robot, by_robot"
    assert line in p.stderr, p.stderr
    # an override on the command line is checked as well
    cmd = [tool("touch_executor"), "--ros-args", "-p", "preset:=franka_ros2"]
    p = subprocess.run(
        cmd + ["-p", "feedback_reliability:=best-effort"],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2 and "feedback_reliability = 'best-effort'" in p.stderr, p.stderr
