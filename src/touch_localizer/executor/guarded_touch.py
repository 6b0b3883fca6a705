"""The guarded touch: approach, settle, tare, descend to a debounced force trigger, retract.

ROS-free, written once against ``robot.ToolRobot``. It follows the paper's touch (Sec. 2:
move along the surface normal until the force rises, read the height from the robot's
kinematics) the way a Franka user would program it: stiff approach to the start point,
settle, tare the wrench, descend compliant along the approach at the commanded speed,
trigger when the force stays above the threshold for a debounce time (the first sample
after impact is a ~200 N spike, src/touch_sim_fr3/README.md), report the tip's lowest point
from the robot's kinematics, retract. ``sweep.run_sweep`` builds the pressed slide on it;
the checks of the request and of the motion are in ``touch_checks``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from touch_localizer.executor.descent_watch import DescentWatch
from touch_localizer.executor.motion import (
    ApproachStiffness,
    DescentSetpoint,
    MotionConfig,
    SpanStiffness,
    min_jerk,
    move_floor,
    move_progress,
    tool_rotation,
)
from touch_localizer.executor.rest import AtRest, RestNoise
from touch_localizer.executor.result import (
    CONTACT,
    FAULT,
    NO_CONTACT,
    PressFault,
    TouchFault,
    TouchResult,
)
from touch_localizer.executor.target import CheckedTarget, TouchTarget
from touch_localizer.executor.touch_checks import TouchChecks


class GuardedTouch(TouchChecks, AtRest):
    """Runs touches on one robot; not thread-safe: one request at a time.

    ``workspace`` ((3,), (3,)) is a box the tip centre must stay in (checked on the whole
    path before any motion); ``tip_radius`` turns the tip centre into its lowest point."""

    def __init__(
        self,
        robot,
        motion: MotionConfig,
        stiffness: ApproachStiffness,
        tip_radius: float,
        workspace: tuple[np.ndarray, np.ndarray] | None = None,
        orientation=tool_rotation,
    ):
        self.robot = robot
        self.motion = motion
        self.stiffness = stiffness
        self.tip_radius = float(tip_radius)
        self.workspace = workspace
        self.orientation = orientation
        self.dt = float(robot.dt)
        self.tare = np.zeros(6)
        self.rest_noise = RestNoise()  # the wrench's noise at rest (AtRest.noise)
        self.on_trigger = None  # called at each touch's trigger / end of travel
        # called with a touch's result once it is known, before the retract: a robot that
        # answers then lets the localizer decide the next target while the arm backs out
        self.on_contact = None
        self._over_force = 0
        self._p_seen = np.zeros(3)  # the tool position the last control cycle acted on
        self._cmd = np.zeros(3)  # the position commanded in that cycle
        self._cmd_now = np.zeros(3)
        self._t_prev = self._t_seen = 0.0  # robot time of the last two cycles' samples
        # (a streamed robot's now() may be a newer sample: StreamedRobot.sample_time)
        self._sample_time = getattr(robot, "sample_time", robot.now)

    # ---- one control cycle ----------------------------------------------------------------------
    def command(self, p, R, v=None, acc=None) -> None:
        self._cmd_now = p
        self.robot.command(p, R, v, acc)

    def cycle(self, integrate: bool = True) -> None:
        self._cmd = self._cmd_now
        self._p_seen, _ = self.robot.cycle(integrate)
        self._t_prev, self._t_seen = self._t_seen, self._sample_time()

    def periods_elapsed(self) -> float:
        """Control periods of robot time the last cycle took: 1, up to 2 after a late one (a
        streamed robot's cycle in a busy process); exactly 1 on the sim (its floats kept)."""
        periods = (self._t_seen - self._t_prev) / self.dt
        return 1.0 if periods < 1.0 + 1e-6 else min(periods, 2.0)

    @property
    def tracking_error(self) -> np.ndarray:
        """Tip minus setpoint as the last control cycle saw them (3,)."""
        return self._p_seen - self._cmd

    @property
    def p_seen(self) -> np.ndarray:
        return self._p_seen

    def wrench(self) -> np.ndarray:
        """Tared wrench (6,): the contact wrench on the probe."""
        return self.robot.wrench() - self.tare

    # ---- moves ----------------------------------------------------------------------------------
    def move_to(self, p_goal, R_goal, speed: float, retracting: bool = False) -> float:
        """Min-jerk move of the tip setpoint, stiff on every axis; returns the time used."""
        m = self.motion
        p0, R0 = self.robot.commanded_pose()
        dist = float(np.linalg.norm(p_goal - p0))
        ang = float(np.linalg.norm(pin.log3(R0.T @ R_goal)))
        # min-jerk peak speed = 1.875 x distance / T, for the position and for the angle
        T = max(move_floor(dist, m), 1.875 * dist / speed, 1.875 * ang / m.move_angular_speed)
        T = max(T, self.dt)
        n = int(np.ceil(T / self.dt))
        dp = p_goal - p0
        w = pin.log3(R0.T @ R_goal)
        self._over_force = 0
        # The whole profile at once (the same numbers as cycle by cycle; numpy costs ~1 us a
        # call, and a move runs one cycle per millisecond): position, velocity, acceleration.
        sv = np.array([min_jerk(k / n) for k in range(1, n + 1)]).reshape(-1, 3)
        ps = p0 + sv[:, :1] * dp
        vs = dp * sv[:, 1:2] / T
        acs = dp * sv[:, 2:] / (T * T)
        # The integrator rests while the setpoint moves (integrating the lag winds it up and
        # the overshoot then unwinds slowly against stiction) and restarts from zero at the goal.
        # x: the profile's progress in periods, k the cycles (motion.move_progress)
        x = k = 0
        while x < n:
            k += 1
            x = move_progress(x, n, self.periods_elapsed() if k > 1 else 1.0)
            if x == int(x):
                i = int(x) - 1
                s_k, p_k, v_k, a_k = sv[i, 0], ps[i], vs[i], acs[i]
            else:
                s_k, v_f, a_f = min_jerk(x / n)
                p_k, v_k, a_k = p0 + s_k * dp, dp * v_f / T, dp * a_f / (T * T)
            R = R0.dot(pin.exp3(w * s_k)) if ang > 1e-9 else R_goal
            self.command(p_k, R, v_k, a_k)
            self.cycle(integrate=False)
            if k % 5 == 0:
                self._check_collision(retracting)
            if k % 50 == 0:
                self._check_tracking()
        self.command(p_goal.copy(), R_goal)
        self.robot.move_done()
        return n * self.dt

    def approach_path(self, c_start, axis, R_goal, move_clearance: float = 0.0) -> float:
        """Go to c_start without sweeping low over the object: rise first to the traverse
        level (the higher of the current level and ``move_clearance`` above the start, along
        -axis), traverse at it, descend to the start last."""
        p_cur, R_cur = self.robot.commanded_pose()
        h_cur, h_goal = -(p_cur @ axis), -(c_start @ axis)
        h_mid = max(h_cur, h_goal + move_clearance)
        rise = p_cur + (h_mid - h_cur) * (-axis)
        over = c_start + (h_mid - h_goal) * (-axis)
        t = 0.0
        for p, q in ((p_cur, rise), (rise, over), (over, c_start)):
            if np.linalg.norm(q - p) > 1e-6:  # (a zero-length move would only idle)
                t += self.move_to(q, R_goal, self.motion.move_speed)
        if t == 0.0 and np.linalg.norm(pin.log3(R_cur.T @ R_goal)) > 1e-9:
            t += self.move_to(c_start, R_goal, self.motion.move_speed)  # a turn on the spot
        return t

    # ---- the discrete touch ---------------------------------------------------------------------
    def touch(self, target: TouchTarget) -> TouchResult:
        """One discrete touch; never raises for bad requests (FAULT with a reason instead).
        ``on_contact``, if set, is called with the result once the descent ends, before the
        retract."""
        t_begin = self.robot.now()
        try:
            target = target.check(self.motion)
            c0, R_goal = self.check_reach(target)
        except TouchFault as exc:
            return TouchResult(status=FAULT, reason=str(exc), stamp=self.robot.now())
        a = target.approach
        try:
            res, phases = self.touch_down(target, c0, R_goal)
            if self.on_contact is not None:
                self.on_contact(res)
            t = self.robot.now()
            self.retract(self.retract_point(c0, a, target.move_clearance), a, R_goal)
            phases["retract"] = self.robot.now() - t
            res.phases = phases
        except PressFault as exc:
            return self.press_fault(exc, c0, a, R_goal, t_begin)
        except TouchFault as exc:
            return self.fault(exc, t_begin)
        res.sim_time = self.robot.now() - t_begin
        return res

    def retract_point(self, c0, a, move_clearance: float) -> np.ndarray:
        """Where a touch backs out to: ``retract_lift`` above where the tip stopped, or the
        start if that is nearer (the descent's lead above it): only as far as every next
        move needs, since the tip came down that way and the next move rises from there to
        its own traverse level first (approach_path). With ``retract_lift`` 0: the level
        the tip came over at, ``move_clearance`` above the start."""
        m = self.motion
        if m.retract_lift <= 0:
            return c0 - max(move_clearance, m.descent_lead) * a
        stop = float((self._p_seen - c0) @ a)  # travel of the tip where it stopped
        # the retract's check lets the tip lag its end by retract_tolerance: a tip backed out
        # less than that may still be on the face when the next move sets off
        back = max(0.0, stop - max(m.retract_lift, 2 * m.retract_tolerance))
        return c0 + (back if back > 0.0 else -m.descent_lead) * a

    def fault(self, exc: TouchFault, t_begin: float) -> TouchResult:
        """A fault mid-motion: the robot recovers to a safe rest; FAULT with the reason (and
        the force of a reflex, ``ReflexStop``)."""
        self.robot.recover()
        now = self.robot.now()
        force = getattr(exc, "force", 0.0)
        return TouchResult(FAULT, str(exc), force=force, stamp=now, sim_time=now - t_begin)

    def press_fault(self, exc: PressFault, c0, a, R_goal, t_begin: float) -> TouchResult:
        """A fault while pressing (over the force limit, a misconfigured wrench): stop
        pressing and retract to the start, then FAULT."""
        try:
            self.retract(c0, a, R_goal)
            reason = f"{exc}; retracted"
        except TouchFault as again:
            self.robot.recover()
            reason = f"{exc}; retract failed: {again}"
        now = self.robot.now()
        return TouchResult(status=FAULT, reason=reason, stamp=now, sim_time=now - t_begin)

    def touch_down(self, target: CheckedTarget, c0, R_goal):
        """Approach stiffly to c0 (the start's tip centre), settle, tare, then descend
        compliant until the trigger or max_travel (the first half of a touch and of a sweep),
        across the target's free travel faster (motion.DescentSetpoint).

        Returns (TouchResult of the descent, phases {"approach": s, "descend": s})."""
        robot, lead, a = self.robot, self.motion.descent_lead, target.approach
        phases = {}
        t = robot.now()
        robot.refresh_dynamics()
        c_lead = c0 - lead * a  # the compliant descent starts here (MotionConfig.descent_lead)
        self.approach_path(c_lead, a, R_goal, max(0.0, target.move_clearance - lead))
        self.settle(self.motion.settle_time)
        self.do_tare(a)
        self.check_noise(target.force_threshold)
        phases["approach"] = robot.now() - t
        t = robot.now()
        free = [(lo + lead, hi + lead) for lo, hi in target.free_travel]  # from the lead's start
        result = self.descend(
            c_lead,
            a,
            R_goal,
            target.max_travel + lead,
            target.speed,
            target.force_threshold,
            free,
        )
        result.travel -= lead  # from the target's start, as the Contact reports it
        phases["descend"] = robot.now() - t
        return result, phases

    def descend(self, c0, a, R_goal, max_travel, speed, force_threshold, free=()) -> TouchResult:
        """Move compliant along the approach until the debounced force trigger (CONTACT) or
        until the tip has travelled max_travel (NO_CONTACT), at ``speed`` but across the
        spans of ``free`` travel faster (motion.DescentSetpoint). A tip stopped short of it,
        a force against or across the approach, or a trigger with the tip still moving
        freely is a misconfigured robot: PressFault (``descent_watch``).

        Leaves the tip where it stopped (compliant along the approach)."""
        robot, m = self.robot, self.motion
        robot.begin_compliant(a, self.stiffness.touching)
        watch = DescentWatch(m, self.dt, a, force_threshold, speed)
        above = over = 0
        onset = False
        # max_travel limits the TIP; the compliant setpoint may run beyond it (overshoot)
        s_end = max_travel + self.overshoot(force_threshold)
        setpoint = DescentSetpoint.of_motion(s_end, speed, free, m, self.dt)
        span = SpanStiffness(m.free_travel_stiff, self.stiffness)
        n_wait = int(np.ceil(m.end_of_travel_wait / self.dt))
        lateral_P = np.eye(3) - np.outer(a, a)
        p_now, _ = robot.tool_pose()
        diag = {"lateral_at_tare": float(np.linalg.norm(lateral_P @ (p_now - c0)))}
        used_up = False
        k = waited = 0
        tare3 = self.tare[:3]
        s_tip = float((self._p_seen - c0).dot(a))  # the tip's travel (then after each cycle)
        v_last = av = None  # the setpoint's speed and velocity (kept while the speed is)
        travels = setpoint.travels()  # without free travel the points at once, same floats
        points = None if travels is None else c0 + np.multiply.outer(travels, a)
        while True:
            k += 1
            if (k_axis := span.update(setpoint, s_tip, watch.tip_speed(10))) is not None:
                robot.set_axis_stiffness(a, k_axis)
            sp = setpoint.step(s_tip, self.periods_elapsed())
            if sp is not None:
                s, v, acc = sp
                if v != v_last:
                    v_last, av = v, a * v
                i = setpoint.k - 1  # a whole period: the precomputed point (the same floats)
                p = points[int(i)] if points is not None and i == int(i) else c0 + a * s
                self.command(p, R_goal, av, None if acc == 0.0 else a * acc)
            elif waited < n_wait:  # at the setpoint's end, for the tip to catch up
                waited += 1
                self.command(c0 + a * s_end, R_goal)
            else:  # neither the trigger nor max_travel: the tip stopped short
                p_tip, _ = robot.tool_pose()
                raise watch.blocked(self.wrench()[:3], float((p_tip - c0) @ a), max_travel)
            self.cycle()
            f3 = robot.wrench()[:3] - tare3
            f, f2 = float(f3.dot(a)), float(f3.dot(f3))  # f: the tool pressing along the approach
            if not onset and f2 > m.contact_onset_force**2:
                # Contact (face, edge or a hole's wall): the controller stops treating the
                # tip as moving freely.
                onset = True
                robot.contact_onset()
                diag["lateral_at_onset"] = float(np.linalg.norm(lateral_P @ (self._p_seen - c0)))
            over = self.check_force_limit(f2, over)
            s_tip = float((self._p_seen - c0).dot(a))
            watch.observe(f3, s_tip, f)
            above = above + 1 if f > force_threshold else 0
            if above >= watch.n:
                watch.check_trigger(f, self.noise)
                result = self._descent_end(CONTACT, c0, a, f)
                break
            if s_tip >= max_travel:
                used_up = True  # the tip used up max_travel: NO_CONTACT
                break
            if k % 50 == 0:
                self.check_tracking_touch(a)
        if used_up:
            result = self._descent_end(NO_CONTACT, c0, a, float(self.wrench()[:3] @ a))
            result.travel = min(result.travel, max_travel)
        result.diagnostics = diag
        if self.on_trigger is not None:
            self.on_trigger()
        return result

    def _descent_end(self, status: int, c0, a, force: float) -> TouchResult:
        """The descent's result where the tip is now: its lowest point, travel, lateral error."""
        p_tip, _ = self.robot.tool_pose()
        lateral = (np.eye(3) - np.outer(a, a)) @ (p_tip - c0)
        return TouchResult(
            status=status,
            point=p_tip + self.tip_radius * a,
            force=float(force),
            travel=float((p_tip - c0) @ a),
            stamp=self.robot.now(),
            lateral_error=float(np.linalg.norm(lateral)),
        )

    def retract(self, c0, a, R_goal) -> None:
        """Hold where the tip is, stiffen the approach axis, back along the approach to the
        start's level (straight out: a tip against a hole's wall is not dragged along it)."""
        robot, m = self.robot, self.motion
        p_tip, _ = robot.tool_pose()
        self.command(p_tip, R_goal)
        c_out = p_tip + a * float((c0 - p_tip) @ a)
        k_lo, k_hi = self.stiffness.touching, self.stiffness.moving
        # the ramp only where the stiffness changes: a fixed-gain controller's (touching ==
        # moving) would hold the tip stiffen_time for nothing (0.05 s of every touch)
        n = max(1, int(round(m.stiffen_time / self.dt))) if k_lo != k_hi else 0
        for i in range(1, n + 1):
            robot.set_axis_stiffness(a, k_lo + (k_hi - k_lo) * i / n)
            self.cycle(integrate=False)
        robot.end_compliant()
        self.move_to(c_out, R_goal, m.retract_speed, retracting=True)
        # The probe must be free again: a tip jammed in a hole stays behind its setpoint.
        n_check = max(1, int(round(m.retract_check_time / self.dt)))
        n_hold = max(1, int(round(0.02 / self.dt)))
        held = 0
        for _ in range(n_check):
            if np.linalg.norm(self.tracking_error) < m.retract_tolerance:
                held += 1
                if held >= n_hold:  # 20 ms at the start: free and at rest
                    return
            else:
                held = 0
            self.cycle()
        err = float(np.linalg.norm(self.tracking_error))
        raise TouchFault(
            f"probe stuck: {err * 1e3:.2f} mm short of the start point after the "
            f"retract (force {np.linalg.norm(self.wrench()[:3]):.1f} N); jammed in a "
            f"hole?"
        )
