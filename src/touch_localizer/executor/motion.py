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
    # preset, whose controller lags its setpoint). config/sim.yaml: 5 m/s^2 with move_jerk
    # (5 m/s^2 without a jerk bound made the stiff moves of touch-sim-bench --map
    # taskboard_connector collide: 2 reflexes in 20)
    move_acceleration: float = 0.0
    # m/s^3: ... and at this peak jerk (min-jerk: 60 distance / T^3), which a short move at a
    # higher move_acceleration exceeds first: the controller's torque rate bounds it (the
    # sim's 1 Nm/ms, docs/fr3-profile.md "Moves"). 0: no jerk bound (a real robot's preset)
    move_jerk: float = 0.0
    settle_time: float = 0.1  # s after each approach move (the integrator pulls in)
    # m: the settle ends early once the tip has stayed this close to its setpoint for
    # settle_hold (at rest: the tare needs it so), on the robot's clock, at most settle_time
    # after the move; 0: the whole settle_time (a real robot's preset)
    settle_tolerance: float = 0.0
    settle_hold: float = 0.01  # s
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
    # the approach axis stiff (ApproachStiffness.moving) while the descent's setpoint is
    # faster than the approach speed across free travel, compliant again before each face
    # band (SpanStiffness); False: compliant all the way (a real robot's preset)
    free_travel_stiff: bool = False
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


def move_floor(dist: float, m: MotionConfig) -> float:
    """s: the shortest time of a min-jerk move of ``dist`` m: ``min_move_time``, or less
    where the move's peak acceleration (5.774 dist / T^2) at ``move_acceleration`` and its
    peak jerk (60 dist / T^3) at ``move_jerk`` (if set) allow less."""
    floor = m.min_move_time
    if m.move_acceleration > 0:
        bound = float(np.sqrt(5.774 * dist / m.move_acceleration))
        if m.move_jerk > 0:
            bound = max(bound, float(np.cbrt(60.0 * dist / m.move_jerk)))
        floor = min(floor, bound)
    return floor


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
        self.soft_lead = 0.0  # m: the setpoint's lead on the tip when the axis stiffened
        self.soft_span = None  # the span the axis softened in last (stiff_allowed)
        # without spans: k dt speed, the floats of the descent before spans existed
        self.n = int(np.ceil(self.s_end / self.speed / self.dt)) if not self.free else None

    @classmethod
    def of_motion(cls, s_end, speed, free, m: MotionConfig, dt: float) -> DescentSetpoint:
        """The setpoint of a descent with ``m``'s free-travel settings."""
        acc, settle = m.free_travel_acceleration, m.free_travel_settle
        return cls(s_end, speed, free, m.move_speed, acc, dt, settle)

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

    @property
    def speeding(self) -> bool:
        """The setpoint runs faster than the approach speed (across free travel)."""
        return self.n is None and self.v > self.speed

    def stiffen(self, s_tip: float, ratio: float) -> None:
        """The axis turns ``1 / ratio`` x as stiff (SpanStiffness): the setpoint's lead on
        the tip (travel ``s_tip``) becomes ``ratio`` x what it was, the lead of the same
        force; the compliant lead is kept for ``soften``."""
        self.soft_lead = max(0.0, self.s - s_tip)
        self.s = min(s_tip + self.soft_lead * ratio, self.s_end)

    def soften(self, s_tip: float) -> None:
        """The axis turns compliant again: the setpoint leads the tip by the compliant lead
        it had at the approach speed before the span (the force that moves the tip at that
        speed against friction), whatever the stiff axis' braking left. The span it softens
        in is not stiffened again (``stiff_allowed``): the setpoint may speed up once more
        near its end, which would switch the stiffness back and forth."""
        self.s = min(s_tip + self.soft_lead, self.s_end)
        self.soft_span = self.span_of(s_tip)

    def stiff_allowed(self, s_tip: float) -> bool:
        """The tip is not in the span the axis softened in last."""
        return self.soft_span is None or self.span_of(s_tip) != self.soft_span

    def span_of(self, s_tip: float) -> int | None:
        return next((i for i, (lo, hi) in enumerate(self.free) if lo <= s_tip < hi), None)

    def _room(self, s_tip: float) -> bool:
        """The tip is inside a span with room to slow down to the approach speed before
        its end, and so is the setpoint: it leads the tip, whose lag closes as it slows
        (braking by the tip alone let it reach a face at 3 x the approach speed)."""
        v = min(self.v + self.acc * self.dt, self.fast)  # the speed if it speeds up now
        brake = (v**2 - self.speed**2) / (2 * self.acc) + 2 * v * self.dt
        ahead = max(s_tip, self.s) + brake + self.settle
        return any(lo <= s_tip and ahead < hi for lo, hi in self.free)


class SpanStiffness:
    """With ``free_travel_stiff``, the approach axis of a descent is stiff
    (``ApproachStiffness.moving``) while its setpoint runs faster than the approach speed
    across free travel (where no face can be met), and compliant again once it is back at it
    and so is the tip, or at the latest where the tip leaves the span. On the stiff axis the
    tip follows the fast setpoint within a tenth of the lag it has on the compliant one
    (about 1 mm against friction at 400 N/m), so the brake before a face band ends nearer it,
    and the stiff axis brakes the tip itself (softened as soon as the setpoint had braked, a
    tip still at 40 mm/s met taskboard_connector's socket at 25 mm/s, 34 N;
    docs/time-to-hole.md). At each switch the setpoint is moved so that the spring pulls the
    tip as it did at the approach speed (``DescentSetpoint.stiffen``, ``soften``): no jolt."""

    #: the tip counts as back at the approach speed within this factor of it
    SLOW = 1.2

    def __init__(self, on: bool, stiffness: ApproachStiffness):
        self.on, self.k = bool(on), stiffness
        self.stiff = False

    def update(self, setpoint: DescentSetpoint, s_tip: float, v_tip) -> float | None:
        """The approach axis' stiffness (N/m) to set now, or None to keep it; ``s_tip`` the
        tip's travel (m), ``v_tip`` its speed (m/s; None: not known yet)."""
        fast = self.on and setpoint.speeding
        if fast == self.stiff or (fast and not setpoint.stiff_allowed(s_tip)):
            return None
        slow = v_tip is not None and v_tip <= self.SLOW * setpoint.speed
        if self.stiff and not (slow or setpoint.span_of(s_tip) is None):
            return None  # braked, but the tip is not yet: stiff until it is
        if fast:
            setpoint.stiffen(s_tip, self.k.touching / self.k.moving)
        else:
            setpoint.soften(s_tip)
        self.stiff = fast
        return self.k.moving if fast else self.k.touching
