"""A simulated FR3 that touches: discrete force-threshold touches and pressed sweeps.

ROS-free. ``TouchRobot.touch(start, approach, max_travel, speed, force_threshold)`` follows
the paper's touch (Sec. 2: move along the surface normal until the force rises, read the
height from the robot's kinematics) the way a Franka user would program it: stiff approach
to the start point, settle, tare the F/T sensor, descend compliant along the approach at the
commanded speed, trigger when the force stays above the threshold for a debounce time
(the first sample is an impact spike, sim-facts), report the tip's lowest point from forward
kinematics, retract.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from touch_sim_fr3.controller import CartesianImpedance, ImpedanceGains
from touch_sim_fr3.force_trace import ForceTraceRecorder
from touch_sim_fr3.kinematics import READY_Q, check_reachable, solve_ik, tool_rotation
from touch_sim_fr3.robot_model import FT_SITE, pinocchio_model
from touch_sim_fr3.scene import Scene

CONTACT, NO_CONTACT, FAULT = 0, 1, 2  # = touch_msgs/Contact status values
STATUS_NAMES = {CONTACT: "CONTACT", NO_CONTACT: "NO_CONTACT", FAULT: "FAULT"}


@dataclass
class MotionConfig:
    move_speed: float = 0.25  # m/s peak of the min-jerk approach moves
    min_move_time: float = 0.15  # s
    settle_time: float = 0.1  # s after each approach move (the integrator pulls in)
    tare_time: float = 0.01  # s of F/T samples averaged for the tare
    debounce_time: float = 0.01  # s the force must stay above the threshold
    contact_onset_force: float = 1.0  # N: from here on the descent treats the tip as in contact
    stiffen_time: float = 0.05  # s to ramp the approach-axis stiffness back up after contact
    retract_speed: float = 0.15  # m/s peak of the retract move
    end_of_travel_wait: float = 0.2  # s to wait at the setpoint's end for the tip to catch up
    travel_overshoot: float = 0.002  # m: setpoint run beyond max_travel + 1.5 threshold / K
    max_tracking_error: float = 0.02  # m: a larger error is a controller FAULT
    max_move_force: float = 30.0  # N: a larger force during a free move is a collision FAULT
    retract_tolerance: float = 0.0005  # m: the tip must be this close to the start after a retract
    retract_check_time: float = 0.3  # s allowed for that (a jam released late swings)
    max_speed: float = 0.1  # m/s: refuse faster approach speeds
    max_travel_limit: float = 0.2  # m: refuse longer travels
    max_force_threshold: float = 50.0  # N
    sweep_speed: float = 0.01  # m/s along the sweep path
    sweep_force_gain: float = 10.0  # 1/s: integral trim of the press force
    sweep_drop_window: float = 0.002  # m of path: a drop is measured from the highest sample in it
    sweep_climb_lag: float = 0.0004  # m: a tip held back this far by a step lifts over it
    sweep_climb_done_lag: float = 0.0001  # m: ... until it is back this close to the path
    sweep_climb_speed: float = 0.01  # m/s of the lift
    sweep_climb_time_max: float = 5.0  # s of climbing allowed per sweep


@dataclass
class TouchResult:
    status: int
    reason: str = ""
    point: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))  # m, robot frame
    force: float = 0.0  # N against the approach
    travel: float = 0.0  # m along the approach from start
    stamp: float = 0.0  # s sim time of the trigger / end of travel
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    dropped: bool = False
    sim_time: float = 0.0  # s of sim time the request took (approach .. retract)
    phases: dict = field(default_factory=dict)  # s of sim time per phase
    lateral_error: float = float(
        "nan"
    )  # m: tip vs commanded start, across the approach, at trigger
    diagnostics: dict = field(default_factory=dict)

    @property
    def status_name(self) -> str:
        return STATUS_NAMES[self.status]


class TouchFault(Exception):
    """A request that cannot be executed; the message is the Contact's reason."""


def _min_jerk(s: float) -> tuple[float, float, float]:
    """Min-jerk profile: position, velocity and acceleration factors for s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return (
        s**3 * (10 - 15 * s + 6 * s * s),
        30 * s * s * (1 - s) ** 2,
        60 * s * (1 - s) * (1 - 2 * s),
    )


class TouchRobot:
    """The simulated arm + probe + object. Not thread-safe: one request at a time."""

    def __init__(
        self,
        scene: Scene,
        gains: ImpedanceGains | None = None,
        motion: MotionConfig | None = None,
        real_time_factor: float = 0.0,
        hook=None,
        hook_period: float = 0.01,
    ):
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self.motion = motion or MotionConfig()
        self.pm = pinocchio_model(scene.probe, self.dt)
        friction = self.model.dof_frictionloss[:7].copy()
        self.ctrl = CartesianImpedance(self.pm, gains or ImpedanceGains(), friction, self.dt)
        self.tip_radius = scene.probe.tip_radius
        self.real_time_factor = float(real_time_factor)
        self.hook = hook
        self.on_trigger = None  # called with the robot at each touch's trigger / end of travel
        self.force_trace = ForceTraceRecorder(self.model)  # the descent at the control rate
        self.hook_every = max(1, int(round(hook_period / self.dt)))
        self._steps = 0
        self._over_force = 0
        self._wall0 = None
        self._sim0 = 0.0
        ft = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, FT_SITE)
        self._ft_site = ft
        self._force_adr = int(
            self.model.sensor_adr[
                mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, "probe_force")
            ]
        )
        self._torque_adr = int(
            self.model.sensor_adr[
                mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, "probe_torque")
            ]
        )
        self.tare = np.zeros(6)
        self._physics_s = 0.0
        self._control_s = 0.0
        self._tare_f = np.zeros(3)
        self.approach = -scene.placement.normal
        self.R_tool = tool_rotation(self.approach)
        self._home(scene)

    # ---- set-up ---------------------------------------------------------------------------------
    def _home(self, scene: Scene) -> None:
        """Start resting above the object's centre, probe along the map's approach axis."""
        grid = scene.grid
        xmin, xmax, ymin, ymax = grid.extent()
        top = float(max(grid.heights.max(), grid.outside_height))
        centre = scene.placement.to_robot(
            np.array([(xmin + xmax) / 2, (ymin + ymax) / 2, top + 0.03])
        )
        seed = READY_Q.copy()
        if abs(self.approach[2]) < 0.5:  # sideways approach: wrist pitched up
            seed = np.array([0.0, -0.14, 0.0, -2.6, 0.0, 4.03, -3 * np.pi / 4])
        q, ok, why = solve_ik(self.pm, centre, self.R_tool, seed, iters=500)
        if not ok:
            raise ValueError(f"object placed out of reach: {why} (tip above it at {centre})")
        self.q_home = q
        self.ctrl.q_null = q.copy()
        self.reset_state(q)

    def reset_state(self, q: np.ndarray) -> None:
        """Put the arm at rest at q, hold the current tip pose stiffly."""
        d = self.data
        d.qpos[:7] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.model, d)
        self.ctrl.update_inertia(d.qpos[:7])
        self.ctrl.set_axis_stiffness(self.approach, self.ctrl.gains.k_normal_stiff)
        self.ctrl.freeze_integrator_along_axis(False)
        self.ctrl.reset_integrator()
        p, _ = self.ctrl.tip_pose(d.qpos[:7])
        self.ctrl.set_target(p, self.R_tool)
        self.ctrl.start(d.qpos[:7], d.qvel[:7])

    @property
    def time(self) -> float:
        return float(self.data.time)

    # ---- sensing --------------------------------------------------------------------------------
    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tip centre and orientation from the robot's own (Pinocchio) forward kinematics."""
        return self.ctrl.tip_pose(self.data.qpos[:7])

    def raw_wrench(self) -> np.ndarray:
        """Untared F/T reading at the probe, robot frame (6,): MuJoCo's force/torque sensor at
        the probe origin (interaction with the flange, the probe's own weight included);
        ``wrench()`` subtracts the tare taken in free space, leaving the contact wrench."""
        R = self.data.site_xmat[self._ft_site].reshape(3, 3)
        sd = self.data.sensordata
        f = R @ sd[self._force_adr : self._force_adr + 3]
        t = R @ sd[self._torque_adr : self._torque_adr + 3]
        return np.concatenate([f, t])

    def wrench(self) -> np.ndarray:
        """Tared F/T reading in the robot frame (6,): the external wrench on the probe."""
        return self.raw_wrench() - self.tare

    def joint_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[:7].copy(), d.qvel[:7].copy(), d.actuator_force[:7].copy()

    # ---- stepping -------------------------------------------------------------------------------
    @property
    def stats(self) -> dict:
        """Steps taken and wall seconds spent in the controller and in MuJoCo."""
        return {"steps": self._steps, "physics_s": self._physics_s, "control_s": self._control_s}

    def _step(self, integrate: bool = True) -> None:
        d = self.data
        t0 = time.perf_counter()
        d.ctrl[:7] = self.ctrl.torque(d.qpos[:7], d.qvel[:7], integrate)
        t1 = time.perf_counter()
        mujoco.mj_step(self.model, d)
        t2 = time.perf_counter()
        self._control_s += t1 - t0
        self._physics_s += t2 - t1
        self._steps += 1
        self.force_trace.sample(self)
        if self._steps % self.hook_every == 0:
            self._pace_and_hook()

    def force_along(self, a: np.ndarray) -> tuple[float, float]:
        """Tared F/T force: (component along a, squared magnitude); the fast path of
        wrench() for the per-step checks."""
        sd = self.data.sensordata
        f = (
            self.data.site_xmat[self._ft_site].reshape(3, 3)
            @ sd[self._force_adr : self._force_adr + 3]
        )
        f -= self._tare_f
        return float(f @ a), float(f @ f)

    def _pace_and_hook(self) -> None:
        if not np.all(np.isfinite(self.data.qpos[:7])) or not np.all(
            np.isfinite(self.data.qvel[:7])
        ):
            raise TouchFault("controller fault: the simulation diverged (non-finite joint state)")
        if self.real_time_factor > 0:
            now = time.perf_counter()
            if self._wall0 is None:
                self._wall0, self._sim0 = now, self.data.time
            ahead = (self.data.time - self._sim0) / self.real_time_factor - (now - self._wall0)
            if ahead > 0:
                time.sleep(ahead)
            elif ahead < -0.5:  # fell behind (e.g. idle between requests): re-anchor
                self._wall0, self._sim0 = now, self.data.time
        if self.hook is not None:
            self.hook(self)

    def idle(self, duration: float) -> None:
        """Hold the current setpoint for ``duration`` s of sim time."""
        for _ in range(int(round(duration / self.dt))):
            self._step()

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
        err = float(np.linalg.norm(self.ctrl.e[:3]))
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

    def _move_to(
        self, p_goal: np.ndarray, R_goal: np.ndarray, speed: float, retracting: bool = False
    ) -> float:
        """Min-jerk move of the tip setpoint, stiff on every axis; returns the sim time used."""
        ctrl, m = self.ctrl, self.motion
        p0 = ctrl.p_d.copy()
        R0 = ctrl.R_d.copy()
        dist = float(np.linalg.norm(p_goal - p0))
        ang = float(np.linalg.norm(pin.log3(R0.T @ R_goal)))
        T = max(m.min_move_time, 1.875 * dist / speed, 1.875 * ang / 1.0)
        n = int(np.ceil(T / self.dt))
        dp = p_goal - p0
        w = pin.log3(R0.T @ R_goal)
        self._over_force = 0
        # The integrator rests while the setpoint moves (integrating the lag winds it up and
        # the overshoot then unwinds slowly against stiction) and restarts from zero at the goal.
        for k in range(1, n + 1):
            s, ds, dds = _min_jerk(k / n)
            R = R0 @ pin.exp3(w * s) if ang > 1e-9 else R_goal
            ctrl.set_target(p0 + s * dp, R, dp * ds / T, dp * dds / (T * T))
            self._step(integrate=False)
            if k % 5 == 0:
                self._check_collision(retracting)
            if k % 50 == 0:
                self._check_tracking()
        ctrl.set_target(p_goal.copy(), R_goal)
        ctrl.reset_integrator()
        return n * self.dt

    def _approach_path(self, c_start: np.ndarray, axis: np.ndarray, R_goal: np.ndarray) -> float:
        """Go to c_start without sweeping low over the object: rise first if the start is
        higher (along -axis), else traverse first and descend last."""
        p_cur = self.ctrl.p_d.copy()
        h_cur, h_goal = -(p_cur @ axis), -(c_start @ axis)
        t = 0.0
        if h_goal > h_cur + 1e-6:
            mid = p_cur + (h_goal - h_cur) * (-axis)
        else:
            mid = c_start + (h_cur - h_goal) * (-axis)
        if np.linalg.norm(mid - p_cur) > 1e-6:
            t += self._move_to(mid, R_goal, self.motion.move_speed)
        t += self._move_to(c_start, R_goal, self.motion.move_speed)
        return t

    def _do_tare(self) -> None:
        n = max(1, int(round(self.motion.tare_time / self.dt)))
        acc = np.zeros(6)
        for _ in range(n):
            self._step()
            acc += self.raw_wrench()
        self.tare = acc / n
        self._tare_f = self.tare[:3].copy()

    # ---- validation -----------------------------------------------------------------------------
    def _validate(self, start, approach, max_travel, speed, force_threshold):
        m = self.motion
        vals = np.concatenate(
            [np.ravel(start), np.ravel(approach), [max_travel, speed, force_threshold]]
        ).astype(float)
        if not np.all(np.isfinite(vals)):
            raise TouchFault(
                "invalid target: non-finite value (NaN or inf) in start, approach, "
                "max_travel, approach_speed or force_threshold"
            )
        start = np.asarray(start, dtype=float).reshape(3)
        a = np.asarray(approach, dtype=float).reshape(3)
        na = float(np.linalg.norm(a))
        if abs(na - 1.0) > 0.01:
            raise TouchFault(
                f"invalid target: approach must be a unit vector, |approach| = {na:.4g}"
            )
        a = a / na
        if not 0 < max_travel <= m.max_travel_limit:
            raise TouchFault(
                f"invalid target: max_travel {max_travel!r} m not in (0, {m.max_travel_limit}]"
            )
        if not 0 < speed <= m.max_speed:
            raise TouchFault(
                f"invalid target: approach_speed {speed!r} m/s not in (0, {m.max_speed}]"
            )
        if not 0 < force_threshold <= m.max_force_threshold:
            raise TouchFault(
                f"invalid target: force_threshold {force_threshold!r} N not in (0, "
                f"{m.max_force_threshold}]"
            )
        R_goal = tool_rotation(a)
        c0 = start - self.tip_radius * a
        q_seed = self.data.qpos[:7].copy()
        for label, c in (("start", c0), ("end of travel", c0 + max_travel * a)):
            ok, why, q_sol = check_reachable(self.pm, c, R_goal, q_seed, self.scene.probe.length)
            if not ok:
                raise TouchFault(f"{why} ({label} {np.round(c + self.tip_radius * a, 4).tolist()})")
            q_seed = q_sol
        return start, a, c0, R_goal

    def _recover(self) -> None:
        """After a fault mid-motion: back to the home posture above the object, at rest (a
        real FR3 stops; the operator clears the error, frees the probe and moves it back).
        Home, not the last posture: that one may be the fault's cause (a jammed probe)."""
        self.ctrl.velocity_friction = True
        self.reset_state(self.q_home)

    # ---- the discrete touch ---------------------------------------------------------------------
    def touch(
        self, start, approach, max_travel: float, speed: float, force_threshold: float
    ) -> TouchResult:
        """One discrete touch; never raises for bad requests (FAULT with a reason instead)."""
        t_begin = self.time
        try:
            start, a, c0, R_goal = self._validate(
                start, approach, max_travel, speed, force_threshold
            )
        except TouchFault as exc:
            return TouchResult(status=FAULT, reason=str(exc), stamp=self.time)
        try:
            res = self._touch(start, a, c0, R_goal, max_travel, speed, force_threshold)
        except TouchFault as exc:
            self._recover()
            return TouchResult(
                status=FAULT, reason=str(exc), stamp=self.time, sim_time=self.time - t_begin
            )
        res.sim_time = self.time - t_begin
        return res

    def _touch(self, start, a, c0, R_goal, max_travel, speed, force_threshold) -> TouchResult:
        result, phases = self._touch_down(c0, a, R_goal, max_travel, speed, force_threshold)
        t = self.time
        self._retract(c0, a, R_goal)
        phases["retract"] = self.time - t
        result.phases = phases
        return result

    def _touch_down(self, c0, a, R_goal, max_travel, speed, force_threshold):
        """Approach stiffly to c0, settle, tare the F/T sensor, then descend compliant until
        the trigger or max_travel (the first half of a touch and of a sweep).

        Returns (TouchResult of the descent, phases {"approach": s, "descend": s} of sim time)."""
        phases = {}
        t = self.time
        self.ctrl.update_inertia(self.data.qpos[:7])
        self._approach_path(c0, a, R_goal)
        self.idle(self.motion.settle_time)
        self._do_tare()
        phases["approach"] = self.time - t
        t = self.time
        result = self._descend(c0, a, R_goal, max_travel, speed, force_threshold)
        phases["descend"] = self.time - t
        return result, phases

    def _descend(self, c0, a, R_goal, max_travel, speed, force_threshold) -> TouchResult:
        """Move compliant along the approach until the debounced force trigger or max_travel.

        Leaves the tip where it stopped (compliant along the approach)."""
        ctrl, m, r = self.ctrl, self.motion, self.tip_radius
        if not np.allclose(a, self.approach, atol=1e-9):
            self.approach = a
        ctrl.update_inertia(self.data.qpos[:7])
        ctrl.set_axis_stiffness(a, ctrl.gains.k_normal_touch)
        ctrl.freeze_integrator_along_axis(True)
        v = speed * a
        n_debounce = max(1, int(round(m.debounce_time / self.dt)))
        above = 0
        # max_travel limits the TIP. The compliant setpoint may run up to `overshoot` beyond it:
        # a tip stopped by a face just before max_travel needs the spring to build the
        # threshold force (threshold / K: 10 mm for 4 N at 400 N/m).
        overshoot = 1.5 * force_threshold / ctrl.k_normal + m.travel_overshoot
        s_end = max_travel + overshoot
        n_travel = int(np.ceil(s_end / speed / self.dt))
        n_wait = int(np.ceil(m.end_of_travel_wait / self.dt))
        result = None
        lateral_P = np.eye(3) - np.outer(a, a)
        diag = {"lateral_at_tare": float(np.linalg.norm(lateral_P @ (ctrl.p - c0)))}
        self.force_trace.begin(c0, a)
        for k in range(1, n_travel + n_wait + 1):
            if k <= n_travel:
                ctrl.set_target(c0 + a * min(k * self.dt * speed, s_end), R_goal, v)
            else:
                ctrl.set_target(c0 + a * s_end, R_goal)
            self._step()
            f, f2 = self.force_along(a)  # f: against the approach (sensor: probe on flange)
            if ctrl.velocity_friction and f2 > m.contact_onset_force**2:
                # Contact (face, edge or a hole's wall): from here on no velocity friction
                # term (it chatters against a stiff contact) and no integration.
                ctrl.velocity_friction = False
                ctrl.hold_integrator()
                diag["lateral_at_onset"] = float(np.linalg.norm(lateral_P @ (ctrl.p - c0)))
            above = above + 1 if f > force_threshold else 0
            if above >= n_debounce:
                p_tip, _ = self.tip_pose()
                result = TouchResult(
                    status=CONTACT,
                    point=p_tip + r * a,
                    force=float(f),
                    travel=float((p_tip - c0) @ a),
                    stamp=self.time,
                    lateral_error=float(np.linalg.norm(lateral_P @ (p_tip - c0))),
                )
                break
            if (ctrl.p - c0) @ a >= max_travel:
                break  # the tip used up max_travel: NO_CONTACT
            if k % 50 == 0:
                self._check_tracking_touch(a)
        if result is None:
            p_tip, _ = self.tip_pose()
            result = TouchResult(
                status=NO_CONTACT,
                point=p_tip + r * a,
                force=float(self.wrench()[:3] @ a),
                travel=float(min((p_tip - c0) @ a, max_travel)),
                stamp=self.time,
                lateral_error=float(np.linalg.norm(lateral_P @ (p_tip - c0))),
            )
        result.diagnostics = diag
        self.force_trace.stop()
        if self.on_trigger is not None:
            self.on_trigger(self)
        return result

    def _check_tracking_touch(self, a: np.ndarray) -> None:
        lat = self.ctrl.e[:3] - a * (self.ctrl.e[:3] @ a)
        err = float(np.linalg.norm(lat))
        if err > self.motion.max_tracking_error:
            raise TouchFault(f"controller fault: lateral tracking error {err * 1e3:.1f} mm")

    def _retract(self, c0: np.ndarray, a: np.ndarray, R_goal: np.ndarray) -> None:
        """Hold where the tip is, stiffen the approach axis, back along the approach to the
        start's level (straight out: a tip against a hole's wall is not dragged along it)."""
        ctrl, m = self.ctrl, self.motion
        p_tip, _ = self.tip_pose()
        ctrl.set_target(p_tip, R_goal)
        c_out = p_tip + a * float((c0 - p_tip) @ a)
        n = max(1, int(round(m.stiffen_time / self.dt)))
        k_lo, k_hi = ctrl.gains.k_normal_touch, ctrl.gains.k_normal_stiff
        for i in range(1, n + 1):
            ctrl.set_axis_stiffness(a, k_lo + (k_hi - k_lo) * i / n)
            self._step(integrate=False)
        ctrl.freeze_integrator_along_axis(False)
        ctrl.velocity_friction = True
        self._move_to(c_out, R_goal, m.retract_speed, retracting=True)
        # The probe must be free again: a tip jammed in a hole stays behind its setpoint.
        n_check = max(1, int(round(m.retract_check_time / self.dt)))
        n_hold = max(1, int(round(0.02 / self.dt)))
        held = 0
        for _ in range(n_check):
            if np.linalg.norm(ctrl.e[:3]) < m.retract_tolerance:
                held += 1
                if held >= n_hold:  # 20 ms at the start: free and at rest
                    return
            else:
                held = 0
            self._step()
        err = float(np.linalg.norm(ctrl.e[:3]))
        raise TouchFault(
            f"probe stuck: {err * 1e3:.2f} mm short of the start point after the "
            f"retract (force {np.linalg.norm(self.wrench()[:3]):.1f} N); jammed in a "
            f"hole?"
        )

    # ---- the sweep ------------------------------------------------------------------------------
    def sweep(
        self,
        start,
        approach,
        max_travel: float,
        speed: float,
        force_threshold: float,
        waypoints,
        press_force: float,
        sample_spacing: float,
        drop_depth: float,
    ) -> TouchResult:
        """Touch down at start, then slide pressed through the waypoints (spiral method).

        Heights (the tip's lowest point) are sampled every ``sample_spacing`` of lateral
        motion; the sweep ends early when the tip falls ``drop_depth`` below the last sample.
        """
        from touch_sim_fr3.sweep import run_sweep

        return run_sweep(
            self,
            start,
            approach,
            max_travel,
            speed,
            force_threshold,
            waypoints,
            press_force,
            sample_spacing,
            drop_depth,
        )
