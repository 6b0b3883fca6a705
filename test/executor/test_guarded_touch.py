"""The ROS-free guarded touch on a stand-in arm: contact heights, tare, and its safety rules."""

import numpy as np
import pytest
from spring_arm import DOWN, SpringArm, SpringArmRobot

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness, MotionConfig
from touch_localizer.executor.result import CONTACT, FAULT, NO_CONTACT, ForceLimit
from touch_localizer.executor.sweep import run_sweep
from touch_localizer.executor.target import SweepSpec, TouchTarget

BOX = (np.array([0.3, -0.2, -0.05]), np.array([0.7, 0.2, 0.2]))


def _touching(arm=None, **motion):
    robot = SpringArmRobot(arm or SpringArm())
    k = robot.arm.K
    gt = GuardedTouch(robot, MotionConfig(**motion), ApproachStiffness(k, k), 0.0, BOX)
    return robot, gt


def test_touch_reports_the_floor_height_and_retracts():
    robot, gt = _touching()
    start = np.array([0.5, 0.0, 0.01])
    res = gt.touch(TouchTarget(start, DOWN, 0.02, 0.02, 4.0))
    assert res.status == CONTACT, res.reason
    # pressed into the floor by about threshold / k_env (20 um), never more than 50 um
    assert -50e-6 < res.point[2] - robot.arm.floor_z < 0.0
    assert res.force > 4.0
    assert abs(robot.arm.p[2] - start[2]) < MotionConfig().retract_tolerance  # back at the start
    assert set(res.phases) == {"approach", "descend", "retract"}


def test_with_a_retract_lift_it_backs_out_only_that_far_above_where_it_stopped():
    lift = 0.001
    robot, gt = _touching(retract_lift=lift)
    tol = MotionConfig().retract_tolerance
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert abs(robot.arm.p[2] - (res.point[2] + lift)) < tol  # the next move rises from here
    # a touch that stopped less than the lift below its start backs out to the start
    near = robot.arm.p + [0.0, 0.0, -0.0008]
    gt.touch(TouchTarget(near, DOWN, 0.02, 0.02, 4.0))
    assert abs(robot.arm.p[2] - near[2]) < tol


def test_a_retract_lift_within_the_retract_tolerance_backs_out_twice_the_tolerance():
    # a soft controller's preset: the retract's check lets the tip lag 2 mm
    robot, gt = _touching(retract_lift=0.001, retract_tolerance=0.002)
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert abs(robot.arm.p[2] - (res.point[2] + 0.004)) < 0.002


def test_on_contact_has_the_result_before_the_retract():
    robot, gt = _touching()
    seen = []
    gt.on_contact = lambda r: seen.append((r.status, r.point.copy(), robot.arm.p[2]))
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    ((status, point, z_then),) = seen
    assert status == res.status == CONTACT and np.array_equal(point, res.point)
    assert abs(z_then - robot.arm.floor_z) < 1e-4  # the tip still at the floor, not retracted


def test_free_travel_crossed_faster_with_the_same_height():
    free = (0.002, 0.008)  # of the 10 mm between the start and the floor
    heights, times = [], []
    for spans in ((), free):
        robot, gt = _touching(free_travel_acceleration=2.0)
        res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.01, 4.0, free_travel=spans))
        assert res.status == CONTACT, res.reason
        heights.append(res.point[2])
        times.append(res.phases["descend"])
    assert times[1] < times[0] - 0.3  # 6 mm at up to 0.25 m/s instead of 10 mm/s
    assert heights[1] == pytest.approx(heights[0], abs=5e-6)


@pytest.mark.parametrize(
    "free, words",
    [
        ((0.001,), "pairs"),
        ((0.0, np.nan), "finite"),
        ((0.004, 0.002), "increase"),
        ((-0.001, 0.002), "increase"),
        ((0.002, 0.03), "max_travel"),
        ("ab", "numbers"),
    ],
)
def test_bad_free_travel_faults_before_any_motion(free, words):
    robot, gt = _touching()
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0, free_travel=free))
    assert res.status == FAULT and "free_travel" in res.reason and words in res.reason
    assert robot.commands == 0


def test_no_contact_when_the_floor_is_beyond_max_travel():
    robot, gt = _touching(SpringArm(floor_z=-0.03))
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert res.status == NO_CONTACT
    assert res.travel == pytest.approx(0.02, abs=1e-4)


def test_tare_before_every_touch_removes_a_changing_bias():
    robot, gt = _touching()
    for bias_z in (1.5, -2.0):  # a wrench estimate's pose-dependent bias of 1-2 N
        robot.arm.bias[:] = 0.0
        robot.arm.bias[2] = bias_z
        res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
        assert res.status == CONTACT
        assert gt.tare[2] == pytest.approx(bias_z)
        assert -50e-6 < res.point[2] < 0.0


def test_force_limit_stops_retracts_and_faults():
    # a debounce long enough for the spring to press past the limit before it triggers
    robot, gt = _touching(max_contact_force=10.0, debounce_time=0.5)
    start = np.array([0.5, 0.0, 0.01])
    res = gt.touch(TouchTarget(start, DOWN, 0.02, 0.02, 4.0))
    assert res.status == FAULT
    assert "force limit" in res.reason and "retracted" in res.reason
    assert abs(robot.arm.p[2] - start[2]) < 1e-3  # lifted off again
    assert robot.arm.force()[2] == 0.0


@pytest.mark.parametrize("dt, cycles", [(0.001, 5), (0.002, 3), (0.004, 2), (0.01, 2)])
def test_the_force_limit_needs_force_limit_time_over_it_and_two_samples(dt, cycles):
    """5 ms over the limit trips it: never sooner (2.5 cycles at 500 Hz is 3, not 2) and
    never on one sample (a 1-2 ms impact at a low feedback rate)."""
    robot = SpringArmRobot(SpringArm(dt=dt))
    gt = GuardedTouch(robot, MotionConfig(max_contact_force=30.0), ApproachStiffness(), 0.0, BOX)
    over = 0
    for _ in range(cycles - 1):
        over = gt.check_force_limit(31.0**2, over)
    with pytest.raises(ForceLimit, match=f"for {cycles * dt * 1e3:.0f} ms"):
        gt.check_force_limit(31.0**2, over)
    assert gt.check_force_limit(31.0**2, gt.check_force_limit(29.0**2, over)) == 1


@pytest.mark.parametrize(
    "start, approach, words",
    [
        ([0.9, 0.0, 0.01], DOWN, "outside the workspace"),
        ([0.5, 0.0, 0.01], [0.0, 0.0, np.nan], "non-finite"),
        ([0.5, 0.0, 0.01], [0.0, 0.0, -2.0], "unit vector"),
        ([0.5, 0.0, -0.04], DOWN, "outside the workspace"),  # end of travel below the box
    ],
)
def test_bad_targets_fault_before_any_motion(start, approach, words):
    robot, gt = _touching()
    res = gt.touch(TouchTarget(start, approach, 0.02, 0.02, 4.0))
    assert res.status == FAULT and words in res.reason
    assert robot.commands == 0


def test_sweep_slides_pressed_and_samples_the_floor():
    robot, gt = _touching()
    start = np.array([0.5, 0.0, 0.01])
    res = run_sweep(
        gt,
        TouchTarget(
            start, DOWN, 0.02, 0.02, 4.0, sweep=SweepSpec([[0.505, 0.0, 0.01]], 3.0, 0.0005, 0.001)
        ),
    )
    assert res.status == CONTACT, res.reason
    assert len(res.samples) >= 8 and not res.dropped
    assert np.all(np.abs(res.samples[:, 2]) < 50e-6)
    assert res.samples[-1, 0] > 0.504


def test_move_floor_bounds_a_short_move_by_acceleration_and_jerk():
    from touch_localizer.executor.motion import move_floor

    m = MotionConfig(move_acceleration=5.0)
    assert move_floor(0.01, MotionConfig()) == 0.15  # a real robot's preset: min_move_time
    assert move_floor(0.01, m) == pytest.approx(np.sqrt(5.774 * 0.01 / 5.0))
    jerk = MotionConfig(move_acceleration=5.0, move_jerk=400.0)
    assert move_floor(0.01, jerk) == pytest.approx(np.cbrt(60.0 * 0.01 / 400.0))  # 0.114 s
    assert move_floor(0.1, jerk) == 0.15  # a long move: min_move_time, as before


def test_a_settle_tolerance_ends_the_settle_once_the_tip_rests_with_the_same_height():
    heights, approach = [], []
    for tol in (0.0, 5e-5):
        robot, gt = _touching(settle_time=0.2, settle_tolerance=tol)
        res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
        assert res.status == CONTACT, res.reason
        heights.append(res.point[2])
        approach.append(res.phases["approach"])
    assert approach[1] < approach[0] - 0.1  # the arm's 5 ms lag settles in tens of ms
    assert heights[1] == pytest.approx(heights[0], abs=5e-6)


class _StiffnessLog(SpringArmRobot):
    def __init__(self, arm):
        super().__init__(arm)
        self.stiffness = []

    def set_axis_stiffness(self, axis, k):
        self.stiffness.append(k)


def test_free_travel_stiff_stiffens_across_the_span_and_softens_before_the_face():
    heights = []
    for stiff in (False, True):
        robot = _StiffnessLog(SpringArm())
        motion = MotionConfig(free_travel_acceleration=2.0, free_travel_stiff=stiff)
        gt = GuardedTouch(robot, motion, ApproachStiffness(6000.0, 400.0), 0.0, BOX)
        spans = (0.002, 0.008)
        res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.01, 4.0, free_travel=spans))
        assert res.status == CONTACT, res.reason
        heights.append(res.point[2])
        descent = robot.stiffness[: len(robot.stiffness) - round(motion.stiffen_time / gt.dt)]
        # the descent: stiff for the span, compliant again before it ends (the retract's ramp
        # follows)
        assert descent == ([6000.0, 400.0] if stiff else [])
    assert heights[1] == pytest.approx(heights[0], abs=5e-6)
