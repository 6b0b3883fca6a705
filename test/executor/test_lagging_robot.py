"""The guarded touch on a streamed fixed-gain robot (the touch executor's case, docs/time-to-hole.md
"The real-robot path"): late control cycles made up on the robot's clock, and no stiffening
hold where the stiffness does not change."""

import numpy as np
import pytest
from spring_arm import DOWN, SpringArm, SpringArmRobot

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness, MotionConfig, min_jerk, move_progress
from touch_localizer.executor.result import CONTACT
from touch_localizer.executor.target import TouchTarget

BOX = (np.array([0.3, -0.2, -0.05]), np.array([0.7, 0.2, 0.2]))
SPEED = 0.01  # m/s: the touch's approach speed (test/sim/test_touch_pinned.py)


class LateRobot(SpringArmRobot):
    """A streamed robot whose every ``every``-th control cycle ran late: it acted on the
    sample one period after the one due (the arm moved on meanwhile), as StreamedRobot's
    cycles do in a busy process."""

    def __init__(self, arm, every=4):
        super().__init__(arm)
        self.every, self.n = every, 0

    def cycle(self, integrate=True):
        self.n += 1
        if self.n % self.every == 0:
            self.arm.step()
            self.t += self.dt
        return super().cycle(integrate)


def _touching(robot, stiffness=None, **motion):
    k = robot.arm.K
    stiffness = stiffness or ApproachStiffness(k, k)
    return GuardedTouch(robot, MotionConfig(**motion), stiffness, 0.0, BOX)


def _target():
    return TouchTarget(np.array([0.5, 0.0, 0.006]), DOWN, 0.02, SPEED, 4.0)


def test_late_cycles_are_made_up_on_the_robots_clock():
    on_time = _touching(SpringArmRobot(SpringArm())).touch(_target())
    late_robot = LateRobot(SpringArm())
    late = _touching(late_robot).touch(_target())
    assert late.status == on_time.status == CONTACT, late.reason
    # on the robot's clock the descent runs at the approach speed, and the settle as long
    assert late.phases["descend"] == pytest.approx(on_time.phases["descend"], abs=0.006)
    # (counted in cycles, one late in four made it 25 % longer)
    counted = _touching(LateRobot(SpringArm()))
    counted.periods_elapsed = lambda: 1.0
    slow = counted.touch(_target())
    assert slow.phases["descend"] > 1.2 * on_time.phases["descend"]
    # the settle before the tare: its time on the robot's clock, in fewer cycles
    t0, n0 = late_robot.t, late_robot.n
    _touching(late_robot).idle(0.1)
    assert late_robot.t - t0 == pytest.approx(0.1, abs=late_robot.dt)
    assert late_robot.n - n0 == 80
    assert abs(late.point[2] - on_time.point[2]) < 2e-6  # the same contact


def test_the_settle_is_its_cycles_on_a_robot_whose_clock_does_not_move():
    robot = SpringArmRobot(SpringArm())
    robot.now = lambda: 0.0  # feedback without stamps
    _touching(robot).idle(0.1)
    assert robot.t == pytest.approx(0.1)  # 100 cycles of 1 ms, then done


def test_a_late_cycle_counts_at_most_two_periods():
    robot = SpringArmRobot(SpringArm())
    gt = _touching(robot)
    gt.cycle()
    robot.t += 5 * robot.dt  # a pause: at most one period is made up
    gt.cycle()
    assert gt.periods_elapsed() == 2.0
    gt.cycle()
    assert gt.periods_elapsed() == 1.0


def test_a_fixed_gain_robot_retracts_without_the_stiffening_hold():
    k = SpringArm().K
    fixed = _touching(SpringArmRobot(SpringArm())).touch(_target())
    ramped = _touching(SpringArmRobot(SpringArm()), ApproachStiffness(2 * k, k)).touch(_target())
    assert fixed.status == ramped.status == CONTACT
    stiffen = MotionConfig().stiffen_time
    assert ramped.phases["retract"] - fixed.phases["retract"] == pytest.approx(stiffen, abs=0.002)


def test_a_move_makes_up_late_cycles_only_within_its_peak_step():
    n = 100
    assert move_progress(0.0, n, 2.0) == 2.0  # the slow start: made up
    assert move_progress(49.0, n, 2.0) == 50.0  # at the peak speed: one period
    assert move_progress(99.0, n, 2.0) == 100.0  # never past the end
    x, xs = 0.0, [0.0]
    while x < n:
        x = move_progress(x, n, 2.0)
        xs.append(x)
    s = [min_jerk(v / n)[0] for v in xs]
    assert max(np.diff(s)) <= 1.875 / n + 1e-12  # never faster than planned
    assert len(xs) - 1 < 0.8 * n  # but every late cycle it could, made up
