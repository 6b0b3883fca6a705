"""The contact phase of a touch at the control rate: time, force along the approach, travel.

ROS-free. The state topics run at about 100 Hz of wall time while the sim runs many times
faster than real time, so a touch's force rise (an impact spike, then the debounced trigger,
touch_robot.MotionConfig.debounce_time) falls between their samples. The robot samples every
control step (1 ms) while it descends instead:
``begin()`` when the compliant descent starts, ``sample()`` after every physics step, ``take()``
once the request is answered. At most ``max_samples`` (the latest) are kept, so a long
travel cannot grow the trace without bound; the trigger is always at its end.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from touch_sim_fr3.robot_model import TIP_SITE


@dataclass(frozen=True)
class ForceTrace:
    t0: float  # s sim time of the first sample
    time: np.ndarray  # (N,) s since t0
    force: np.ndarray  # (N,) N, tared, against the approach direction (what the trigger reads)
    travel: np.ndarray  # (N,) m, tip travel along the approach from the target's start point

    def __len__(self) -> int:
        return len(self.time)


class ForceTraceRecorder:
    def __init__(self, model: mujoco.MjModel, max_samples: int = 5000):
        self._tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        self._samples: deque[tuple[float, float, float]] = deque(maxlen=max_samples)
        self._active = False
        self._a = np.zeros(3)
        self._start = np.zeros(3)

    def begin(self, start, approach) -> None:
        """A descent starts: the tip's start point and approach direction (robot frame)."""
        self._samples.clear()
        self._a = np.asarray(approach, dtype=float).copy()
        self._start = np.asarray(start, dtype=float).copy()
        self._active = True

    def sample(self, robot) -> None:
        """After a physics step (cheap when no descent is running)."""
        if not self._active:
            return
        f = float(robot.contact_wrench()[:3] @ self._a)  # tared, as the trigger reads it
        travel = float((robot.data.site_xpos[self._tip] - self._start) @ self._a)
        self._samples.append((float(robot.data.time), f, travel))

    def stop(self) -> None:
        """The descent ended (trigger or end of travel): the trace is complete."""
        self._active = False

    def take(self) -> ForceTrace | None:
        """The trace of the last descent (None if there was none since the last take)."""
        self._active = False
        if not self._samples:
            return None
        t, f, s = (np.array(c) for c in zip(*self._samples, strict=True))
        self._samples.clear()
        return ForceTrace(t0=float(t[0]), time=t - t[0], force=f, travel=s)
