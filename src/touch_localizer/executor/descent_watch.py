"""What a guarded touch's descent watches besides its trigger: the signs of a misconfigured
robot, each a FAULT whose reason names the setting to fix (docs/real-robot.md, "When the
set-up is wrong").

A good descent moves the tip freely at the approach speed until it meets a face; there the
tip stops and the force against it, along the approach, rises to the threshold. A wrong
set-up shows otherwise, and the descent must not read it as a contact or as none:
- a force AGAINST the approach (the tool pulled along it) beyond ``reverse_force_limit``
  for the debounce time: with the tip held back, a press read with the wrench's sign
  reversed (``wrench_sign``); with the tip moving freely, a wrench that drifts;
- a force ACROSS the approach of more than the threshold and ``ACROSS_RATIO`` times the part
  along it, for the debounce time: a wrench in the wrong frame turns a press sideways
  (``wrench_frame``, ``wrench_in_tool``, ``sensor_orientation``);
- the threshold reached with the tip still moving freely (``moving_freely``): no contact
  stops a tip, so the force is a drift, a bias or noise, not a face;
- the tip stopped short of max_travel without reaching the threshold (``blocked``): Contact
  defines NO_CONTACT as "max_travel used up", so this is a FAULT too.
The tip's speed is measured over the debounce window (at least ``MIN_WINDOW`` cycles: fewer
samples cannot tell a stopped tip from one that moved before it stopped, and the freely
moving test is then skipped).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from touch_localizer.executor.motion import MotionConfig
from touch_localizer.executor.result import PressFault

#: a force across the approach this many times the part along it is not a contact's: a
#: sphere on a face or a rim pushes back within its friction cone, and a rim that pushes
#: sideways pushes a compliant tip off it (measured: docs/real-robot.md)
ACROSS_RATIO = 3.0
#: a tip moving at more than this fraction of the approach speed is not stopped by a face
FREE_FRACTION = 0.5
MIN_WINDOW = 3  # cycles
WRENCH_FRAME = "wrench_frame, wrench_in_tool and sensor_orientation"
FRAME_FIX = f"check {WRENCH_FRAME}"


class DescentWatch:
    """One descent's watch (see the module docstring); ``observe`` once per control cycle."""

    def __init__(self, motion: MotionConfig, dt: float, a, threshold: float, speed: float):
        self.m, self.dt, self.a = motion, float(dt), np.asarray(a, float)
        self.threshold, self.speed = float(threshold), float(speed)
        self.n = max(1, int(round(motion.debounce_time / dt)))
        self.window = max(self.n, MIN_WINDOW)
        self._s = deque(maxlen=self.window + 1)  # the tip along the approach, per cycle
        self._reverse = self._across = 0

    def observe(self, f3: np.ndarray, s_tip: float, f: float | None = None) -> None:
        """One cycle: the tared force the tool exerts (3,) and the tip's travel (m); raises
        PressFault for a force against or across the approach that lasts. ``f``: f3 @ a,
        if the caller has it already."""
        self._s.append(float(s_tip))
        if f is None:
            f = float(f3.dot(self.a))
        d = f3 - f * self.a
        across = math.sqrt(d.dot(d))  # |d|, as np.linalg.norm computes it, without its ~3 us
        limit = self.m.reverse_force_limit
        self._reverse = self._reverse + 1 if f < -limit else 0
        big = max(self.threshold, limit)
        self._across = self._across + 1 if across > big and across > ACROSS_RATIO * f else 0
        if self._reverse >= self.n:
            raise PressFault(self._reverse_reason(f))
        if self._across >= self.n:
            raise PressFault(
                f"force across the approach: {across:.1f} N across, {f:.1f} N along for "
                f"{self.n * self.dt * 1e3:.0f} ms while descending (over force_threshold "
                f"{self.threshold:g} N and {ACROSS_RATIO:g} x the part along): the wrench looks "
                f"to be in the wrong frame; {FRAME_FIX}"
            )

    def tip_speed(self, cycles: int) -> float | None:
        """m/s along the approach over the last ``cycles`` cycles (at least MIN_WINDOW), None
        with fewer samples."""
        k = max(int(cycles), MIN_WINDOW)
        if len(self._s) < k:
            return None
        return (self._s[-1] - self._s[-k]) / ((k - 1) * self.dt)

    def moving_freely(self, cycles: int) -> float | None:
        """The tip's speed (m/s) when it moved on at least FREE_FRACTION of the approach
        speed over the last ``cycles`` cycles, else None (or when they are too few to tell,
        fewer than MIN_WINDOW)."""
        if cycles < MIN_WINDOW:
            return None
        v = self.tip_speed(cycles)
        return v if v is not None and v > FREE_FRACTION * self.speed else None

    def check_trigger(self, f: float, noise: float) -> None:
        """At the trigger: a tip still moving freely was not stopped by a face."""
        v = self.moving_freely(self.n)
        if v is None:
            return
        raise PressFault(
            f"not a contact: the force along the approach reached {f:.1f} N (force_threshold "
            f"{self.threshold:g} N) with the tip still moving freely at {v * 1e3:.1f} mm/s: the "
            f"wrench drifts, has a bias or is noisy (std {noise:.2f} N at rest); raise "
            f"force_threshold, or check the wrench (wrench_topic, {WRENCH_FRAME})"
        )

    def _reverse_reason(self, f: float) -> str:
        head = (
            f"force against the approach: {f:.1f} N for {self.n * self.dt * 1e3:.0f} ms while "
            f"descending (limit {self.m.reverse_force_limit:g} N, reverse_force_limit)"
        )
        if self.n < MIN_WINDOW:  # too few cycles to tell a held tip from a moving one
            return (
                f"{head}: the wrench sign looks reversed (a press read as a pull), or the wrench "
                f"drifts as the arm moves: the debounce window ({self.n} cycles) is too short "
                f"to tell a held tip from a moving one (at least {MIN_WINDOW}: debounce_time, "
                f"command_rate); check wrench_sign, or {FRAME_FIX}"
            )
        v = self.moving_freely(self.n)
        if v is not None:
            return (
                f"{head} with the tip moving freely at {v * 1e3:.1f} mm/s: the wrench drifts "
                f"as the arm moves (a model-based estimate's bias changes with the pose); "
                f"raise reverse_force_limit, shorten the descent (descent_lead, the localizer's "
                f"approach_clearance), or check wrench_sign"
            )
        return (
            f"{head} with the tip held back: the wrench sign looks reversed (a press read as "
            f"a pull): check wrench_sign (on_robot: the force ON the robot, libfranka's "
            f"O_F_ext_hat_K; by_robot: the force the tool exerts), or {FRAME_FIX}"
        )

    def blocked(self, f3: np.ndarray, travel: float, max_travel: float) -> PressFault:
        """The FAULT of a tip that stopped ``max_travel - travel`` short without reaching the
        threshold, with the force and the likely cause."""
        f = float(f3 @ self.a)
        d = f3 - f * self.a
        across = math.sqrt(d @ d)  # |d|, as np.linalg.norm computes it, without its ~3 us
        head = (
            f"blocked short of max_travel: the tip stopped {(max_travel - travel) * 1e3:.1f} mm "
            f"short (travel {travel * 1e3:.1f} of {max_travel * 1e3:.1f} mm) with {f:.1f} N "
            f"along the approach and {across:.1f} N across, below force_threshold "
            f"{self.threshold:g} N"
        )
        if across > max(abs(f), self.m.contact_onset_force):
            why = (
                "the force is across the approach: the wrench looks to be in the wrong "
                f"frame; {FRAME_FIX}"
            )
        elif f < -self.m.contact_onset_force:
            why = "the force is against the approach: check wrench_sign"
        elif abs(f) < self.m.contact_onset_force:
            why = (
                "the wrench does not respond to the press: check wrench_topic and that the "
                "robot's wrench is the external one"
            )
        else:
            why = (
                "the controller builds less force than approach_stiffness says (or friction "
                "holds the tip): set approach_stiffness to the controller's stiffness"
            )
        return PressFault(f"{head}: {why}")
