"""The settings of a robot preset (``preset.RobotPreset``): for each its default, what it means
(the touch_executor parameter's description) and what is allowed, and the one check of a value.

The defaults are the franka_ros2 preset's (config/robots/franka_ros2.yaml). A check returns
the value in its canonical type (float for numbers, a tuple of floats for vectors; YAML's
``2000`` is an int) or raises ``ValueError``: ``<source>: <key> = <value>: <what is allowed>``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from touch_localizer.core.frames import UNIT_TOLERANCE

# a ROS 2 topic name: optional leading / or ~/, tokens of [A-Za-z0-9_] not starting with a digit
_TOPIC = re.compile(r"^(~/|/)?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")
_FRAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_./-]*$")


@dataclass(frozen=True)
class Field:
    default: object
    text: str  # the parameter's description
    kind: str  # topic, frame, choice, bool, number, vector, quaternion
    low: float | None = None  # numbers: the range (low, high]; low_closed: [low, high]
    high: float | None = None
    low_closed: bool = False
    choices: tuple = ()
    unit: str = ""


def _number(default, text, low, high, unit, low_closed=False) -> Field:
    return Field(default, text, "number", low, high, low_closed, unit=unit)


def _vector(default, text, bound, unit) -> Field:
    return Field(tuple(default), text, "vector", -bound, bound, True, unit=unit)


RELIABILITY = ("best_effort", "reliable")
WRENCH_SIGN_NAMES = ("on_robot", "by_robot")

FIELDS: dict[str, Field] = {
    "command_topic": Field(
        "/cartesian_impedance_example_controller/equilibrium_pose",
        "PoseStamped target of the robot's Cartesian impedance controller",
        "topic",
    ),
    "pose_topic": Field(
        "/franka_robot_state_broadcaster/current_pose",
        "PoseStamped feedback of the controlled frame",
        "topic",
    ),
    "wrench_topic": Field(
        "/franka_robot_state_broadcaster/external_wrench_in_base_frame",
        "WrenchStamped feedback (external wrench)",
        "topic",
    ),
    "feedback_reliability": Field(
        "best_effort",
        "QoS of both feedback topics: best_effort|reliable",
        "choice",
        choices=RELIABILITY,
    ),
    "command_reliability": Field(
        "reliable", "QoS of the command topic: best_effort|reliable", "choice", choices=RELIABILITY
    ),
    "base_frame": Field("fr3_link0", "frame_id of targets, commands and pose feedback", "frame"),
    "wrench_frame": Field("fr3_link0", "frame_id the wrench feedback must carry", "frame"),
    "wrench_in_tool": Field(
        False,
        "true: the wrench is expressed in a frame fixed to the tool (a F/T sensor), rotated "
        "by sensor_orientation; false: in base_frame",
        "bool",
    ),
    "sensor_orientation": Field(
        (0.0, 0.0, 0.0, 1.0),
        "x y z w: sensor frame in the controlled frame (wrench_in_tool only)",
        "quaternion",
    ),
    "wrench_sign": Field(
        "on_robot",
        "on_robot: the wrench is the force ON the robot (libfranka's O_F_ext_hat_K); "
        "by_robot: the force the tool exerts",
        "choice",
        choices=WRENCH_SIGN_NAMES,
    ),
    "tip_offset": _vector(
        (0.0, 0.0, 0.1), "m: probe tip sphere centre in the controlled frame", 1.0, "m"
    ),
    "tip_radius": _number(0.0005, "m: probe tip sphere radius", 0.0, 0.02, "m", True),
    "tool_orientation": Field(
        (1.0, 0.0, 0.0, 0.0),
        "x y z w: controlled frame orientation held during touches (base frame)",
        "quaternion",
    ),
    "feedback_rate": _number(1000.0, "Hz: the robot's pose feedback rate", 0.0, 10000.0, "Hz"),
    "command_rate": _number(
        500.0,
        "Hz: control cycles of the guarded touch, one command each (at most feedback_rate; "
        "a cycle takes the feedback sample one period on)",
        0.0,
        10000.0,
        "Hz",
    ),
    "approach_stiffness": _number(
        2000.0,
        "N/m: the controller's translational stiffness (the setpoint runs 1.5 threshold / K "
        "beyond max_travel)",
        0.0,
        1e5,
        "N/m",
    ),
    "lateral_stiffness": _number(
        2000.0,
        "N/m: the controller's translational stiffness across the approach (the sweep's "
        "climb detection scales with it; the sim's low-level mode plays it)",
        0.0,
        1e5,
        "N/m",
    ),
    "rotational_stiffness": _number(
        100.0,
        "Nm/rad: the controller's rotational stiffness (not used by the touch; the sim's "
        "low-level mode plays it)",
        0.0,
        1e4,
        "Nm/rad",
    ),
    "workspace_min": _vector(
        (0.2, -0.4, 0.0), "m: tip workspace box, lower corner (base frame)", 5.0, "m"
    ),
    "workspace_max": _vector(
        (0.8, 0.4, 0.6), "m: tip workspace box, upper corner (base frame)", 5.0, "m"
    ),
    "max_command_speed": _number(0.3, "m/s: limit of the commanded tip speed", 0.0, 2.0, "m/s"),
    "max_step": _number(0.002, "m: limit of the commanded tip motion per cycle", 0.0, 0.05, "m"),
    "max_angular_speed": _number(
        1.0,
        "rad/s: limit of the commanded tool rotation (max_angular_speed / command_rate per "
        "cycle); the approach moves turn the tool at half of it at most",
        0.0,
        10.0,
        "rad/s",
    ),
    "force_limit": _number(
        30.0, "N: absolute contact force limit (stop, retract, FAULT)", 0.0, 200.0, "N"
    ),
    "reverse_force_limit": _number(
        3.0,
        "N: a force AGAINST the approach beyond this, lasting debounce_time while descending, "
        "is a FAULT (the wrench sign looks reversed; or the wrench drifts): above the wrench "
        "estimate's noise and its bias change along a descent, below the 4 N a touch presses",
        0.0,
        200.0,
        "N",
    ),
    "reflex_threshold": _number(
        0.0,
        "N: the robot's upper Cartesian collision force threshold as set on it (franka: "
        "set_force_torque_collision_behavior; franka_ros2's examples: 40 N); a feedback stop "
        "right after a wrench at it is reported as the robot's reflex; 0: the robot has none",
        0.0,
        1000.0,
        "N",
        True,
    ),
    "watchdog": _number(0.1, "s without pose or wrench feedback: hold and FAULT", 0.0, 10.0, "s"),
    "startup_timeout": _number(
        2.0, "s to wait for first feedback before a FAULT naming the topic", 0.0, 600.0, "s"
    ),
    "move_speed": _number(0.1, "m/s: peak speed of the approach moves", 0.0, 1.0, "m/s"),
    "retract_speed": _number(0.05, "m/s: peak speed of the retract", 0.0, 1.0, "m/s"),
    "settle_time": _number(0.2, "s: rest before the tare", 0.0, 10.0, "s", True),
    "retract_lift": _number(
        0.0,
        "m: a touch backs out this far above where the tip stopped (or to its start, if "
        "nearer) and the next move rises from there; 0: back to the level the tip came over "
        "at, with the retract's catch-up check (MotionConfig.retract_lift)",
        0.0,
        0.05,
        "m",
        True,
    ),
    "move_acceleration": _number(
        0.0,
        "m/s^2: a move shorter than 0.15 s allows at this peak acceleration takes only as "
        "long as that; 0: every move at least 0.15 s (MotionConfig.move_acceleration)",
        0.0,
        20.0,
        "m/s^2",
        True,
    ),
    "move_jerk": _number(
        0.0,
        "m/s^3: ... and at this peak jerk, which a short move at a higher move_acceleration "
        "exceeds first (the controller's torque-rate limit bounds it); 0: no jerk bound "
        "(MotionConfig.move_jerk)",
        0.0,
        10000.0,
        "m/s^3",
        True,
    ),
    "settle_tolerance": _number(
        0.0,
        "m: the settle after a move ends once the tip has stayed this close to its setpoint "
        "for settle_hold, at most settle_time; 0: the whole settle_time "
        "(MotionConfig.settle_tolerance)",
        0.0,
        0.01,
        "m",
        True,
    ),
    "settle_hold": _number(
        0.01, "s the tip must stay within settle_tolerance to end the settle", 0.0, 1.0, "s"
    ),
    "descent_lead": _number(
        0.004,
        "m: the stiff approach stops this far above the target's start, the compliant descent "
        "at the approach speed covers the rest (the localizer's start is only "
        "approach_clearance above the face; a fixed-gain controller overshoots its stiff moves)",
        0.0,
        0.05,
        "m",
        True,
    ),
    "debounce_time": _number(0.01, "s the force must stay above the threshold", 0.0, 1.0, "s"),
    "retract_tolerance": _number(
        0.002,
        "m: the tip must be back this close to the start after a retract (a soft "
        "controller's static error against friction)",
        0.0,
        0.05,
        "m",
    ),
    "max_tracking_error": _number(0.02, "m: a larger tip tracking error is a FAULT", 0.0, 0.2, "m"),
}


def allowed(f: Field) -> str:
    """What a field allows, in words."""
    if f.kind == "topic":
        return "a ROS topic name (e.g. /controller/topic)"
    if f.kind == "frame":
        return "a non-empty frame id"
    if f.kind == "choice":
        return "one of " + ", ".join(f.choices)
    if f.kind == "bool":
        return "true or false"
    if f.kind == "quaternion":
        return f"4 numbers x y z w of a unit quaternion (norm within {UNIT_TOLERANCE:g} of 1)"
    lo = "[" if f.low_closed else "("
    rng = f"{lo}{f.low:g}, {f.high:g}] {f.unit}".rstrip()
    if f.kind == "vector":
        return f"3 finite numbers, each in {rng}"
    return f"a number in {rng}"


def check_value(source: str, name: str, value):
    """``value`` of setting ``name`` in its canonical type; ValueError if not allowed."""
    f = FIELDS[name]
    out = _canonical(f, value)
    if out is None:
        raise ValueError(f"{source}: {name} = {value!r}: {allowed(f)}")
    return out


def _canonical(f: Field, v):
    """The value in its canonical type, or None when it is not allowed."""
    if f.kind in ("topic", "frame"):
        ok = isinstance(v, str) and (_TOPIC if f.kind == "topic" else _FRAME).match(v)
        return v if ok and "//" not in v else None
    if f.kind == "choice":
        return v if isinstance(v, str) and v in f.choices else None
    if f.kind == "bool":
        return v if isinstance(v, bool) else None
    if f.kind == "number":
        x = _float(v)
        return x if x is not None and _in_range(f, x) else None
    n = 4 if f.kind == "quaternion" else 3
    if not isinstance(v, (list, tuple)) or len(v) != n:
        return None
    xs = [_float(x) for x in v]
    if any(x is None for x in xs):
        return None
    if f.kind == "quaternion":
        return tuple(xs) if abs(float(np.linalg.norm(xs)) - 1.0) <= UNIT_TOLERANCE else None
    return tuple(xs) if all(_in_range(f, x) for x in xs) else None


def _float(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    x = float(v)
    return x if math.isfinite(x) else None


def _in_range(f: Field, x: float) -> bool:
    above = x >= f.low if f.low_closed else x > f.low
    return above and x <= f.high
