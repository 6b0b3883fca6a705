"""The guarded touch's settings and motion profiles: timing, speeds, limits, stiffness, the
min-jerk profile and the tool orientation for an approach direction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MotionConfig:
    move_speed: float = 0.25  # m/s peak of the min-jerk approach moves
    move_angular_speed: float = 1.0  # rad/s peak of the tool's turn in those moves
    min_move_time: float = 0.15  # s: the shortest move (but see move_acceleration)
    # m/s^2: a move shorter than min_move_time allows at this peak acceleration (min-jerk:
    # 5.774 distance / T^2) takes only as long as that: a 1 mm rise 0.054 s at 2 m/s^2,
    # not 0.15 s; longer moves as before. 0: min_move_time for every move (a real robot's
    # preset, whose controller lags its setpoint). config/sim.yaml: 2 m/s^2 (5 m/s^2 made
    # the stiff moves of touch-sim-bench --map taskboard_connector collide: 2 reflexes in 20)
    move_acceleration: float = 0.0
    settle_time: float = 0.1  # s after each approach move (the integrator pulls in)
    # m: the stiff approach stops this far above the target's start and the compliant descent
    # covers the rest, for a robot whose stiff moves overshoot by more than the localizer's
    # clearance (a fixed-gain controller without feed-forward); 0 for the sim's own controller
    descent_lead: float = 0.0
    tare_time: float = 0.01  # s of wrench samples averaged for the tare
    debounce_time: float = 0.01  # s the force must stay above the threshold
    contact_onset_force: float = 1.0  # N: from here on the descent treats the tip as in contact
    stiffen_time: float = 0.05  # s to ramp the approach-axis stiffness back up after contact
    retract_speed: float = 0.15  # m/s peak of the retract move
    # m: a touch backs out this far above where the tip stopped (or to its start, if nearer)
    # and the next move rises to its own traverse level from there; 0: back to the level
    # the tip came over at, the default for a real robot's preset, whose controller lags
    # its setpoint (the retract's check waits for it; a rise straight into a traverse does
    # not). config/sim.yaml: 1 mm
    retract_lift: float = 0.0
    end_of_travel_wait: float = 0.2  # s to wait at the setpoint's end for the tip to catch up
    # m/s^2: peak acceleration of the descent's setpoint across a span of free travel (a
    # target's free_travel, where no face can be met; its peak speed is move_speed). 0: at
    # the approach speed all the way, the default for a real robot's preset until it has
    # been tried on one (config/sim.yaml: 2)
    free_travel_acceleration: float = 0.0
    # m: ... and back at the approach speed this far before the span ends, for the tip's
    # lag behind it to settle: without it the tip met taskboard_connector's socket 1 mm
    # after a span at 26.6 N peak (18.9 N at the approach speed all the way; 19.4 N with it)
    free_travel_settle: float = 0.001
    travel_overshoot: float = 0.002  # m: setpoint run beyond max_travel + 1.5 threshold / K
    max_tracking_error: float = 0.02  # m: a larger error is a controller FAULT
    max_move_force: float = 30.0  # N: a larger force during a free move is a collision FAULT
    max_contact_force: float = 30.0  # N: a larger force while touching stops it with a FAULT
    force_limit_time: float = 0.005  # s above max_contact_force (an impact spike is 1-2 ms)
    # N: a force AGAINST the approach beyond this, for debounce_time while descending, is a
    # FAULT (a reversed wrench sign, or a drifting wrench; guarded_touch.DescentWatch): above
    # the 1-2 N bias of a model-based wrench estimate and its change along a descent
    # (docs/real-robot.md), below the 4 N the localizer's touches press with, so a reversed
    # sign is caught before the tip presses harder than a good touch does
    reverse_force_limit: float = 3.0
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
    sweep_climb_time_max: float = 5.0  # s of climbing (and landing after it) allowed per sweep


@dataclass
class ApproachStiffness:
    """Stiffness along the approach (N/m): while moving, and while descending / pressing.
    With a fixed-gain controller both are its translational stiffness."""

    moving: float = 6000.0
    touching: float = 400.0


def min_jerk(s: float) -> tuple[float, float, float]:
    """Min-jerk profile: position, velocity and acceleration factors for s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return (
        s**3 * (10 - 15 * s + 6 * s * s),
        30 * s * s * (1 - s) ** 2,
        60 * s * (1 - s) * (1 - 2 * s),
    )


def move_progress(x: float, n: int, periods: float) -> float:
    """A min-jerk move's progress (in periods of its n) one cycle on from x: by the periods
    the last cycle took (GuardedTouch.periods_elapsed: a late cycle made up on the robot's
    clock, as the descent's), but by one where that step would be longer than the profile's
    peak step (1.875 / n of the move): never faster than planned."""
    if periods > 1.0 and min_jerk(min(x + periods, n) / n)[0] - min_jerk(x / n)[0] > 1.875 / n:
        periods = 1.0
    return min(float(n), x + periods)


def tool_rotation(approach: np.ndarray) -> np.ndarray:
    """Probe orientation whose z axis is the approach direction.

    x is the robot's +x projected onto the plane normal to the approach (the probe frame of
    Franka's ready posture for a vertical approach), or the robot's -z when the approach is
    along x.
    """
    a = np.asarray(approach, dtype=float)
    a = a / np.linalg.norm(a)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 0.0, -1.0])
    x = ref - (ref @ a) * a
    x /= np.linalg.norm(x)
    y = np.cross(a, x)
    return np.column_stack([x, y, a])


class DescentSetpoint:
    """The compliant descent's setpoint along the approach, one control step at a time:
    at ``speed`` to ``s_end`` (m of travel), but across the spans of ``free`` travel ((from,
    to), m, where no face can be met) as fast as ``fast`` allows.

    The spans are of the tip's travel, not the setpoint's: on the soft approach axis the tip
    lags its setpoint by about a millimetre (friction against 400 N/m), so the setpoint
    speeds up only while the tip is inside a span and slows down, at ``acc`` (m/s^2), in
    time for the tip to leave it at ``speed``: every face is met at the approach speed."""

    def __init__(self, s_end, speed, free=(), fast=0.25, acc=2.0, dt=0.001, settle=0.0):
        self.s_end, self.speed, self.dt = float(s_end), float(speed), float(dt)
        self.settle = float(settle)  # m at the approach speed before a span's end
        # (no acceleration: no speeding up)
        self.free = [(float(lo), float(hi)) for lo, hi in free if hi > lo] if acc > 0 else []
        self.fast, self.acc = max(float(fast), self.speed), float(acc)
        self.k, self.s, self.v = 0, 0.0, self.speed
        # without spans: k dt speed, the floats of the descent before spans existed
        self.n = int(np.ceil(self.s_end / self.speed / self.dt)) if not self.free else None

    def travels(self) -> np.ndarray | None:
        """Without spans: the travel (m) of every step's setpoint at once, the floats ``step``
        returns (k dt speed up to s_end); None with spans (they follow the tip)."""
        if self.n is None:
            return None
        return np.minimum(np.arange(1, self.n + 1) * self.dt * self.speed, self.s_end)

    def step(self, s_tip: float, periods: float = 1.0) -> tuple[float, float, float] | None:
        """(travel m, speed m/s, acceleration m/s^2) of the next step's setpoint, given the
        tip's travel now; None once the setpoint has reached s_end. ``periods``: the control
        periods of robot time the last cycle took (GuardedTouch.periods_elapsed, 1 to 2): a
        late cycle of a streamed robot is made up, so that the descent runs at ``speed`` on
        the robot's clock (at 1 kHz feedback under load the cycles took 2.2 ms, not 2: the
        descent ran at 9 mm/s, docs/time-to-hole.md). Across free travel a step is always
        one period (its fast setpoint would outrun the command checks' speed limit)."""
        if self.n is not None:
            self.k += periods
            if self.k > self.n:
                return None
            return min(self.k * self.dt * self.speed, self.s_end), self.speed, 0.0
        self.k += 1
        if self.s >= self.s_end:
            return None
        target = self.fast if self._room(s_tip) else self.speed
        dv_max = self.acc * self.dt
        dv = min(max(target - self.v, -dv_max), dv_max)  # (np.clip's value, without its ~4 us)
        self.v += dv
        self.s = min(self.s + self.v * self.dt, self.s_end)
        return self.s, self.v, dv / self.dt

    def _room(self, s_tip: float) -> bool:
        """The tip is inside a span with room to slow down to the approach speed before
        its end, and so is the setpoint: it leads the tip, whose lag closes as it slows
        (braking by the tip alone let it reach a face at 3 x the approach speed)."""
        v = min(self.v + self.acc * self.dt, self.fast)  # the speed if it speeds up now
        brake = (v**2 - self.speed**2) / (2 * self.acc) + 2 * v * self.dt
        ahead = max(s_tip, self.s) + brake + self.settle
        return any(lo <= s_tip and ahead < hi for lo, hi in self.free)
