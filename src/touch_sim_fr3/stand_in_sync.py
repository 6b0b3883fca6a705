"""The touch executor's state machine on the sim's low-level robot, in one process, stepped in
lock-step (``executor_bench --in-process``): what the real-robot path costs without ROS, the
machine's load or any transport latency, to tell the controller's share of its time from theirs
(docs/time-to-hole.md, "The real-robot path").

The robot is the one ``sim_node -p interface:=<preset>`` serves (``ros.low_level``): the preset's
stiffness replacing the sim's gains (``config.controller_gains``), no integration, no
measured-velocity friction, the wrench as that mode publishes it; the executor's side is the
touch_executor's: a ``StreamedRobot`` (its command checks, hold integrator and schedule) and a
``GuardedTouch`` with the preset's motion settings. Each control cycle steps the sim by the
feedback samples of one period and hands them to the StreamedRobot, then its cycle runs;
a command reaches the controller at the next sim step, as the low-level mode takes it.
ROS-free.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness
from touch_localizer.executor.preset import RobotPreset
from touch_localizer.executor.streamed_robot import StreamedRobot
from touch_localizer.executor.sweep import execute
from touch_localizer.executor.target import TouchTarget
from touch_sim_fr3.config import SimConfig, controller_gains
from touch_sim_fr3.setup_errors import PublishedWrench


class LockStep(StreamedRobot):
    """A StreamedRobot fed by the sim in its own thread: each cycle first steps the sim by
    one control period, publishing a sample every ``every`` steps."""

    def __init__(self, robot, preset: RobotPreset, feedback_rate: float, setup):
        self.sim_robot = robot
        self.every = max(1, int(round(1.0 / (feedback_rate * robot.dt))))
        self.steps = max(1, int(round(preset.control_period / robot.dt)))
        self.bias = robot.free_wrench if robot.fr3 is None else np.zeros(6)
        self.published = PublishedWrench(setup, robot.tool_pose()[0][2])
        super().__init__(
            lambda p, R: robot.command(p, R),
            preset.control_period,
            np.zeros(3),  # commands and poses of the tip centre itself
            preset.safety_limits(),
            sample_period=1.0 / feedback_rate,
        )
        self._sample()

    def _sample(self) -> None:
        robot = self.sim_robot
        p, R = robot.tool_pose()
        self.on_wrench(self.published(robot.raw_wrench() - self.bias, p[2]))
        self.on_pose(p, R, robot.now())

    def cycle(self, integrate: bool = True):
        for k in range(1, self.steps + 1):
            self.sim_robot.cycle(integrate=False)
            if k % self.every == 0:
                self._sample()
        return super().cycle(integrate)


def run_touches(cfg: SimConfig, preset: RobotPreset, feedback_rate: float, jobs, speed, threshold):
    """(start, approach, max_travel) jobs -> one dict per touch: status, reason, point, sim_s,
    phases (as executor_bench's rows), through the executor on the lock-stepped stand-in."""
    from touch_sim_fr3.sim import Simulation  # MuJoCo loads here

    cfg.gains = controller_gains(preset.as_dict(), cfg.gains)
    sim = Simulation(cfg)
    sim.robot.ctrl.velocity_friction = False  # as ros.low_level
    robot = LockStep(sim.robot, preset, feedback_rate, cfg.setup)
    k = preset.approach_stiffness
    gt = GuardedTouch(
        robot,
        preset.motion_config(),
        ApproachStiffness(k, k),
        preset.tip_radius,
        (np.asarray(preset.workspace_min), np.asarray(preset.workspace_max)),
        orientation=lambda a: preset.tool_rotation,
    )
    rows = []
    for start, a, travel in jobs:
        t0 = robot.now()
        res = execute(gt, TouchTarget(start, a, travel, speed, threshold))
        rows.append(
            {
                "status": res.status,
                "reason": res.reason,
                "point": np.asarray(res.point, float).tolist(),
                "sim_s": robot.now() - t0,
                "phases": dict(res.phases or {}),
            }
        )
    return rows
