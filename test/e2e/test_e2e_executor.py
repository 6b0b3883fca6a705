"""touch_executor against the sim's low-level mode, each in its own process: touches through
franka_ros2's topics, and the executor's faults on the real path (sim feedback stopped
mid-touch, a threshold above the force limit, workspace box); and the demo through the executor."""

import json
import re
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from helpers import node_argv, popen, stop_process
from one_clock import check_one_clock

rclpy = pytest.importorskip("rclpy")
touch_msgs = pytest.importorskip("touch_msgs.msg")
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402

Contact, ProbeTarget = touch_msgs.Contact, touch_msgs.ProbeTarget
REPO = Path(__file__).resolve().parents[2]
PRESET = REPO / "config" / "robots" / "franka_ros2.yaml"
COMMAND = "/cartesian_impedance_example_controller/equilibrium_pose"
POSE = "/franka_robot_state_broadcaster/current_pose"
WRENCH = "/franka_robot_state_broadcaster/external_wrench_in_base_frame"
START_TIMEOUT = 120.0  # s: MuJoCo + Pinocchio load on a shared machine
ANSWER_TIMEOUT = 60.0
HOUSING = 0.05 + 0.008  # m: audio_socket's housing top with the sim's default base height


def _target(tid, x=0.5, y=0.0, z=0.065, threshold=4.0, travel=0.03):
    t = ProbeTarget()
    t.header.frame_id = "fr3_link0"
    t.target_id = tid
    t.mode = ProbeTarget.MODE_TOUCH
    t.start.x, t.start.y, t.start.z = float(x), float(y), float(z)
    t.approach.z = -1.0
    t.max_travel = float(travel)
    t.approach_speed = 0.015
    t.force_threshold = float(threshold)
    return t


def test_executor_on_the_sim_touches_and_faults_safely(ros_env, rclpy_context, spin_until):
    # exact heights, and the force limit below the fr3 profile's reflex: the ideal profile
    sim_cmd = node_argv(
        "sim_node", interface="franka_ros2", real_time_factor=1.0, robot_profile="ideal"
    )
    # startup_timeout 20 s: this process seeing the sim's feedback does not mean the
    # executor's discovery has (a loaded run's first target faulted "no publisher" after the
    # preset's 2 s); that rule is test_touch_executor_node.py's. The 100 ms watchdog stays.
    ex_cmd = node_argv("touch_executor", params_file=PRESET, startup_timeout=20.0)
    procs = [popen(c, ros_env) for c in (sim_cmd, ex_cmd)]
    sim = procs[0]
    node = rclpy.create_node("executor_e2e", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    contacts, commands = {}, []
    node.create_subscription(
        Contact,
        "/touch/contact",
        lambda m: contacts.__setitem__(m.target_id, (m, time.monotonic())),
        10,
    )
    command_sub = node.create_subscription(
        PoseStamped, COMMAND, lambda m: commands.append(time.monotonic()), 100
    )
    pub = node.create_publisher(ProbeTarget, "/touch/probe_target", 10)
    # the sim's feedback, best-effort as franka_robot_state_broadcaster offers it
    feedback = Counter()
    for topic, kind in ((POSE, PoseStamped), (WRENCH, WrenchStamped)):
        node.create_subscription(
            kind, topic, lambda m, t=topic: feedback.update([t]), qos_profile_sensor_data
        )

    def ask(msg):
        pub.publish(msg)
        assert spin_until(executor, lambda: msg.target_id in contacts, ANSWER_TIMEOUT)
        return contacts[msg.target_id][0]

    try:
        # up when the executor listens, the sim's controller target has a subscriber, and the
        # sim's feedback streams reach this node and the executor (discovery under load can
        # lag the sim's start by seconds; the executor's 2 s no-feedback rule is for a robot
        # that never answers, not for one still being discovered)
        assert spin_until(
            executor,
            lambda: (
                pub.get_subscription_count() > 0
                and len(node.get_publishers_info_by_topic(COMMAND)) > 0
                and node.count_subscribers(COMMAND) > 1
                and node.count_subscribers(POSE) > 1
                and node.count_subscribers(WRENCH) > 1
                and feedback[POSE] > 0
                and feedback[WRENCH] > 0
            ),
            START_TIMEOUT,
        ), "sim_node / touch_executor did not come up"
        c = ask(_target(1, y=0.012))
        assert c.status == Contact.CONTACT, c.reason
        assert c.point.z == pytest.approx(HOUSING, abs=20e-6) or c.point.z == pytest.approx(
            0.05, abs=20e-6
        )

        # sim feedback stopped mid-touch: FAULT within 0.3 s, the executor holds
        n = len(commands)
        pub.publish(_target(2, y=0.012))
        assert spin_until(executor, lambda: len(commands) > n + 200, ANSWER_TIMEOUT)  # moving
        # stop listening to the 1 kHz commands: a backlog would delay the Contact's callback
        node.destroy_subscription(command_sub)
        sim.send_signal(signal.SIGSTOP)
        stopped = time.monotonic()
        try:
            assert spin_until(executor, lambda: 2 in contacts, 5.0)
        finally:
            sim.send_signal(signal.SIGCONT)
        c, at = contacts[2]
        assert c.status == Contact.FAULT and "watchdog" in c.reason, c.reason
        # Not before the 100 ms watchdog, by the executor's own clock when it decided (the
        # reason gives the feedback's age then). How soon after it is the OS's: a loaded
        # machine left the executor unscheduled for 1.1 s once, so the bound in time is
        # checked on a virtual clock (test_streamed_robot.py, within 0.3 s), and here the
        # FAULT's arrival only by the 5 s wait above.
        age_ms = float(re.search(r"for (\d+) ms", c.reason).group(1))
        assert age_ms >= 100, c.reason
        assert at - stopped < 5.0
        c = ask(_target(3, y=0.012))  # and the next touch works
        assert c.status == Contact.CONTACT, c.reason

        # From here: the commands of target 3's retract (answered at its trigger, so its
        # retract follows the Contact and the next targets wait for it), then none.
        moves = []

        def on_command(m):
            moves.append((m.pose.position.x, m.pose.position.z))

        node.create_subscription(PoseStamped, COMMAND, on_command, 100)
        c = ask(_target(4, y=0.012, threshold=45.0, travel=0.02))  # above the 30 N limit
        assert c.status == Contact.FAULT, c.reason
        assert "force_threshold 45 N is not below the force limit 30 N" in c.reason, c.reason
        assert "force_limit" in c.reason
        c = ask(_target(5, x=0.9))  # outside the preset's workspace box
        assert c.status == Contact.FAULT and "outside the workspace" in c.reason
        spin_until(executor, lambda: False, 0.3)
        # both refused before any motion: the commands only rose (the retract) over target 3,
        # no descent for target 4 (it would press 20 mm down), no move to x = 0.9 m
        if moves:
            x, z = np.array(moves).T
            assert np.max(np.abs(x - x[0])) < 1e-3
            assert np.max(np.maximum.accumulate(z) - z) < 1e-3
    finally:
        node.destroy_node()
        sim.send_signal(signal.SIGCONT)  # if a failure left it stopped
        for p in procs:
            stop_process(p, signal.SIGINT, timeout=20)


@pytest.mark.parametrize("robot", ["franka_ros2", "cartesian_controllers"])
def test_demo_through_the_executor_finds_the_hole(tmp_path, robot, ros_env):
    out = tmp_path / "demo"
    p = subprocess.run(
        [
            "bash",
            str(REPO / "scripts" / "demo.sh"),
            "--robot",
            robot,
            "--seed",
            "21",
            "--method",
            "alg1",
            "--out",
            str(out),
            "--no-plot",
        ],
        cwd=tmp_path,
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    line = json.loads(p.stdout.strip().splitlines()[-1])
    assert line["success"], p.stdout[-3000:]
    assert line["error_mm"] < 1.0
    from rosbags.highlevel import AnyReader

    with AnyReader([out / "run.mcap"]) as reader:
        counts = Counter(c.topic for c, _t, _raw in reader.messages())
    preset = (REPO / "config" / "robots" / f"{robot}.yaml").read_text()
    for key in ("command_topic", "pose_topic", "wrench_topic"):
        topic = preset.split(f'{key}: "', 1)[1].split('"', 1)[0]
        assert counts[topic] > 0, (topic, counts)
    # one clock: the executor's topics, the sim's and the localizer's all on sim time, and the
    # executor's force traces recorded with their Contacts
    stamped = check_one_clock(out / "run.mcap")
    assert stamped["/touch/force_trace"] == line["touches"], stamped
    assert stamped["/joint_states"] > 0 and stamped["/touch/contact"] == line["touches"]
