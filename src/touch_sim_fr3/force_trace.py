"""The sim's force trace: ``executor.force_trace`` sampled after every physics step (1 ms).

ROS-free. The state topics run at about 100 Hz of wall time while the sim runs many times
faster than real time, so a touch's force rise falls between their samples; the robot
samples every control step while it descends instead (``ForceTraceRecorder``'s docstring).
"""

from __future__ import annotations

import mujoco

from touch_localizer.executor.force_trace import ForceTrace, ForceTraceRecorder
from touch_sim_fr3.robot_model import TIP_SITE

__all__ = ["ForceTrace", "SimForceTrace"]


class SimForceTrace(ForceTraceRecorder):
    def __init__(self, model: mujoco.MjModel, max_samples: int = 5000):
        super().__init__(max_samples)
        self._tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        self._data = self._tip_xpos = None  # the tip site's row of data.site_xpos (a view)

    def sample(self, robot) -> None:
        """After a physics step (cheap when no descent is running): the tared contact force,
        as the trigger reads it, and the tip site's travel."""
        if self.active:
            d = robot.data
            if d is not self._data:  # (each data.site_xpos makes a new view)
                self._data, self._tip_xpos = d, d.site_xpos[self._tip]
            self.add(d.time, robot.contact_wrench()[:3], self._tip_xpos)
