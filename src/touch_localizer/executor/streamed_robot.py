"""A robot reached through streamed feedback and commands (the touch executor's robot).

ROS-free and thread-safe. Feedback arrives from another thread (``on_pose``, ``on_wrench``:
the ROS subscriptions of touch_localizer.ros.touch_executor); each control ``cycle`` of the
guarded touch waits for the first new pose sample stamped at its due time (a fixed schedule
of one period in robot time), so the state machine runs on the robot's clock, and sends one
command. A cycle that ran late is made up by the next one (due one period after the late
cycle's due time, not after its sample), at most one period's lag at a time: paced by sample
arrival instead, every late cycle stretched the touch (2.4 ms instead of 2 at 1 kHz feedback
on a loaded machine, the touch 1.9x the sim's built-in one).

The robot's own Cartesian impedance controller (franka_ros2's
cartesian_impedance_example_controller, FZI's cartesian_compliance_controller) has fixed
gains: the compliance calls are no-ops (``FixedGains``). It has no integrator either, so the
joints' friction leaves the tool short of a held setpoint (about 0.5 mm at 2000 N/m in the
sim's low-level mode), and a touch lands that far from where the localizer assumes it did.
So this robot integrates the tip's error into a correction of what it sends (``HOLD_GAIN``,
at most ``HOLD_LIMIT``): all of it while the guarded touch holds still in free space (the
settle and the tare before each descent), the part across the approach during a compliant
descent until the contact's onset (the moving joints' friction pushes the tip sideways).
It rests during moves (integrating their lag would wind it up) and in contact (the press and
the contact's friction are not an error), is kept through both, and is dropped by ``hold()``.

Feedback faster than the control period (franka_ros2's broadcaster at 1 kHz, a 500 Hz loop):
``wrench()`` is the mean of the wrench samples that arrived for the current cycle, not the
last of them. A pressed tip chatters on a stiff face in 1 ms impacts with no force between
(the sim's low-level mode: 0 N, then 80 N, then 0 N); the last sample alone catches one
impact in two, the sweep's press loop (executor/sweep.py) then reads too little force, pushes
harder and the impacts grow until the force limit trips. The mean keeps the force's impulse.

Safety, all raising ``TouchFault`` (the touch then answers FAULT and the arm holds):
- every command is range-checked before it is sent: finite, tip inside the workspace box,
  at most ``max_step`` and ``max_command_speed`` * period from the previous command (or
  from the measured tip), and turned by at most ``max_angular_speed`` * period from the
  previous command's orientation (or the measured one);
- a feedback watchdog: no pose or no wrench sample for ``watchdog`` s (wall time); after a
  wrench at the robot's reflex threshold it is the robot's reflex (``reflex_watch``);
- a feedback error (a message in the wrong frame) raised at the next cycle.
``hold()`` commands the measured pose: on a fault, and on shutdown.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from touch_localizer.executor.force_trace import ForceTraceRecorder
from touch_localizer.executor.reflex_watch import ReflexWatch
from touch_localizer.executor.result import TouchFault
from touch_localizer.executor.robot import FixedGains

WRENCH_GRACE = 0.01  # s: see cycle()
#: 1/s: the hold integrator's gain. Its time constant (0.1 s) leaves ~13 % of the error
#: after the guarded touch's 0.2 s settle and less after the tare; slower than the arm's
#: own response (2000 N/m on a few kg: ~25 rad/s), so it does not excite it.
HOLD_GAIN = 10.0
#: m: the largest correction; above the friction error (a spring of K x 0.5 mm, 1 N at
#: 2000 N/m, when the arm does not move at all)
HOLD_LIMIT = 0.0005


@dataclass
class SafetyLimits:
    workspace_min: np.ndarray = field(default_factory=lambda: np.array([0.2, -0.4, 0.0]))
    workspace_max: np.ndarray = field(default_factory=lambda: np.array([0.8, 0.4, 0.6]))
    max_command_speed: float = 0.3  # m/s of the commanded tip
    max_step: float = 0.002  # m between two commands
    max_angular_speed: float = 1.0  # rad/s of the commanded tool orientation
    watchdog: float = 0.1  # s without a pose or wrench sample
    startup_timeout: float = 2.0  # s to wait for the first feedback
    reflex_threshold: float = 0.0  # N: the robot's upper collision force threshold; 0: none


class StreamedRobot(FixedGains):
    """``send(p, R)`` publishes a command of the controlled frame; poses passed to
    ``on_pose`` are of that frame, and ``tip_offset`` (in that frame) leads to the tip
    centre the guarded touch works with. Wrenches passed to ``on_wrench`` are already in
    the base frame, as the force the tool exerts (the node converts frames and signs)."""

    def __init__(
        self,
        send,
        period: float,
        tip_offset,
        limits: SafetyLimits,
        pose_source: str = "pose",
        wrench_source: str = "wrench",
        clock=time.monotonic,
        sample_period: float | None = None,
    ):
        self.send = send
        self.dt = float(period)
        # feedback may come faster than the control period: a cycle takes the first sample
        # stamped at least one period (less half a sample) after the previous cycle's
        self.sample_period = float(sample_period or period)
        self._last_stamp: float | None = None
        self._due: float | None = None  # robot time the last cycle was due
        self.tip_offset = np.asarray(tip_offset, dtype=float).reshape(3)
        self.limits, self.clock = limits, clock
        self.pose_source, self.wrench_source = pose_source, wrench_source
        self._cond = threading.Condition()
        self._pose = None  # (p_tip, R, stamp, wall time)
        self._n_pose = self._n_seen = 0
        self._wrench = None  # (w, wall time): the last sample
        self._w_new: list[np.ndarray] = []  # the samples since the last cycle
        self._cycle_samples = np.zeros((0, 6))  # those the last cycle took
        self._cycle_wrench: np.ndarray | None = None  # their mean, taken at the cycle
        self._error: str | None = None  # a feedback error, raised at the next cycle
        self._stopping = False
        self._cmd: tuple[np.ndarray, np.ndarray] | None = None  # tip centre, R
        self._sent: np.ndarray | None = None  # the tip centre last sent (correction included)
        self._correction = np.zeros(3)  # the hold integrator's (module docstring)
        self._compliant_axis: np.ndarray | None = None  # a descent's approach axis
        self._touching = False  # after the contact's onset: the integrator rests
        self._held = False  # no new setpoint since the last cycle
        self.n_commands = 0
        # each compliant descent at the control rate, untared (/touch/force_trace)
        self.force_trace = ForceTraceRecorder()
        self._reflex = ReflexWatch(limits.reflex_threshold)
        # robot time the control cycles spanned: more than cycles * dt when this process
        # cannot keep up (the touch then runs slower than planned, never faster)
        self.cycles, self.cycle_time = 0, 0.0

    # ---- feedback (any thread) ------------------------------------------------------------------
    def on_pose(self, p, R, stamp: float) -> None:
        R = np.asarray(R, dtype=float)
        p_tip = np.asarray(p, dtype=float) + R @ self.tip_offset
        with self._cond:
            self._pose = (p_tip, R, float(stamp), self.clock())
            self._n_pose += 1
            self._cond.notify_all()

    def on_wrench(self, w) -> None:
        w = np.asarray(w, dtype=float).reshape(6)
        with self._cond:
            self._wrench = (w, self.clock())
            self._reflex.sample(w, self._wrench[1])
            self._w_new.append(w)
            self._cond.notify_all()

    def feedback_error(self, why: str) -> None:
        with self._cond:
            self._error = why
            self._cond.notify_all()

    def clear_error(self) -> None:
        with self._cond:
            self._error = None

    @property
    def error(self) -> str | None:
        """The last feedback error (a message in the wrong frame), if any."""
        with self._cond:
            return self._error

    def stop(self) -> None:
        """Shutting down: the running touch faults at its next cycle."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()

    def missing_feedback(self) -> list[str]:
        """Sources that never sent a sample."""
        with self._cond:
            return [
                s
                for s, v in ((self.pose_source, self._pose), (self.wrench_source, self._wrench))
                if v is None
            ]

    def wait_for_feedback(self, timeout: float) -> list[str]:
        """Wait up to ``timeout`` s for a first pose and wrench (or a feedback error);
        returns what is missing."""
        end = self.clock() + timeout
        with self._cond:
            while (
                (self._pose is None or self._wrench is None)
                and not self._stopping
                and self._error is None
            ):
                left = end - self.clock()
                if left <= 0:
                    break
                self._cond.wait(min(left, 0.05))
        return self.missing_feedback()

    # ---- the robot interface --------------------------------------------------------------------
    def now(self) -> float:
        with self._cond:
            return self._pose[2] if self._pose is not None else 0.0

    def sample_time(self) -> float:
        """Robot time of the sample the last control cycle acted on (``now()`` before any)."""
        stamp = self._last_stamp  # (written by the cycles, on the caller's thread)
        return self.now() if stamp is None else stamp

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        with self._cond:
            if self._pose is None:
                raise TouchFault(f"no pose received on {self.pose_source}")
            return self._pose[0].copy(), self._pose[1].copy()

    def wrench(self) -> np.ndarray:
        with self._cond:
            if self._wrench is None:
                raise TouchFault(f"no wrench received on {self.wrench_source}")
            w = self._cycle_wrench  # before the first cycle: the last sample
            return (self._wrench[0] if w is None else w).copy()

    def wrench_samples(self) -> np.ndarray:
        """(k >= 0, 6) the samples that came for the last cycle (``wrench()``: their mean)."""
        with self._cond:
            return self._cycle_samples.copy()

    def commanded_pose(self) -> tuple[np.ndarray, np.ndarray]:
        cmd = self._cmd
        return self.tool_pose() if cmd is None else (cmd[0].copy(), cmd[1].copy())

    def command(self, p, R, v=None, acc=None) -> None:
        p = np.asarray(p, dtype=float)
        R = np.asarray(R, dtype=float)
        sent = p + self._correction
        self._check_command(sent, R)
        self._cmd = (p.copy(), R.copy())
        self._held = False
        self._send(sent, R)

    def cycle(self, integrate: bool = True) -> tuple[np.ndarray, np.ndarray]:
        lim = self.limits
        with self._cond:
            start = self.clock()
            while not self._next_sample_ready() and not self._stopping and self._error is None:
                seen = self._pose[3] if self._pose is not None else start
                left = max(seen, start) + lim.watchdog - self.clock()
                if left <= 0:
                    break
                self._cond.wait(left)
            if self._stopping:
                raise TouchFault("touch_executor is shutting down")
            if self._error is not None:
                raise TouchFault(self._error)
            now = self.clock()
            if not self._next_sample_ready():
                age = (now - self._pose[3]) * 1e3 if self._pose else float("inf")
                raise self._silence(
                    f"feedback watchdog: no pose on {self.pose_source} for {age:.0f} ms "
                    f"(limit {lim.watchdog * 1e3:.0f} ms); holding position"
                )
            # After a pause of this process the pose and the wrench wait in the queue
            # together: give the wrench taken with this pose a moment to be delivered.
            grace = now + WRENCH_GRACE
            while (self._wrench is None or now - self._wrench[1] > lim.watchdog) and now < grace:
                self._cond.wait(grace - now)
                now = self.clock()
            if self._wrench is None or now - self._wrench[1] > lim.watchdog:
                age = (now - self._wrench[1]) * 1e3 if self._wrench else float("inf")
                raise self._silence(
                    f"feedback watchdog: no wrench on {self.wrench_source} for {age:.0f} ms "
                    f"(limit {lim.watchdog * 1e3:.0f} ms); holding position"
                )
            self._n_seen = self._n_pose
            self._cycle_samples, self._w_new = np.array(self._w_new).reshape(-1, 6), []
            if len(self._cycle_samples):
                self._cycle_wrench = self._cycle_samples.mean(axis=0)
            else:  # a wrench slower than the cycles (within the watchdog): its last sample
                self._cycle_wrench = self._wrench[0].copy()
            stamp = self._pose[2]
            if self._last_stamp is not None:
                self.cycles += 1
                self.cycle_time += stamp - self._last_stamp
            if self._due is None or stamp == self._last_stamp:
                self._due = stamp
            else:  # on schedule; a lag of more than one period is not made up
                self._due = max(self._due + self.dt, stamp - self.dt)
            self._last_stamp = stamp
            p_tip, R_tip = self._pose[0].copy(), self._pose[1].copy()
            self.force_trace.add(stamp, self._cycle_wrench[:3], p_tip)
        if integrate and self._cmd is not None and not self._touching:
            self._integrate_hold(p_tip)
        self._held = True
        return p_tip, R_tip

    def _silence(self, why: str) -> TouchFault:
        """A feedback stop: the robot's reflex after a wrench at its threshold, else ``why``."""
        last_at = self._wrench[1] if self._wrench is not None else -np.inf
        return self._reflex.fault(why, last_at)

    def _integrate_hold(self, p_tip: np.ndarray) -> None:
        """One step of the hold integrator (module docstring). Holding still, it sends the
        corrected setpoint itself; in a descent the next command carries it."""
        e = self._cmd[0] - p_tip
        if self._compliant_axis is not None:
            a = self._compliant_axis
            e = e - a * (e @ a)
        elif not self._held:
            return  # a move: its lag is not a static error
        c = self._correction + HOLD_GAIN * self.dt * e
        n = float(np.linalg.norm(c))
        self._correction = c if n <= HOLD_LIMIT else c * (HOLD_LIMIT / n)
        if self._held:
            sent = self._cmd[0] + self._correction
            self._check_command(sent, self._cmd[1])
            self._send(sent, self._cmd[1])

    def begin_compliant(self, axis, k) -> None:
        a = np.asarray(axis, dtype=float).reshape(3)
        self._compliant_axis = a / np.linalg.norm(a)
        self._touching = False
        with self._cond:
            tip = self._pose[0] if self._pose is not None else np.zeros(3)
        self.force_trace.begin(tip, self._compliant_axis)

    def contact_onset(self) -> None:
        self._touching = True

    def end_compliant(self) -> None:
        self.force_trace.stop()
        self._compliant_axis = None
        self._touching = False

    def _next_sample_ready(self) -> bool:
        """A pose sample not used yet, stamped at the next cycle's due time (or one whose
        stamp does not move: a robot that does not stamp its feedback)."""
        if self._n_pose == self._n_seen:
            return False
        last, stamp = self._last_stamp, self._pose[2]
        if last is None or stamp == last:
            return True
        return stamp >= self._due + self.dt - 0.5 * self.sample_period

    def reachable(self, centres, R):
        return None  # the workspace box (GuardedTouch.workspace) is the check here

    def recover(self) -> None:
        self.hold()

    def hold(self) -> None:
        """Command the measured pose (stop where the arm is); nothing without feedback."""
        with self._cond:
            pose = self._pose
        if pose is None:
            return
        self._cmd = (pose[0].copy(), pose[1].copy())
        self._correction = np.zeros(3)
        self._send(pose[0], pose[1])

    # ---- commands -------------------------------------------------------------------------------
    def _send(self, p_tip: np.ndarray, R: np.ndarray) -> None:
        self.n_commands += 1
        self._sent = np.array(p_tip, dtype=float)
        self.send(p_tip - R @ self.tip_offset, R)

    def _check_command(self, p: np.ndarray, R: np.ndarray) -> None:
        lim = self.limits
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
            raise TouchFault("refused command: non-finite pose")
        if np.any(p < lim.workspace_min) or np.any(p > lim.workspace_max):
            raise TouchFault(
                f"refused command: tip {np.round(p, 4).tolist()} outside the workspace box "
                f"{np.round(lim.workspace_min, 4).tolist()} .. "
                f"{np.round(lim.workspace_max, 4).tolist()}"
            )
        # A step is measured from the previous command or from the measured tip, whichever is
        # nearer: moving the setpoint back onto the arm (releasing a press) is never a jump;
        # nor is moving it onto the arm plus the hold correction (commanding "stay here" after
        # a press: at most HOLD_LIMIT from the arm, more than one step at 1 kHz).
        here = self.tool_pose()[0]
        prev = self._sent if self._sent is not None else here
        step = float(
            min(
                np.linalg.norm(p - prev),
                np.linalg.norm(p - here),
                np.linalg.norm(p - here - self._correction),
            )
        )
        if step > lim.max_step or step > lim.max_command_speed * self.dt * 1.0001:
            raise TouchFault(
                f"refused command: a {step * 1e3:.2f} mm step in one cycle (limits "
                f"{lim.max_step * 1e3:.2f} mm, {lim.max_command_speed:.2f} m/s x "
                f"{self.dt * 1e3:.1f} ms)"
            )
        if self._cmd is not None and np.array_equal(R, self._cmd[1]):
            return  # the held orientation (every cycle of a touch): no turn
        R_here = self.tool_pose()[1]
        R_prev = self._cmd[1] if self._cmd is not None else R_here
        turn = float(min(_angle(R_prev, R), _angle(R_here, R)))
        if turn > lim.max_angular_speed * self.dt * 1.0001:
            raise TouchFault(
                f"refused command: a {np.degrees(turn):.2f} deg turn in one cycle (limit "
                f"{lim.max_angular_speed:.2f} rad/s x {self.dt * 1e3:.1f} ms)"
            )


def _angle(R0: np.ndarray, R1: np.ndarray) -> float:
    """rad: the rotation angle from R0 to R1."""
    return float(np.linalg.norm(pin.log3(R0.T @ R1)))
