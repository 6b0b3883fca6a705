"""Robot presets: ``config/robots/<name>.yaml``, the touch_executor's settings for one robot.

A preset is a ROS 2 params file (``touch_executor: {ros__parameters: ...}``) naming the
robot's topics, QoS, frames and limits, and the gains its Cartesian controller is set to
(docs/real-robot.md). :class:`RobotPreset` is that file read and checked, ROS-free: every
key has a type and a range (or a set of names), a bad one is a ``ValueError`` of one line
naming the file, the key, the value and what is allowed. The touch_executor reads it
(``preset:=<name>``, its command-line overrides applied on top: :meth:`RobotPreset.from_values`)
and so does the sim's low-level mode (``interface:=<name>``), which plays that controller. A
bare name is looked up in ``config_dir()/robots`` (the source checkout, or
``share/touch_localization/config/robots`` of a colcon or pip install: docs/ARCHITECTURE.md,
"Where installed data is found").
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import yaml

from touch_localizer.core.frames import rotation_from_quaternion
from touch_localizer.core.share_dirs import config_dir
from touch_localizer.executor.motion import MotionConfig
from touch_localizer.executor.preset_fields import FIELDS, check_value
from touch_localizer.executor.streamed_robot import SafetyLimits

NODE = "touch_executor"
#: N/m across the approach that MotionConfig's sweep lags are tuned for (the sim's
#: controller, touch_sim_fr3.controller.ImpedanceGains.k_lateral)
SWEEP_LAG_STIFFNESS = 20000.0
#: the factor that turns the wrench feedback into the force the tool exerts
WRENCH_SIGNS = {"on_robot": -1.0, "by_robot": 1.0}


def presets_dir() -> Path:
    return Path(config_dir()) / "robots"


def known_presets() -> list[str]:
    d = presets_dir()
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


def preset_path(name_or_path: str) -> Path:
    """A bare name -> ``presets_dir()/<name>.yaml``; a path (a separator or .yaml) as is."""
    s = str(name_or_path)
    if not s:
        raise ValueError(f"no robot preset given: use one of {known_presets()} or a .yaml path")
    p = Path(s)
    if "/" not in s and not s.endswith((".yaml", ".yml")):
        p = presets_dir() / f"{s}.yaml"
        if not p.is_file():
            raise ValueError(
                f"unknown robot preset {s!r}: use one of {known_presets()} "
                f"(in {presets_dir()}) or a .yaml path"
            )
    if not p.is_file():
        raise ValueError(f"robot preset file {p} does not exist")
    return p


def load_preset(name_or_path: str) -> dict:
    """The ``touch_executor`` ros__parameters of a preset (by name or path), as written."""
    p = preset_path(name_or_path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read robot preset {p}: {exc}") from None
    params = (doc or {}).get(NODE, {}) if isinstance(doc, dict) else None
    params = params.get("ros__parameters") if isinstance(params, dict) else None
    if not isinstance(params, dict):
        raise ValueError(f"{p}: expected '{NODE}: {{ros__parameters: {{...}}}}'")
    return dict(params)


@dataclasses.dataclass(frozen=True)
class RobotPreset:
    """The touch_executor's settings, every one checked (``preset_fields.FIELDS``: name,
    default, what it means, what is allowed). Vectors are tuples of floats."""

    command_topic: str
    pose_topic: str
    wrench_topic: str
    feedback_reliability: str
    command_reliability: str
    base_frame: str
    wrench_frame: str
    wrench_in_tool: bool
    sensor_orientation: tuple
    wrench_sign: str
    tip_offset: tuple
    tip_radius: float
    tool_orientation: tuple
    feedback_rate: float
    command_rate: float
    approach_stiffness: float
    lateral_stiffness: float
    rotational_stiffness: float
    workspace_min: tuple
    workspace_max: tuple
    max_command_speed: float
    max_step: float
    max_angular_speed: float
    force_limit: float
    reverse_force_limit: float
    reflex_threshold: float
    watchdog: float
    startup_timeout: float
    move_speed: float
    retract_speed: float
    settle_time: float
    retract_lift: float
    move_acceleration: float
    move_jerk: float
    settle_tolerance: float
    settle_hold: float
    descent_lead: float
    debounce_time: float
    retract_tolerance: float
    max_tracking_error: float
    source: str = "defaults"  # where the values come from, for messages

    # ---- building -------------------------------------------------------------------------------
    @classmethod
    def defaults(cls) -> dict:
        """{name: default} of every setting (the node's parameter defaults)."""
        return {name: f.default for name, f in FIELDS.items()}

    @classmethod
    def from_file(cls, name_or_path: str) -> RobotPreset:
        """The preset file's values (the defaults for keys it leaves out), checked."""
        p = preset_path(name_or_path)
        return cls.from_values(load_preset(str(p)), str(p))

    @classmethod
    def from_values(cls, values: Mapping, source: str) -> RobotPreset:
        """The defaults with ``values`` in their place, checked; ``source`` names where they
        come from in every message (a file, or the node's parameters)."""
        unknown = sorted(set(values) - set(FIELDS))
        if unknown:
            hints = [difflib.get_close_matches(k, list(FIELDS), n=1) for k in unknown]
            said = ", ".join(
                f"{k!r}" + (f" (did you mean {h[0]!r}?)" if h else "")
                for k, h in zip(unknown, hints, strict=True)
            )
            raise ValueError(f"{source}: unknown key(s) {said}; the keys are {', '.join(FIELDS)}")
        merged = cls.defaults() | dict(values)
        checked = {name: check_value(source, name, merged[name]) for name in FIELDS}
        preset = cls(**checked, source=source)
        preset._check_together()
        return preset

    def _check_together(self) -> None:
        lo, hi = np.asarray(self.workspace_min), np.asarray(self.workspace_max)
        if not np.all(lo < hi):
            raise ValueError(
                f"{self.source}: workspace_min {list(self.workspace_min)} must be below "
                f"workspace_max {list(self.workspace_max)} on every axis"
            )
        if not self.reverse_force_limit < self.force_limit:
            raise ValueError(
                f"{self.source}: reverse_force_limit = {self.reverse_force_limit!r}: must be "
                f"below force_limit ({self.force_limit:g} N)"
            )

    def as_dict(self) -> dict:
        """{name: value} of every setting, vectors as lists (ROS parameter values)."""
        return {
            name: list(v) if isinstance(v, tuple) else v
            for name in FIELDS
            for v in (getattr(self, name),)
        }

    # ---- what the executor makes of it ----------------------------------------------------------
    @property
    def wrench_sign_factor(self) -> float:
        """-1 or +1: turns the wrench feedback into the force the tool exerts."""
        return WRENCH_SIGNS[self.wrench_sign]

    @property
    def sensor_rotation(self) -> np.ndarray:
        return rotation_from_quaternion(self.sensor_orientation)

    @property
    def tool_rotation(self) -> np.ndarray:
        return rotation_from_quaternion(self.tool_orientation)

    @property
    def control_period(self) -> float:
        """s: one control cycle (at most the feedback rate)."""
        return 1.0 / min(self.command_rate, self.feedback_rate)

    def safety_limits(self) -> SafetyLimits:
        """The command checks of the StreamedRobot."""
        return SafetyLimits(
            np.asarray(self.workspace_min),
            np.asarray(self.workspace_max),
            self.max_command_speed,
            self.max_step,
            self.max_angular_speed,
            self.watchdog,
            self.startup_timeout,
            self.reflex_threshold,
        )

    def motion_config(self) -> MotionConfig:
        """The guarded touch's motion settings."""
        lag_scale = max(1.0, SWEEP_LAG_STIFFNESS / self.lateral_stiffness)
        return MotionConfig(
            move_speed=self.move_speed,
            # half the limit: the min-jerk's peak step stays clear of the refusal
            move_angular_speed=0.5 * self.max_angular_speed,
            retract_speed=self.retract_speed,
            settle_time=self.settle_time,
            retract_lift=self.retract_lift,
            move_acceleration=self.move_acceleration,
            move_jerk=self.move_jerk,
            settle_tolerance=self.settle_tolerance,
            settle_hold=self.settle_hold,
            descent_lead=self.descent_lead,
            debounce_time=self.debounce_time,
            max_contact_force=self.force_limit,
            max_move_force=self.force_limit,
            reverse_force_limit=self.reverse_force_limit,
            retract_tolerance=self.retract_tolerance,
            max_tracking_error=self.max_tracking_error,
            # the sweep's climb thresholds are tip lags meaning a lateral push k * lag, set
            # for the sim's k_lateral: on a softer controller, sliding friction alone would
            # read as a step up (0.4 mm is 8 N at 20000 N/m, 0.8 N at 2000 N/m)
            sweep_climb_lag=MotionConfig.sweep_climb_lag * lag_scale,
            sweep_climb_done_lag=MotionConfig.sweep_climb_done_lag * lag_scale,
        )
