"""The continuous sweep of the spiral method (paper, Sec. 3.4 "continuous spiral + registration").

Touch down at the start like a discrete touch, then keep the tip pressed with a set force,
compliant along the approach, while the lateral setpoint slides through the waypoints at a
constant speed. The tip's lowest point is sampled every ``sample_spacing`` of lateral motion;
the sweep ends when the tip falls ``drop_depth`` below the last sample (into the hole).
Built on the public steps of ``GuardedTouch``; ``execute`` runs a target of either kind.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.result import CONTACT, FAULT, PressFault, TouchFault, TouchResult
from touch_localizer.executor.target import CheckedTarget, TouchTarget


def _sweep_path(gt: GuardedTouch, target: CheckedTarget, c0, R_goal) -> np.ndarray:
    """The slide's lateral path (the start's tip centre c0, then the waypoints on the plane
    through it normal to the approach), checked against the robot: every waypoint in the
    workspace box, up to 8 of them reachable."""
    a = target.approach
    wps = target.sweep.waypoints
    lat = wps - np.outer((wps - c0) @ a, a)
    gt.check_in_workspace(lat, "sweep waypoint")
    idx = np.unique(np.linspace(0, len(lat) - 1, min(len(lat), 8)).astype(int))
    bad = gt.robot.reachable(lat[idx], R_goal)
    if bad is not None:
        raise TouchFault(f"{bad[1]} (waypoint {idx[bad[0]]})")
    return np.vstack([c0, lat])


def execute(gt: GuardedTouch, target: TouchTarget) -> TouchResult:
    """A target of either kind: its sweep (``target.sweep``) or its discrete touch."""
    return gt.touch(target) if target.sweep is None else run_sweep(gt, target)


def run_sweep(gt: GuardedTouch, target: TouchTarget) -> TouchResult:
    """Touch down at the target's start, then slide pressed through its sweep's waypoints;
    never raises for bad requests (FAULT with a reason instead)."""
    robot = gt.robot
    t_begin = robot.now()
    try:
        if target.sweep is None:
            raise TouchFault("invalid sweep: the target has no sweep (waypoints, press force)")
        target = target.check(gt.motion)
        c0, R_goal = gt.check_reach(target)
        path = _sweep_path(gt, target, c0, R_goal)
    except TouchFault as exc:
        return TouchResult(status=FAULT, reason=str(exc), stamp=robot.now())
    a = target.approach
    try:
        down, phases = gt.touch_down(target, c0, R_goal)
        if down.status != CONTACT:
            t = robot.now()
            gt.retract(c0, a, R_goal)
            phases["retract"] = robot.now() - t
            down.phases = phases
            res = down
        else:
            res = _slide(gt, target, c0, R_goal, path, down, phases)
    except PressFault as exc:
        return gt.press_fault(exc, c0, a, R_goal, t_begin)
    except TouchFault as exc:
        return gt.fault(exc, t_begin)
    res.sim_time = robot.now() - t_begin
    return res


def _slide(gt, target: CheckedTarget, c0, R_goal, path, down, phases) -> TouchResult:
    """After a touch down in contact: the pressed slide, then the retract; the sweep's result."""
    robot, r, a, spec = gt.robot, gt.tip_radius, target.approach, target.sweep
    t = robot.now()
    slide = PressedSlide(
        gt,
        a,
        c0,
        R_goal,
        target.max_travel,
        path,
        spec.press_force,
        spec.sample_spacing,
        landing_speed=target.speed,
    )
    slide.run(spec.drop_depth)
    phases["sweep"] = robot.now() - t
    p_end = slide.samples[-1]
    t = robot.now()
    # Retract along the approach to the start's level above where the sweep ended.
    gt.retract(slide.P @ (p_end - r * a) + a * (a @ c0), a, R_goal)
    phases["retract"] = robot.now() - t
    return TouchResult(
        status=CONTACT,
        point=p_end,
        force=float(np.mean(slide.forces)) if slide.forces else 0.0,
        travel=down.travel,
        stamp=down.stamp,
        samples=np.array(slide.samples),
        dropped=slide.dropped,
        phases=phases,
        lateral_error=down.lateral_error,
    )


class PressedSlide:
    """The tip pressed on the surface, its lateral setpoint sliding along ``path`` (the start
    c0, then the waypoints on the plane through it); samples of the tip's lowest point every
    ``sample_spacing`` of lateral motion.

    Pressing: the setpoint along the approach rides ``offset`` ahead of the tip, so the
    spring pushes with K * offset; an integral loop on the measured force trims the offset
    (joint stiction otherwise carries part of the press force). A virtual floor at
    max_travel from the start caps the setpoint. Held back by a step up, the tip climbs: stiff
    along the approach, the setpoint rising at climb speed while the lateral one waits.

    Both changes of stiffness keep the press a press, not an impact (docs/fr3-profile.md,
    "Sweeps over steps": with the FR3's compliant contact and estimated wrench the impact
    lasts longer than the force limit's 5 ms). A climb stiffens only once the rising
    setpoint is within ``press_force`` / K_moving of the tip (stiffened at once, with the
    setpoint up to max_travel below the tip, it pressed with 25.7 N). After a climb the tip
    lands on the face above the step as a touch meets a face: the setpoint, once level with
    the tip, descends at ``landing_speed`` (the target's approach speed) until the tip
    presses again (``contact_onset_force``), the press force's trim held meanwhile (the free
    fall on a wound-up offset it replaces met the face at about 20 mm/s: 30-37 N, a FAULT).
    The lateral setpoint waits while the tip lands, as it does while it climbs, and no
    sample is taken of a tip that is on no face: climbing (against the step's wall, whose
    heights read as other faces' or none: 1.26-1.4 mm up the collar's read as the strip's)
    or landing."""

    def __init__(
        self, gt, a, c0, R_goal, max_travel, path, press_force, sample_spacing, landing_speed=None
    ):
        m = gt.motion
        self.gt, self.m, self.a, self.c0, self.R_goal = gt, m, a, c0, R_goal
        self.max_travel, self.press_force, self.sample_spacing = (
            max_travel,
            press_force,
            sample_spacing,
        )
        self.k_press = gt.stiffness.touching
        self.k_climb = gt.stiffness.moving
        self.offset = press_force / self.k_press
        self.offset_max = 3.0 * press_force / self.k_press
        self.k_force = m.sweep_force_gain / self.k_press  # m of offset per N error per second
        self.P = np.eye(3) - np.outer(a, a)
        self.path, self.seg = path, np.diff(path, axis=0)
        self.seg_len = np.linalg.norm(self.seg, axis=1)
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.p_tip, _ = gt.robot.tool_pose()
        self.samples = [self.p_tip + gt.tip_radius * a]
        # The surface level a drop is measured from: the highest of the recent samples, so
        # that a fall spread over several sample spacings still counts as one drop.
        self.n_recent = max(3, int(np.ceil(m.sweep_drop_window / sample_spacing)))
        self.last_lat = self.P @ self.p_tip
        self.dropped = False
        self.forces = []
        self.over = 0  # cycles in a row over the absolute force limit
        self.s = 0.0  # path length done (the lateral setpoint pauses while climbing)
        self.climbing = False
        self.climb_from = 0.0  # depth where a step stopped the tip (set when climbing starts)
        self.lift = 0.0
        self.stiff = False  # a climb's stiffness is on (once its setpoint reached the tip)
        self.landing = False  # after a climb, until the tip presses on the face again
        # m/s: a landing's descent (run_sweep: the target's approach speed)
        self.landing_speed = m.max_speed if landing_speed is None else float(landing_speed)
        # the descent's setpoint
        self.last_depth = float((self.p_tip - c0) @ a) - float(gt.tracking_error @ a)

    def run(self, drop_depth: float) -> None:
        """Slide until the tip drops ``drop_depth`` below the recent samples, the path ends,
        or a step higher than the start stops it."""
        gt, a = self.gt, self.a
        n_max = int(
            np.ceil((self.cum[-1] / self.m.sweep_speed + self.m.sweep_climb_time_max) / gt.dt)
        )
        for k in range(1, n_max + 1):
            if self.step(drop_depth):
                break
            if k % 50 == 0:
                gt.check_tracking_touch(a)
        if self.stiff:
            gt.robot.set_axis_stiffness(a, self.k_press)

    def step(self, drop_depth: float) -> bool:
        """One control cycle; True when the slide ends."""
        gt, a = self.gt, self.a
        p_d, v_d = self._setpoint()
        gt.command(p_d, self.R_goal, v_d)
        gt.cycle(integrate=False)  # sliding against friction: no integral wind-up
        self.p_tip, _ = gt.robot.tool_pose()
        low = self.p_tip + gt.tip_radius * a
        f3 = gt.wrench()[:3]
        f = float(f3 @ a)
        self.over = gt.check_force_limit(float(f3 @ f3), self.over)
        lag = float(np.linalg.norm(self.P @ (self.p_tip - p_d)))
        if self.landing and f >= self.m.contact_onset_force:
            self.landing = False  # pressed on the face again: the press's trim resumes
        if not self.climbing and not self.landing:
            self.forces.append(f)
            k_f, dt = self.k_force, gt.dt
            self.offset = min(
                max(self.offset + k_f * (self.press_force - f) * dt, 0.0), self.offset_max
            )
        if self._sample(low, drop_depth) or self._climb(lag, low):
            return True
        return self.s >= self.cum[-1] and not self.climbing and not self.landing

    def _setpoint(self) -> tuple:
        """(position, velocity) of this cycle's setpoint: the lateral one along the path, the
        one along the approach pressing (or climbing)."""
        m, a, dt = self.m, self.a, self.gt.dt
        v, total = m.sweep_speed, self.cum[-1]
        if not self.climbing and not self.landing:
            self.s = min(self.s + v * dt, total)
        i = min(int(np.searchsorted(self.cum, self.s, side="right") - 1), len(self.seg) - 1)
        u = self.seg[i] / self.seg_len[i] if self.seg_len[i] > 0 else np.zeros(3)
        lat = self.path[i] + u * (self.s - self.cum[i])
        tip = float((self.p_tip - self.c0) @ a)
        if self.climbing:
            self.lift += m.sweep_climb_speed * dt
            depth = self.climb_from - self.lift
        else:
            depth = min(tip + self.offset, self.max_travel)
        # the setpoint moves along the approach at most at the approach speed limit: no step
        # when the press starts (from the descent's lead, about threshold / K, to
        # press_force / K) or a climb begins or ends (a real robot's command checks refuse
        # a step of mm in one cycle, streamed_robot)
        rate = m.max_speed * dt
        down = rate
        if self.landing and self.last_depth >= tip:  # landing: below the tip at its speed
            down = self.landing_speed * dt
        depth = min(max(depth, self.last_depth - rate), self.last_depth + down)
        self.last_depth = depth
        if self.climbing and not self.stiff and depth <= tip + self.press_force / self.k_climb:
            self.stiff = True  # the rising setpoint is at the tip: stiff, it lifts it
            self.gt.robot.set_axis_stiffness(a, self.k_climb)
        p_d = self.P @ lat + a * (a @ self.c0) + a * depth
        return p_d, -a * m.sweep_climb_speed if self.climbing else u * v

    def _sample(self, low, drop_depth: float) -> bool:
        """Keep a sample every sample_spacing of lateral motion; True at a drop (into the hole)."""
        a = self.a
        level = min(float(q @ a) for q in self.samples[-self.n_recent :])
        if float(low @ a) - level > drop_depth:
            self.samples.append(low)
            self.dropped = True
            return True
        if self.climbing or self.landing:  # against a step's wall, or above the face: on none
            return False
        if np.linalg.norm(self.P @ self.p_tip - self.last_lat) >= self.sample_spacing:
            self.samples.append(low)
            self.last_lat = self.P @ self.p_tip
        return False

    def _climb(self, lag: float, low) -> bool:
        """Start or end a climb from the lateral lag; True when a step higher than the start
        stops the tip (the slide gives up there)."""
        m, a, robot = self.m, self.a, self.gt.robot
        if self.climbing:
            if lag < m.sweep_climb_done_lag:  # over the edge: land, press and slide again
                self.climbing, self.landing = False, True
                if self.stiff:
                    robot.set_axis_stiffness(a, self.k_press)
                self.stiff = False
                self.offset = self.press_force / self.k_press
            elif float((self.p_tip - self.c0) @ a) < 0.0:  # a step higher than the start
                self.samples.append(low)
                return True
        elif lag > m.sweep_climb_lag:
            # Held back by a step up: lift over it (a pressed sphere cannot climb a step
            # higher than its radius) instead of dragging the arm against it.
            # (stiff once the setpoint has risen to the tip: _setpoint)
            self.climbing, self.landing = True, False
            self.climb_from = float((self.p_tip - self.c0) @ a)
            self.lift = 0.0
        return False
