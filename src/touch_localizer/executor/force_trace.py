"""A touch's descent at the control rate: time, force along the approach, travel.

ROS-free, one recorder for both robots that answer /touch/probe_target: the sim samples it
after every physics step (touch_sim_fr3.force_trace), the touch executor's ``StreamedRobot``
at every control cycle of a compliant descent. The state topics of either run far slower
than a touch's force rise (an impact spike, then the debounced trigger,
``MotionConfig.debounce_time``), so the descent is kept here instead:
``begin()`` when the compliant descent starts, ``add()`` per sample, ``stop()`` at the
trigger or the end of the descent, ``take()`` once the request is answered. At most
``max_samples`` (the latest) are kept, so a long travel cannot grow the trace without
bound; the trigger is always at its end.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ForceTrace:
    t0: float  # s, the robot's clock, of the first sample
    time: np.ndarray  # (N,) s since t0
    force: np.ndarray  # (N,) N, tared, against the approach direction (what the trigger reads)
    travel: np.ndarray  # (N,) m, tip travel along the approach from where the descent started

    def __len__(self) -> int:
        return len(self.time)


class ForceTraceRecorder:
    def __init__(self, max_samples: int = 5000):
        self._samples: deque[tuple[float, float, float]] = deque(maxlen=max_samples)
        self._active = False
        self.approach = np.zeros(3)
        self.start = np.zeros(3)

    @property
    def active(self) -> bool:
        return self._active

    def begin(self, start, approach) -> None:
        """A descent starts: the tip's start point and approach direction (robot frame)."""
        self._samples.clear()
        self.approach = np.asarray(approach, dtype=float).copy()
        self.start = np.asarray(start, dtype=float).copy()
        self._active = True

    def add(self, t: float, force, tip) -> None:
        """One sample while a descent runs: ``force`` (3,) the force the tool exerts (robot
        frame), ``tip`` (3,) the tip centre; nothing when no descent is running."""
        if not self._active:
            return
        a = self.approach
        f = float(np.asarray(force, dtype=float).dot(a))
        travel = float((np.asarray(tip, dtype=float) - self.start).dot(a))
        self._samples.append((float(t), f, travel))

    def stop(self) -> None:
        """The descent ended (trigger or end of travel): the trace is complete."""
        self._active = False

    def take(self, tare=None) -> ForceTrace | None:
        """The trace of the last descent (None if there was none since the last take);
        ``tare`` (3,): a force to subtract from every sample (the touch's tare, when the
        samples were not tared)."""
        self._active = False
        if not self._samples:
            return None
        t, f, s = (np.array(c) for c in zip(*self._samples, strict=True))
        self._samples.clear()
        if tare is not None:
            f = f - float(np.asarray(tare, dtype=float)[:3] @ self.approach)
        return ForceTrace(t0=float(t[0]), time=t - t[0], force=f, travel=s)
