"""The checks of the guarded touch: what the robot must reach for a request before anything
moves (the request's own values: ``target.TouchTarget.check``), and during the motion the
workspace box, the absolute force limit, collisions and the tracking error (the wrench's noise
at rest: ``rest.AtRest``).

``TouchChecks`` is mixed into ``guarded_touch.GuardedTouch`` and uses its robot, motion
limits, stiffness, tip radius, workspace and tool orientation, its tared ``wrench()`` and its
``tracking_error``. Every check raises ``TouchFault`` (``ForceLimit`` for the force limit)
with a one-line reason.
"""

from __future__ import annotations

import math

import numpy as np

from touch_localizer.executor.result import ForceLimit, TouchFault
from touch_localizer.executor.target import CheckedTarget


class TouchChecks:
    """The checks of a touch (see the module docstring)."""

    def check_reach(self, target: CheckedTarget) -> tuple[np.ndarray, np.ndarray]:
        """What the robot must reach for a checked target, checked before anything moves:
        the touch path and the traverse level in the workspace box, the start and the end
        of travel reachable -> (the start's tip centre, the tool rotation)."""
        m, a = self.motion, target.approach
        R_goal = self.orientation(a)
        c0 = target.start - self.tip_radius * a
        ends = np.array([c0, c0 + target.max_travel * a])
        # the compliant setpoint runs beyond max_travel (see descend): the box must hold it
        s_end = target.max_travel + self.overshoot(target.force_threshold)
        self.check_in_workspace(np.array([c0, c0 + s_end * a]), "touch path end")
        lift = max(target.move_clearance, m.descent_lead)
        self.check_in_workspace(c0 - lift * a, "traverse level above the start")
        bad = self.robot.reachable(ends, R_goal)
        if bad is not None:
            i, why = bad
            label = ("start", "end of travel")[i]
            raise TouchFault(
                f"{why} ({label} {np.round(ends[i] + self.tip_radius * a, 4).tolist()})"
            )
        return c0, R_goal

    def _check_collision(self, retracting: bool) -> None:
        """A free-space move that meets a lasting force is a collision (the FR3 would
        reflex-stop). Called every 5 ms; a force above the limit on 3 calls in a row counts
        (brushing a hole's wall on the way out gives 1-2 ms spikes of ~40 N)."""
        f = float(np.linalg.norm(self.wrench()[:3]))
        self._over_force = self._over_force + 1 if f > self.motion.max_move_force else 0
        if self._over_force >= 3:
            self._over_force = 0
            limit = f"(limit {self.motion.max_move_force:.0f} N)"
            if retracting:
                raise TouchFault(
                    f"probe stuck: {f:.0f} N pulling it back to the start {limit}; "
                    f"jammed in a hole narrower than the tip?"
                )
            raise TouchFault(
                f"collision: {f:.0f} N on the probe while moving to the start point "
                f"{limit}; is the start clear of the object?"
            )

    def _check_tracking(self) -> None:
        err = float(np.linalg.norm(self.tracking_error))
        if err > self.motion.max_tracking_error:
            f = float(np.linalg.norm(self.wrench()[:3]))
            why = (
                f"the probe is blocked (force {f:.0f} N): the path to the start point runs "
                f"into the object?"
                if f > 5.0
                else "controller fault"
            )
            raise TouchFault(
                f"{why}: tracking error {err * 1e3:.1f} mm "
                f"(limit {self.motion.max_tracking_error * 1e3:.0f} mm)"
            )

    def check_tracking_touch(self, a: np.ndarray) -> None:
        e = self.tracking_error
        err = float(np.linalg.norm(e - a * (e @ a)))
        if err > self.motion.max_tracking_error:
            raise TouchFault(f"controller fault: lateral tracking error {err * 1e3:.1f} mm")

    def check_in_workspace(self, centres: np.ndarray, what: str) -> None:
        if self.workspace is None:
            return
        lo, hi = self.workspace
        tips = np.atleast_2d(centres)
        out = np.any((tips < lo) | (tips > hi), axis=1)
        if np.any(out):
            p = np.round(tips[int(np.argmax(out))], 4).tolist()
            raise TouchFault(
                f"outside the workspace: {what} {p} not in the box "
                f"{np.round(lo, 4).tolist()} .. {np.round(hi, 4).tolist()}"
            )

    def overshoot(self, force_threshold: float) -> float:
        """How far the compliant setpoint may run beyond max_travel: a tip stopped by a face
        just before max_travel needs the spring to build the threshold force (threshold / K:
        10 mm for 4 N at 400 N/m)."""
        return 1.5 * force_threshold / self.stiffness.touching + self.motion.travel_overshoot

    def check_force_limit(self, f2: float, over: int) -> int:
        """Count of cycles in a row over the absolute force limit (f2: squared force);
        raises ForceLimit once it lasts ``force_limit_time``."""
        m = self.motion
        over = over + 1 if f2 > m.max_contact_force**2 else 0
        # at least 2 samples in a row: at a low feedback rate one sample may catch the
        # 1-2 ms impact spike (hundreds of N, src/touch_sim_fr3/README.md); and never less
        # than force_limit_time (rounded down, 2.5 cycles at 500 Hz gave 4 ms for 5)
        n_limit = max(2, math.ceil(m.force_limit_time / self.dt - 1e-9))
        if over >= n_limit:
            raise ForceLimit(
                f"force limit: {np.sqrt(f2):.1f} N on the probe for "
                f"{n_limit * self.dt * 1e3:.0f} ms (limit {m.max_contact_force:.0f} N)"
            )
        return over
