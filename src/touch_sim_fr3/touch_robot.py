"""A simulated FR3 that touches: the guarded touch run in-process on MuJoCo.

ROS-free. ``TouchRobot`` is the MuJoCo arm + probe + object behind the robot interface of
``touch_localizer.executor.robot`` (command a tip pose, read the tip pose and the F/T wrench,
the clock, one 1 ms control cycle), and it owns its Cartesian impedance controller, so it
also takes the compliance calls (soft approach axis while descending, integrator frozen along
it, friction feed-forward off in contact). ``touch`` and ``sweep`` run the shared state
machine (``GuardedTouch``, ``run_sweep``) on it. With the fr3 robot profile
(``touch_sim_fr3.fr3_model``) its wrench is the FR3's estimate, its poses carry the
repeatability and calibration errors, and a reflex stops it until ``error_recovery``.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness, MotionConfig
from touch_localizer.executor.result import (
    CONTACT,
    FAULT,
    NO_CONTACT,
    STATUS_NAMES,
    ReflexStop,
    TouchFault,
    TouchResult,
)
from touch_localizer.executor.sweep import run_sweep
from touch_localizer.executor.target import TouchTarget
from touch_sim_fr3.controller import CartesianImpedance, ImpedanceGains
from touch_sim_fr3.force_trace import SimForceTrace
from touch_sim_fr3.fr3_model import Fr3Model
from touch_sim_fr3.kinematics import READY_Q, check_reachable, solve_ik, tool_rotation
from touch_sim_fr3.probe_ft import ProbeFT
from touch_sim_fr3.robot_model import pinocchio_model
from touch_sim_fr3.robot_profile import Fr3Settings
from touch_sim_fr3.scene import Scene

__all__ = [
    "CONTACT",
    "FAULT",
    "NO_CONTACT",
    "STATUS_NAMES",
    "MotionConfig",
    "TouchFault",
    "TouchResult",
    "TouchRobot",
]


#: s the arm is held after a reflex before the touch answers FAULT: the FR3 stops within
#: milliseconds, and a sim at RTF 0 does not step while it waits for the recovery
REFLEX_SETTLE = 0.2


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
        fr3: Fr3Settings | None = None,
    ):
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        # views of the arm's joints in data (made once: each data.qpos[:7] makes a new one)
        self.q, self.dq = self.data.qpos[:7], self.data.qvel[:7]
        self._ctrl7 = self.data.ctrl[:7]
        self.dt = float(self.model.opt.timestep)
        self.motion = motion or MotionConfig()
        self.pm = pinocchio_model(scene.probe, self.dt)
        friction = self.model.dof_frictionloss[:7].copy()
        self.ctrl = CartesianImpedance(self.pm, gains or ImpedanceGains(), friction, self.dt)
        self.tip_radius = scene.probe.tip_radius
        self.real_time_factor = float(real_time_factor)
        self.hook = hook
        self.on_trigger = None  # called with the robot at each touch's trigger / end of travel
        self.force_trace = SimForceTrace(self.model)  # each descent at the control rate
        self.hook_every = max(1, int(round(hook_period / self.dt)))
        self._steps = 0
        self._wall0 = None
        self._sim0 = 0.0
        self.ft = ProbeFT(self.model, self.data)
        self._physics_s = 0.0
        self._control_s = 0.0
        self._profile_s = 0.0  # the fr3 profile's part of the cycle (its estimate, the reflex)
        g = self.ctrl.gains
        self.touching = GuardedTouch(
            self,
            self.motion,
            ApproachStiffness(moving=g.k_normal_stiff, touching=g.k_normal_touch),
            self.tip_radius,
        )
        self.touching.on_trigger = self._triggered
        self.approach = -scene.placement.normal
        self.R_tool = tool_rotation(self.approach)
        self._home(scene)
        # the probe's static reading at home (its weight): the ideal profile's external
        # force is the F/T reading less it, as a robot's load compensation removes it. (The
        # state after ``reset_state`` has no control torque yet: its reading is that of a
        # falling arm; this one is held still.)
        self.free_wrench = self.ft.static_wrench(self.data.qpos)
        self._peak = 0.0
        self._reflex_hold = False
        self.fr3 = Fr3Model(fr3, self) if fr3 is not None else None
        if self.fr3 is not None:
            self.ft.sensors_off()  # the FR3 has none at the probe (probe_ft)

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

    # ---- the requests (the shared state machine) ------------------------------------------------
    def touch(self, target: TouchTarget) -> TouchResult:
        """One discrete touch (``GuardedTouch.touch``); never raises for bad requests (FAULT
        with a reason instead)."""
        return self.touching.touch(target)

    def sweep(self, target: TouchTarget) -> TouchResult:
        """Touch down at the target's start, then slide pressed through its sweep's waypoints
        (spiral method; ``executor.sweep.run_sweep``)."""
        return run_sweep(self.touching, target)

    def idle(self, duration: float) -> None:
        """Hold the current setpoint for ``duration`` s of sim time."""
        self.touching.idle(duration)

    def _triggered(self) -> None:
        self.force_trace.stop()  # the trace ends at the trigger (or the end of travel)
        if self.on_trigger is not None:
            self.on_trigger(self)

    # ---- sensing --------------------------------------------------------------------------------
    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tip centre and orientation from the robot's own (Pinocchio) forward kinematics
        (where the fr3 profile's robot believes it is: pose_error)."""
        p, R = self.ctrl.tip_pose(self.data.qpos[:7])
        return (p + self.fr3.delta if self.fr3 is not None else p), R

    def raw_wrench(self) -> np.ndarray:
        """Untared F/T reading at the probe, robot frame (6,): MuJoCo's force/torque sensor at
        the probe origin (interaction with the flange, the probe's own weight included);
        ``contact_wrench()`` subtracts the touch's tare taken in free space, leaving the
        contact wrench. (The sensor reads the probe pressing along the approach as f @ a > 0:
        the force the tool exerts, as the robot interface asks.) With the fr3 profile: the
        FR3's estimate of the external wrench instead (wrench_estimate, bias included), as
        the force the tool exerts: one read-only array per control step."""
        if self.fr3 is not None:
            return self.fr3.estimate.exerted
        return self.ft.wrench()

    wrench = raw_wrench  # the robot interface's (untared) wrench

    def contact_wrench(self) -> np.ndarray:
        """Tared F/T reading in the robot frame (6,): the external wrench on the probe."""
        return self.touching.wrench()

    def joint_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[:7].copy(), d.qvel[:7].copy(), d.actuator_force[:7].copy()

    @property
    def peak_force(self) -> float:
        """N: the largest external force component the robot reported since
        ``reset_peak_force`` (what libfranka's reflex checks): the fr3 estimate, or the ideal
        profile's F/T reading less the probe's weight, every control step."""
        return self.fr3.estimate.peak if self.fr3 is not None else self._peak

    def reset_peak_force(self) -> None:
        self._peak = 0.0
        if self.fr3 is not None:
            self.fr3.estimate.reset_peak()

    @property
    def reflexes(self) -> int:
        """Reflexes since the start (0 for the ideal profile, which has none)."""
        return self.fr3.reflex.count if self.fr3 is not None else 0

    def error_recovery(self) -> bool:
        """Clear a reflex (franka's error recovery): the arm accepts motion again, from where
        it stopped. True if it was stopped. Safe from another thread."""
        return self.fr3 is not None and self.fr3.reflex.recover()

    @property
    def stats(self) -> dict:
        """Steps taken and wall seconds spent in the controller, in MuJoCo and in the fr3
        profile's part of the cycle (after the step: its estimate, pose error and reflex; the
        ideal profile's peak force)."""
        return {
            "steps": self._steps,
            "physics_s": self._physics_s,
            "control_s": self._control_s,
            "profile_s": self._profile_s,
        }

    # ---- the robot interface of the guarded touch -----------------------------------------------
    def now(self) -> float:
        return float(self.data.time)

    tool_pose = tip_pose

    def commanded_pose(self) -> tuple[np.ndarray, np.ndarray]:
        if self.fr3 is not None:
            return self.ctrl.p_d + self.fr3.delta, self.ctrl.R_d.copy()
        return self.ctrl.p_d.copy(), self.ctrl.R_d.copy()

    def command(self, p, R, v=None, acc=None) -> None:
        fr3 = self.fr3
        if fr3 is not None:
            if fr3.reflex.stopped:  # refused until error_recovery
                raise ReflexStop(fr3.reflex.refusal(), fr3.reflex.force)
            if self._reflex_hold:  # the first motion after a recovery
                self._reflex_hold = False
                self.ctrl.freeze_integrator_along_axis(False)
            p = np.subtract(p, fr3.delta)  # (a float array as p - delta, any array-like p)
        self.ctrl.set_target(p, R, v, acc)

    def cycle(self, integrate: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """One 1 ms control cycle: torque from the state, one MuJoCo step. Returns the tip pose
        the controller acted on (the sensors of that step read the same instant)."""
        d = self.data
        t0 = time.perf_counter()
        self._ctrl7[...] = self.ctrl.torque(self.q, self.dq, integrate)
        t1 = time.perf_counter()
        mujoco.mj_step(self.model, d)
        t2 = time.perf_counter()
        self._control_s += t1 - t0
        self._physics_s += t2 - t1
        self._steps += 1
        fr3 = self.fr3
        if fr3 is None:
            self._peak = max(self._peak, self.ft.force_max_less(self.free_wrench[:3]))
        elif fr3.after_step(self):
            self._stop_by_reflex()
            raise ReflexStop(fr3.reflex.reason(), fr3.reflex.force)
        self._profile_s += time.perf_counter() - t2
        if self.force_trace.active:
            self.force_trace.sample(self)
        if self._steps % self.hook_every == 0:
            self._pace_and_hook()
        # (the controller's p and R are views of the pose it copied out of Pinocchio in this
        # cycle, a new array every cycle: no copy needed)
        if fr3 is not None:
            return self.ctrl.p + fr3.delta, self.ctrl.R
        return self.ctrl.p, self.ctrl.R

    def _stop_by_reflex(self) -> None:
        """The reflex: the arm holds where it is, stiff, integrator held, until recovered."""
        c = self.ctrl
        self.force_trace.stop()
        p, R = c.tip_pose(self.data.qpos[:7])
        c.set_axis_stiffness(self.approach, c.gains.k_normal_stiff)
        c.reset_integrator()
        c.hold_integrator()
        c.velocity_friction = True
        c.set_target(p, R)
        self._reflex_hold = True

    def reachable(self, centres: np.ndarray, R: np.ndarray) -> tuple[int, str] | None:
        """Workspace sphere and IK within the joint limits, each solution seeding the next."""
        q_seed = self.data.qpos[:7].copy()
        for i, c in enumerate(centres):
            ok, why, q_seed = check_reachable(self.pm, c, R, q_seed, self.scene.probe.length)
            if not ok:
                return i, why
        return None

    def recover(self) -> None:
        """After a fault mid-motion: back to the home posture above the object, at rest (a
        real FR3 stops; the operator clears the error, frees the probe and moves it back).
        Home, not the last posture: that one may be the fault's cause (a jammed probe).
        After a reflex the arm stays where it stopped until ``error_recovery``: it is held
        there ``REFLEX_SETTLE`` s, so that it rests (and its estimate with it) when the FAULT
        is answered."""
        if self.fr3 is not None and self.fr3.reflex.stopped:
            self.idle(REFLEX_SETTLE)
            return
        self.ctrl.velocity_friction = True
        self.reset_state(self.q_home)

    def refresh_dynamics(self) -> None:
        self.ctrl.update_inertia(self.data.qpos[:7])

    def set_axis_stiffness(self, axis: np.ndarray, k: float) -> None:
        self.ctrl.set_axis_stiffness(axis, k)

    def begin_compliant(self, axis: np.ndarray, k: float) -> None:
        if not np.allclose(axis, self.approach, atol=1e-9):
            self.approach = axis
        self.ctrl.update_inertia(self.data.qpos[:7])
        self.ctrl.set_axis_stiffness(axis, k)
        self.ctrl.freeze_integrator_along_axis(True)
        # the descent (or a slide) starts; the trace's travel is of the true tip
        self.force_trace.begin(self.ctrl.tip_pose(self.data.qpos[:7])[0], axis)

    def contact_onset(self) -> None:
        """From contact on: no velocity friction term (it chatters against a stiff contact)
        and no integration (a wall's push-back would wind it up)."""
        self.ctrl.velocity_friction = False
        self.ctrl.hold_integrator()

    def end_compliant(self) -> None:
        self.force_trace.stop()
        self.ctrl.freeze_integrator_along_axis(False)
        self.ctrl.velocity_friction = True

    def move_done(self) -> None:
        self.ctrl.reset_integrator()

    # ---- pacing ---------------------------------------------------------------------------------
    def _pace_and_hook(self) -> None:
        if not (np.isfinite(self.q).all() and np.isfinite(self.dq).all()):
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

    def restart_pacing(self) -> None:
        """Re-anchor real-time pacing (after a change of the real-time factor)."""
        self._wall0 = None
