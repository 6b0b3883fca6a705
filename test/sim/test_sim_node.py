"""sim_node in its own process answers ProbeTargets over topics, survives FAULTs, publishes
its state and ground truth, the arm's transforms and model, and each touch's force trace."""

import math
import subprocess

import pytest
from helpers import tool

rclpy = pytest.importorskip("rclpy")
touch_msgs = pytest.importorskip("touch_msgs.msg")
import numpy as np  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

Contact, ProbeTarget = touch_msgs.Contact, touch_msgs.ProbeTarget
ForceTrace = touch_msgs.ForceTrace
START_TIMEOUT = 90.0  # s: MuJoCo + Pinocchio load on a shared machine
ANSWER_TIMEOUT = 30.0  # s per target (a touch takes well under 1 s of wall time at RTF 0)
BASE = 0.05


def _target(tid, x, y, z, mode=ProbeTarget.MODE_TOUCH):
    t = ProbeTarget()
    t.header.frame_id = "fr3_link0"
    t.target_id = tid
    t.mode = mode
    t.start.x, t.start.y, t.start.z = float(x), float(y), float(z)
    t.approach.z = -1.0
    t.max_travel = 0.02
    t.approach_speed = 0.02
    t.force_threshold = 4.0
    return t


def test_node_answers_targets_faults_and_keeps_serving(ros_env, rclpy_context, spin_until):
    exe = tool("sim_node")
    cmd = [
        exe,
        "--ros-args",
        "-p",
        "map_name:=audio_socket",
        "-p",
        "seed:=5",
        "-p",
        f"base_height:={BASE}",
        "-p",
        "guess:=[0.48, 0.02, 0.0]",
        "-p",
        "robot_profile:=ideal",  # exact heights (the fr3 profile's reflex: its own test)
    ]
    proc = subprocess.Popen(
        cmd, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    node = rclpy.create_node("sim_node_tester", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    contacts, holes, joints = {}, [], []
    latched = QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
    )
    node.create_subscription(
        Contact, "/touch/contact", lambda m: contacts.__setitem__(m.target_id, m), 10
    )
    node.create_subscription(PointStamped, "/ground_truth/hole", holes.append, latched)
    node.create_subscription(JointState, "/joint_states", joints.append, 10)
    tf, tips, static, descriptions, traces = {}, {}, [], [], {}

    def stamp_key(header):
        return header.stamp.sec, header.stamp.nanosec

    node.create_subscription(
        TFMessage, "/tf", lambda m: tf.__setitem__(stamp_key(m.transforms[0].header), m), 100
    )
    node.create_subscription(
        PoseStamped, "/probe/tip_pose", lambda m: tips.__setitem__(stamp_key(m.header), m), 100
    )
    node.create_subscription(TFMessage, "/tf_static", static.append, latched)
    node.create_subscription(String, "/robot_description", descriptions.append, latched)
    node.create_subscription(
        ForceTrace, "/touch/force_trace", lambda m: traces.__setitem__(m.target_id, m), 10
    )
    pub = node.create_publisher(ProbeTarget, "/touch/probe_target", 10)
    try:
        up = spin_until(
            executor,
            lambda: (holes and pub.get_subscription_count() > 0) or proc.poll() is not None,
            START_TIMEOUT,
        )
        assert proc.poll() is None, f"sim_node exited early:\n{proc.communicate(timeout=5)[0]}"
        assert up, "sim_node did not come up (ground truth + target subscription)"
        hole = holes[-1].point
        assert hole.z == pytest.approx(BASE + 0.008)  # the rim of the audio socket's hole

        def ask(msg):
            pub.publish(msg)
            got = spin_until(executor, lambda: msg.target_id in contacts, ANSWER_TIMEOUT)
            assert got, f"no Contact for target {msg.target_id}"
            return contacts[msg.target_id]

        c = ask(_target(1, hole.x, hole.y, BASE + 0.011))
        assert c.status == Contact.CONTACT, c.reason
        assert c.point.z == pytest.approx(BASE + 0.002, abs=10e-6)  # hole bottom
        assert c.header.frame_id == "fr3_link0" and c.force > 4.0

        # its descent at the control rate, ending at the trigger the Contact reports
        assert spin_until(executor, lambda: 1 in traces, 5.0), "no force trace for target 1"
        trace = traces[1]
        assert trace.status == Contact.CONTACT and trace.header.frame_id == "fr3_link0"
        assert np.allclose(np.diff(trace.time), 0.001, atol=1e-5) and len(trace.time) > 50
        assert trace.force[-1] == pytest.approx(c.force, rel=1e-6) and trace.force[-1] > 4.0
        assert trace.header.stamp == c.header.stamp and trace.time[-1] == pytest.approx(0.0)
        _check_tf(executor, spin_until, tf, tips, static, descriptions)
        c = ask(_target(2, math.nan, hole.y, BASE + 0.011))
        assert c.status == Contact.FAULT and "non-finite" in c.reason

        c = ask(_target(3, 2.0, 0.0, BASE + 0.011))
        assert c.status == Contact.FAULT and "unreachable" in c.reason

        c = ask(_target(4, hole.x + 0.006, hole.y, BASE + 0.011))  # housing top, still serving
        assert c.status == Contact.CONTACT, c.reason
        assert c.point.z == pytest.approx(BASE + 0.008, abs=10e-6)
        # The same target re-sent is answered again with the same contact, not touched again.
        del contacts[4]
        again = ask(_target(4, hole.x + 0.006, hole.y, BASE + 0.011))
        assert again.header.stamp == c.header.stamp and again.point == c.point
        sweep = _target(5, hole.x - 0.004, hole.y, BASE + 0.011, ProbeTarget.MODE_SWEEP)
        end = PointStamped().point
        end.x, end.y, end.z = hole.x + 0.004, hole.y, BASE + 0.011
        sweep.waypoints = [end]
        sweep.press_force, sweep.sample_spacing, sweep.drop_depth = 3.0, 0.0005, 0.001
        c = ask(sweep)
        assert c.status == Contact.CONTACT, c.reason
        assert c.dropped and len(c.samples) >= 3
        assert c.samples[0].z == pytest.approx(BASE + 0.008, abs=0.1e-3)  # on the housing
        assert joints and len(joints[-1].position) == 7
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate(timeout=10)
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 0, out
    assert "Traceback" not in out, out


@pytest.mark.parametrize("t", [0.0, 0.5, 1.0 - 1e-10, 2.9999999999, 3.0000000001])
def test_stamps_are_the_sim_time_to_the_nanosecond(t):
    from touch_localizer.ros.probe_reply import stamp_of

    s = stamp_of(t)
    assert 0 <= s.nanosec < 10**9 and abs(s.sec + s.nanosec * 1e-9 - t) < 1e-9


def _check_tf(executor, spin_until, tf, tips, static, descriptions):
    """/tf chained from fr3_link0 reaches the tip where /probe/tip_pose (same stamp) puts it;
    /tf_static holds the world and the true map frame; /robot_description the URDF."""
    assert spin_until(executor, lambda: static and descriptions, 5.0), "no latched tf/model"
    frames = {(t.header.frame_id, t.child_frame_id) for t in static[-1].transforms}
    assert frames == {("world", "fr3_link0"), ("fr3_link0", "touch_map_true")}
    assert "<robot" in descriptions[-1].data and "fr3_probe_tip" in descriptions[-1].data
    assert spin_until(executor, lambda: set(tf) & set(tips), 5.0), "no /tf with a tip pose"
    key = max(set(tf) & set(tips))
    T = np.eye(4)
    chain = tf[key].transforms
    assert chain[0].header.frame_id == "fr3_link0" and chain[-1].child_frame_id == "fr3_probe_tip"
    for t in chain:
        step = np.eye(4)
        r, p = t.transform.rotation, t.transform.translation
        step[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
        step[:3, 3] = [p.x, p.y, p.z]
        T = T @ step
    tip = tips[key].pose.position
    # MuJoCo's body poses are those of the step's start: at most one 1 ms step of motion
    assert np.allclose(T[:3, 3], [tip.x, tip.y, tip.z], atol=0.5e-3)


@pytest.mark.parametrize(
    "param, words",
    [
        ("map_name:=no_such_map", "no_such_map"),
        ("tip_radius:=0.5", "tip_radius"),
        ("robot_profile:=fr4", "robot_profile must be one of ideal, fr3"),
        ("fr3.reflex_threshold:=0.0", "fr3.reflex_threshold"),
        ("setup.wrench_sign_flip:=true", "set-up mistakes in the low-level mode only"),
    ],
)
def test_node_bad_settings_exit_2_with_message(ros_env, param, words):
    exe = tool("sim_node")
    proc = subprocess.run(
        [exe, "--ros-args", "-p", param],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=START_TIMEOUT,
    )
    assert proc.returncode == 2
    assert words in proc.stderr and "Traceback" not in proc.stderr + proc.stdout


def test_sim_bench_s_sim_runs_with_its_displacement_error_and_says_so(ros_env, tmp_path):
    from touch_localizer.core.region_map import load_map
    from touch_localizer.processes.stop import stop_process
    from touch_sim_fr3.ros.sim_worker import _wait_line, sim_argv

    p0 = load_map("audio_pin").goal_centroid() + [0.005, 0.0]
    log = tmp_path / "sim.log"
    with open(log, "w") as out:
        argv = sim_argv("audio_pin", p0, 1.2)
        sim = subprocess.Popen(argv, env=ros_env, stdout=out, stderr=subprocess.STDOUT)
    try:
        ready = _wait_line(log, "sim ready", sim, START_TIMEOUT)
    finally:
        stop_process(sim)
    text = log.read_text()
    assert ready, text[-2000:]
    line = next(x for x in text.splitlines() if "sim ready" in x)
    assert "map 'audio_pin'" in line and line.endswith("; error knobs: displacement_scale 1.2")
