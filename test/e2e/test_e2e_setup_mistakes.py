"""A misconfigured robot never yields a success: the sim's low-level mode plays each set-up
mistake of a real robot (``setup.*``, touch_sim_fr3.setup_errors; a noisy wrench is the fr3
profile's ``fr3.wrench_noise``), touch_executor and localizer_node run as on a robot (each
in its own process, franka_ros2's preset), touch-localize sends one goal; the run fails with
a message naming the likely cause and the setting to fix, never a success. Where the mistake
leaves the robot's frame consistent (a lateral tip offset), the hole is found where the robot
must be commanded.

One set of nodes and one goal per mistake, a budget of a few touches: each mistake shows at
the first or second touch. The nodes run as touch-commission's e2e test runs them (half real
time, 250 Hz feedback, a 2 s watchdog): a Python sim on a loaded 2-core machine stalls for
hundreds of ms, and what is checked here is the mistake's message, not the watchdog. What
decides each result is the sim-time signal (the executor's cycles take the feedback by its
stamps), never a wall-clock race.
"""

from __future__ import annotations

import contextlib
import json
import re
from pathlib import Path

import numpy as np
import pytest
from helpers import child, localize_argv, node_argv, stop_process, wait_until

from touch_localizer.core.goal import hole_radius
from touch_localizer.core.region_map import load_map
from touch_localizer.executor.preset import RobotPreset

pytest.importorskip("rclpy")
REPO_CONFIG = Path(__file__).resolve().parents[2] / "config"
PRESET = REPO_CONFIG / "robots" / "franka_ros2.yaml"
START_TIMEOUT = 180.0  # s: MuJoCo + Pinocchio load on a shared machine
RESULT_TIMEOUT = 300.0
RATE = 250.0  # Hz: the sim's feedback and the executor's cycles
# Hz: where the tip's speed decides the message (a drift: the tip moves freely), the
# executor's cycles as the preset's (500 Hz): the 10 ms debounce window is then 5 cycles; at
# 250 Hz it is 2, fewer than descent_watch.MIN_WINDOW, and the free-motion test is skipped
PRESET_RATE = 500.0
TRUE_HOLE = re.compile(r"true hole \(ground truth[^)]*\) \[([^\]]+)\]")


def localize(
    ros_env, tmp_path, sim=None, localizer=None, rate=RATE, **goal
) -> tuple[dict, np.ndarray]:
    """Start the sim (low-level mode, franka_ros2; ``sim``: its settings, dotted names), the
    executor (its cycles and the sim's feedback at ``rate`` Hz) and the localizer
    (``localizer``: its parameters), send one goal (touch-localize's options ``goal``);
    (touch-localize's JSON result, the sim's true hole)."""
    sim_params = {"interface": "franka_ros2", "real_time_factor": 0.5, "feedback_rate": rate}
    sim_params.update(map_name=goal.get("map", "audio_socket"), **(sim or {}))
    exe = {"feedback_rate": rate, "command_rate": rate, "watchdog": 2.0, "startup_timeout": 20.0}
    argvs = {
        "sim": node_argv("sim_node", REPO_CONFIG / "sim.yaml", **sim_params),
        "executor": node_argv("touch_executor", PRESET, use_sim_time=True, **exe),
        "localizer": node_argv(
            "localizer_node", REPO_CONFIG / "localizer.yaml", **(localizer or {})
        ),
    }
    out = tmp_path / "result.json"
    logs = {name: tmp_path / f"{name}.log" for name in argvs}
    with contextlib.ExitStack() as stack:
        procs = [stack.enter_context(_logged(argvs[n], ros_env, logs[n])) for n in argvs]
        wait_until(lambda: "sim ready" in logs["sim"].read_text(), START_TIMEOUT, "the sim")
        goal = {"touch_timeout": 60.0, "server_timeout": 60.0, "max_touches": 8, **goal}
        with child(localize_argv(json_out=out, **goal), ros_env) as cli:
            printed, _ = cli.communicate(timeout=RESULT_TIMEOUT)
        for proc in reversed(procs):
            stop_process(proc)
    hole = TRUE_HOLE.search(logs["sim"].read_text())
    assert hole, logs["sim"].read_text()[-2000:]
    assert out.exists(), printed + logs["executor"].read_text()[-3000:]
    return json.loads(out.read_text()), np.array([float(v) for v in hole.group(1).split(",")])


@contextlib.contextmanager
def _logged(argv, env, path):
    """A child process writing its output to ``path`` (``helpers.child``: killed if it still
    runs at the end)."""
    with open(path, "w") as log, child(argv, env, stdout=log) as proc:
        yield proc


def _failed_naming(res: dict, error: str, words: list[str]) -> None:
    print(f"{res['error']} after {res['touches']} touches: {res['message']}")
    assert not res["success"], res
    assert res["error"] == error, res
    for w in words:
        assert w in res["message"], (w, res["message"])


def test_the_issues_case_a_reversed_wrench_sign_is_a_fault_naming_wrench_sign(ros_env, tmp_path):
    """The wrench published with the opposite sign to the preset, taskboard_connector,
    infogain: the first press faults at the 3 N reverse limit, naming wrench_sign; the goal
    fails (before: NO_CONTACT with -23.8 N, then FOUND after 1 touch, 42 mm off)."""
    res, _ = localize(
        ros_env,
        tmp_path,
        sim={"setup.wrench_sign_flip": True},
        map="taskboard_connector",
        method="infogain",
    )
    _failed_naming(res, "robot_fault", ["wrench sign looks reversed", "wrench_sign"])
    assert res["touches"] <= 1


def test_a_probe_longer_than_tip_offset_is_inconsistent_naming_tip_offset(ros_env, tmp_path):
    """The probe 1.2 mm longer than tip_offset says: every height 1.2 mm high, which no
    surviving hypothesis explains (4 x the map's 0.3 mm tolerance): the localizer ends the
    run at the second touch, naming tip_offset and base_height."""
    res, _ = localize(ros_env, tmp_path, sim={"setup.tip_offset_error": [0.0, 0.0, 0.0012]})
    _failed_naming(
        res, "inconsistent", ["fits no surviving hypothesis", "tip_offset", "base_height"]
    )


SLOW_MISTAKES = {  # mistake: (sim settings, localizer parameters, executor rate, words)
    # the wrench in a frame turned 90 deg about x: the press reads across the approach
    "wrench_frame": (
        {"setup.wrench_rotation": [np.pi / 2, 0.0, 0.0]},
        {},
        RATE,
        ["wrong frame", "wrench_frame", "sensor_orientation"],
    ),
    # a bias growing 1.2 N per mm of descent: read as a press before the face. Not 1.5: the
    # first move ends about 21 mm below where the sim starts, and 1.5 N/mm read 32 N there,
    # over max_move_force (30 N): a 'collision' FAULT on the way at load 11
    "bias_drift_press": (
        {"setup.wrench_drift": 1200.0},
        {},
        PRESET_RATE,
        ["not a contact", "moving freely", "force_threshold"],
    ),
    # ... or as a pull: the reverse limit, with the tip moving freely: a drift, not the sign
    "bias_drift_pull": (
        {"setup.wrench_drift": -1500.0},
        {},
        PRESET_RATE,
        ["drifts as the arm moves", "reverse_force_limit"],
    ),
    # the localizer's force threshold within a noisy wrench's noise (2 N RMS per axis: the
    # executor's std at rest, pooled until it has 20 degrees of freedom, read 1.91-2.53 N;
    # from a 10 ms tare's 2 samples alone it read under 0.17 N in about 1 run of 8, and the
    # run ended 'inconsistent' after a trigger in free air)
    "threshold_in_noise": (
        {"fr3.wrench_noise": 2.0},
        {"force_threshold": 0.5},
        RATE,
        ["within the wrench's noise", "force_threshold"],
    ),
    # ... or not below the executor's 30 N force limit: refused before any motion
    "threshold_over_limit": (
        {},
        {"force_threshold": 35.0},
        RATE,
        ["not below the force limit", "force_limit"],
    ),
}


@pytest.mark.parametrize("mistake", sorted(SLOW_MISTAKES))
def test_each_other_set_up_mistake_is_a_fault_naming_its_cause(ros_env, tmp_path, mistake):
    sim, localizer, rate, words = SLOW_MISTAKES[mistake]
    res, _ = localize(ros_env, tmp_path, sim=sim, localizer=localizer, rate=rate)
    _failed_naming(res, "robot_fault", words)


def test_a_lateral_tip_offset_still_finds_the_hole_where_the_robot_must_go(ros_env, tmp_path):
    """The tip 1.5 mm off-centre in the flange frame: every measured point shifts by the same
    vector R_tool e, commands included, so the robot's frame stays consistent: the reported
    hole, commanded with the same offset, puts the real tip at reported + R_tool e, which
    must lie within the goal's radius of the sim's true hole."""
    e = np.array([0.0015, -0.001, 0.0])
    res, truth = localize(
        ros_env, tmp_path, sim={"setup.tip_offset_error": e.tolist()}, max_touches=40
    )
    assert res["success"], res
    R_tool = RobotPreset.from_file(str(PRESET)).tool_rotation
    reached = np.asarray(res["hole_position"]) + R_tool @ e
    print(
        f"found after {res['touches']} touches: reported hole "
        f"{np.linalg.norm(np.asarray(res['hole_position'])[:2] - truth[:2]) * 1e3:.2f} mm from "
        f"the truth, the tip commanded there {np.linalg.norm(reached[:2] - truth[:2]) * 1e3:.2f} mm"
    )
    assert np.linalg.norm(reached[:2] - truth[:2]) < hole_radius(load_map("audio_socket"))
    # and the reported point itself is off by the offset (what a user sees)
    assert np.linalg.norm(np.asarray(res["hole_position"])[:2] - truth[:2]) > 1e-3
