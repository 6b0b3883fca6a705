"""RobotPreset: a robot preset read and checked, every key (types, ranges, names, unit
quaternions), each bad value a one-line error naming the file, the key, the value and what is
allowed; the one source the executor node and the sim's low-level mode read."""

import math

import numpy as np
import pytest
import yaml

from touch_localizer.executor.preset import RobotPreset, known_presets, load_preset
from touch_localizer.executor.preset_fields import FIELDS


def _preset_file(tmp_path, **values):
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump({"touch_executor": {"ros__parameters": values}}))
    return path


@pytest.mark.parametrize("name", ["cartesian_controllers", "franka_ros2"])
def test_shipped_presets_are_valid_and_hold_their_values(name):
    assert name in known_presets()
    p = RobotPreset.from_file(name)
    raw = load_preset(name)
    for key, value in raw.items():
        got = getattr(p, key)
        assert list(got) == value if isinstance(got, tuple) else got == value, key
    assert p.source.endswith(f"{name}.yaml")
    assert p.wrench_sign_factor == -1.0  # both read the force ON the robot
    assert np.allclose(p.tool_rotation @ [0, 0, 1], [0, 0, -1])  # the tool's z points down


def test_defaults_are_valid_and_a_partial_file_keeps_them(tmp_path):
    p = RobotPreset.from_file(str(_preset_file(tmp_path, approach_stiffness=900)))
    assert p.approach_stiffness == 900.0 and isinstance(p.approach_stiffness, float)
    assert p.tip_offset == FIELDS["tip_offset"].default
    assert RobotPreset.from_values({}, "defaults").as_dict()["tip_offset"] == [0.0, 0.0, 0.1]


@pytest.mark.parametrize(
    "key, value, allowed",
    [
        ("wrench_sign", "on-robot", "one of on_robot, by_robot"),
        ("wrench_sign", 1, "one of on_robot, by_robot"),
        ("feedback_reliability", "best-effort", "one of best_effort, reliable"),
        ("command_reliability", "RELIABLE", "one of best_effort, reliable"),
        ("wrench_in_tool", "yes", "true or false"),
        ("tool_orientation", [1.0, 0.0, 0.0, 0.1], "unit quaternion"),
        ("sensor_orientation", [0.0, 0.0, 1.0], "unit quaternion"),
        ("tip_offset", [0.0, 0.0, math.nan], "3 finite numbers"),
        ("tip_offset", [0.0, 0.0], "3 finite numbers"),
        ("tip_offset", [0.0, 0.0, 2.0], "each in [-1, 1] m"),
        ("tip_radius", -0.001, "a number in [0, 0.02] m"),
        ("approach_stiffness", 0.0, "a number in (0, 100000] N/m"),
        ("approach_stiffness", "stiff", "a number in (0"),
        ("force_limit", True, "a number in (0, 200] N"),
        ("watchdog", math.inf, "a number in (0, 10] s"),
        ("feedback_rate", -1, "a number in (0, 10000] Hz"),
        ("command_topic", "", "a ROS topic name"),
        ("pose_topic", "/a//b", "a ROS topic name"),
        ("wrench_topic", "/franka/2wrench", "a ROS topic name"),
        ("base_frame", "", "a non-empty frame id"),
    ],
)
def test_a_bad_value_names_the_file_the_key_the_value_and_what_is_allowed(
    tmp_path, key, value, allowed
):
    path = _preset_file(tmp_path, **{key: value})
    with pytest.raises(ValueError) as err:
        RobotPreset.from_file(str(path))
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {key} = {value!r}: "), msg
    assert allowed in msg, msg


def test_keys_are_checked_together_and_typos_are_named(tmp_path):
    path = _preset_file(tmp_path, workspace_min=[0.3, -0.3, 0.5], workspace_max=[0.7, 0.3, 0.4])
    with pytest.raises(ValueError, match=rf"^{path}: workspace_min .* below workspace_max"):
        RobotPreset.from_file(str(path))
    path = _preset_file(tmp_path, reverse_force_limit=40.0)
    with pytest.raises(ValueError, match=r"reverse_force_limit = 40.0: must be below force_limit"):
        RobotPreset.from_file(str(path))
    path = _preset_file(tmp_path, wrench_sing="by_robot")
    with pytest.raises(
        ValueError, match=r"unknown key\(s\) 'wrench_sing' \(did you mean 'wrench_sign'"
    ):
        RobotPreset.from_file(str(path))


def test_overrides_win_and_are_checked_too():
    base = RobotPreset.from_file("franka_ros2").as_dict()
    p = RobotPreset.from_values(dict(base, wrench_sign="by_robot"), "touch_executor parameters")
    assert p.wrench_sign_factor == 1.0
    with pytest.raises(ValueError, match=r"^touch_executor parameters: tip_radius = -1.0: "):
        RobotPreset.from_values(dict(base, tip_radius=-1.0), "touch_executor parameters")


def test_settings_made_from_a_preset():
    p = RobotPreset.from_file("franka_ros2")
    m, lim = p.motion_config(), p.safety_limits()
    assert m.max_contact_force == p.force_limit and m.reverse_force_limit == p.reverse_force_limit
    assert m.descent_lead == p.descent_lead and m.debounce_time == p.debounce_time
    assert np.allclose(lim.workspace_min, p.workspace_min) and lim.watchdog == p.watchdog
    assert p.control_period == pytest.approx(1 / 500)  # the command rate, below the feedback's


def test_a_real_robot_preset_keeps_its_motions_unless_it_sets_the_faster_ones(tmp_path):
    for name in ("cartesian_controllers", "franka_ros2"):
        m = RobotPreset.from_file(name).motion_config()
        assert m.retract_lift == 0.0 and m.move_acceleration == 0.0, name
        assert m.move_jerk == 0.0 and m.settle_tolerance == 0.0, name
    sim_moves = {
        "retract_lift": 0.001,
        "move_acceleration": 5.0,
        "move_jerk": 400.0,
        "settle_tolerance": 5e-5,
        "settle_hold": 0.02,
    }
    faster = RobotPreset.from_file(str(_preset_file(tmp_path, **sim_moves))).motion_config()
    assert {k: getattr(faster, k) for k in sim_moves} == sim_moves
