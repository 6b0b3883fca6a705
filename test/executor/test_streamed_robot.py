"""The executor's streamed robot: the guarded touch at the feedback rate, with its command
checks, feedback watchdog and hold, against a SpringArm fed from another thread.

The robot's clock is the feeder's own time: it advances only when the feeder runs, so a
feeder thread that the OS does not schedule for a while (a loaded machine) is a pause of the
robot, not a feedback gap. Only a deliberate stop of the feedback can trip the watchdog."""

import threading
import time

import numpy as np
import pinocchio as pin
import pytest
from spring_arm import DOWN, R_DOWN, SpringArm

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness, MotionConfig
from touch_localizer.executor.rest import NOISE_DOF, NOISE_POOL_DOF, RestNoise
from touch_localizer.executor.result import CONTACT, FAULT, TouchFault
from touch_localizer.executor.streamed_robot import HOLD_LIMIT, SafetyLimits, StreamedRobot
from touch_localizer.executor.target import TouchTarget

PERIOD = 0.004  # s: 250 Hz feedback keeps the threads light on a shared machine
SILENCE = 0.3  # s of feeder time it runs on without feedback after a stop, then stands still
OFFSET = np.array([0.0, 0.0, 0.1])  # tip 10 cm along the controlled frame's z


class Feeder:
    """Plays the robot: steps the arm toward the last command and streams pose + wrench.

    ``t`` is the robot's time (the StreamedRobot's clock). After ``feeding`` is cleared the
    feeder keeps the clock going for ``SILENCE`` s without sending anything, then stops it;
    ``stopped_at`` is the clock when the feedback stopped."""

    def __init__(self, robot_ref, arm: SpringArm):
        self.arm, self.robot_ref = arm, robot_ref
        self.feeding = threading.Event()
        self.feeding.set()
        self.done = threading.Event()
        self.last_sent = None
        self.stopped_at = None
        self.t = 0.0
        self.thread = threading.Thread(target=self._run, daemon=True)

    def clock(self) -> float:
        return self.t

    def send(self, p_frame, R):
        self.last_sent = (np.array(p_frame), np.array(R))
        self.arm.cmd = np.asarray(p_frame) + R @ OFFSET  # the arm model works on the tip

    def _run(self):
        while not self.done.is_set():
            robot = self.robot_ref[0]
            if self.feeding.is_set():
                self.stopped_at = None
                self.arm.step()
                self.t += PERIOD
                robot.on_wrench(self.arm.force())
                robot.on_pose(self.arm.p - R_DOWN @ OFFSET, R_DOWN, self.t)
            else:
                if self.stopped_at is None:
                    self.stopped_at = self.t
                if self.t < self.stopped_at + SILENCE:
                    self.t += PERIOD
            time.sleep(PERIOD)


@pytest.fixture
def rig():
    arm = SpringArm(dt=PERIOD)
    ref = [None]
    feeder = Feeder(ref, arm)
    limits = SafetyLimits(np.array([0.3, -0.2, -0.05]), np.array([0.7, 0.2, 0.2]))
    robot = StreamedRobot(
        feeder.send, PERIOD, OFFSET, limits, "/pose", "/wrench", clock=feeder.clock
    )
    ref[0] = robot
    feeder.thread.start()
    k = arm.K
    motion = MotionConfig(settle_time=0.05, retract_tolerance=0.002)
    gt = GuardedTouch(
        robot, motion, ApproachStiffness(k, k), 0.0, (limits.workspace_min, limits.workspace_max)
    )
    assert robot.wait_for_feedback(2.0) == []
    yield arm, feeder, robot, gt
    feeder.done.set()
    feeder.thread.join(timeout=2.0)


def test_touch_through_streamed_feedback(rig):
    arm, feeder, robot, gt = rig
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert res.status == CONTACT, res.reason
    assert -50e-6 < res.point[2] < 0.0
    # the commands were of the controlled frame: the tip offset is taken off again
    p_frame, R = feeder.last_sent
    assert np.allclose(p_frame + R @ OFFSET, arm.cmd)


def test_watchdog_holds_and_faults_within_0_3_s_then_the_next_touch_works(rig):
    arm, feeder, robot, gt = rig
    out = {}

    def stop_feedback_mid_touch():
        while arm.force()[2] == 0.0:  # wait for the contact (mid-touch)
            time.sleep(0.001)
        feeder.feeding.clear()

    def touch():  # never triggers (a 5 s debounce): only the watchdog ends it
        out["res"] = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))

    debounce = gt.motion.debounce_time
    gt.motion.debounce_time = 5.0

    killer = threading.Thread(target=stop_feedback_mid_touch, daemon=True)
    killer.start()
    toucher = threading.Thread(target=touch, daemon=True)
    toucher.start()
    toucher.join(timeout=60.0)
    # The clock stands still SILENCE (0.3 s) after the stop: a touch that ends at all was
    # ended by a watchdog that fired within 0.3 s of robot time.
    assert "res" in out, "no FAULT within 0.3 s of the feedback stopping"
    res = out["res"]
    assert res.status == FAULT and "watchdog" in res.reason and "/pose" in res.reason
    assert feeder.stopped_at is not None  # it faulted after the stop, not before
    gt.motion.debounce_time = debounce
    # held: the last command is the last measured pose (where the arm is)
    assert np.allclose(feeder.last_sent[0] + R_DOWN @ OFFSET, arm.p, atol=1e-6)
    feeder.feeding.set()
    ok = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert ok.status == CONTACT, ok.reason


def test_commands_are_range_checked_before_they_are_sent(rig):
    arm, feeder, robot, gt = rig
    p, R = robot.tool_pose()
    n = robot.n_commands
    for bad, words in (
        (p + [0.0, 0.0, 0.01], "step"),  # a 10 mm jump in one cycle
        (np.array([0.9, 0.0, 0.05]), "outside the workspace"),
        (np.array([np.nan, 0.0, 0.05]), "non-finite"),
    ):
        with pytest.raises(TouchFault, match=words):
            robot.command(bad, R)
    assert robot.n_commands == n  # nothing was sent


def test_feedback_error_faults_the_touch(rig):
    arm, feeder, robot, gt = rig
    robot.feedback_error("feedback on /pose is in frame 'world', the preset expects 'fr3_link0'")
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert res.status == FAULT and "'world'" in res.reason and "'fr3_link0'" in res.reason


def test_no_feedback_is_reported_by_source():
    robot = StreamedRobot(lambda p, R: None, PERIOD, OFFSET, SafetyLimits(), "/pose", "/wrench")
    t0 = time.monotonic()
    assert robot.wait_for_feedback(0.2) == ["/pose", "/wrench"]
    assert time.monotonic() - t0 >= 0.2


def test_a_large_turn_is_commanded_in_bounded_steps(rig):
    arm, feeder, robot, gt = rig
    limit = robot.limits.max_angular_speed * robot.dt  # rad per cycle
    p, R0 = robot.tool_pose()
    turned = R0 @ pin.exp3(np.array([0.0, 0.0, np.pi / 2]))  # 90 deg about the tool axis
    with pytest.raises(TouchFault, match="turn in one cycle"):
        robot.command(p, turned)  # the same turn in one cycle is refused
    sent = []
    send = robot.send
    robot.send = lambda p_frame, R: (sent.append(np.array(R)), send(p_frame, R))
    gt.motion.move_angular_speed = 0.5 * robot.limits.max_angular_speed
    gt.move_to(p, turned, gt.motion.move_speed)
    steps = [np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(sent, sent[1:], strict=False)]
    assert len(steps) > np.pi / 2 / limit  # more cycles than the turn needs at the limit
    assert max(steps) <= limit
    assert np.allclose(sent[-1], turned, atol=1e-9)


def test_a_late_cycle_is_made_up_by_the_next_one_and_no_more():
    """Cycles are due every period of robot time: after a cycle that caught the 3 ms sample
    (the 2 ms one was missed), the next takes the 4 ms sample; one period is never run on
    two samples of the same period."""
    limits = SafetyLimits(watchdog=0.02)
    robot = StreamedRobot(lambda p, R: None, 0.002, OFFSET, limits, sample_period=0.001)
    robot.on_wrench(np.zeros(6))
    taken = []
    for stamp in (0.0, 0.003, 0.004, 0.006):
        robot.on_pose(np.array([0.5, 0.0, 0.1]), R_DOWN, stamp)
        robot.cycle()
        taken.append(robot.now())
    assert taken == [0.0, 0.003, 0.004, 0.006]
    robot.on_pose(np.array([0.5, 0.0, 0.1]), R_DOWN, 0.007)  # half a period on: not due
    with pytest.raises(TouchFault, match="watchdog"):
        robot.cycle()


def test_descent_lead_starts_the_compliant_descent_above_the_start(rig):
    arm, feeder, robot, gt = rig
    descents = {}
    for lead in (0.0, 0.004):
        gt.motion.descent_lead = lead
        res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
        assert res.status == CONTACT, res.reason
        assert res.travel == pytest.approx(0.01, abs=0.001)  # still from the target's start
        descents[lead] = res.phases["descend"]
    # the 4 mm lead is covered at the approach speed (20 mm/s): 0.2 s more of descent
    assert descents[0.004] - descents[0.0] == pytest.approx(0.2, abs=0.05)


def test_the_hold_integrator_takes_out_the_arms_static_error(rig):
    """An arm whose joints' friction leaves the tip 0.4 mm short of the setpoint (a controller
    without an integrator, as franka_ros2's example is) touches where it was sent, and the
    correction stays within its limit."""
    arm, feeder, robot, gt = rig
    short = np.array([-0.0004, 0.0002, 0.0])
    plain = arm.equilibrium
    arm.equilibrium = lambda: plain() + short
    gt.motion.settle_time = 0.2  # the presets' (the rig's 0.05 s is for speed)
    res = gt.touch(TouchTarget([0.5, 0.0, 0.01], DOWN, 0.02, 0.02, 4.0))
    assert res.status == CONTACT, res.reason
    lateral = np.linalg.norm(res.point[:2] - [0.5, 0.0])
    assert lateral < 0.1e-3, f"{lateral * 1e3:.3f} mm off"  # 0.45 mm without the integrator
    assert np.linalg.norm(robot._correction) <= HOLD_LIMIT + 1e-12
    robot.hold()  # a hold drops the correction: it commands where the arm is
    assert np.allclose(feeder.last_sent[0] + R_DOWN @ OFFSET, arm.p, atol=1e-6)
    assert not np.any(robot._correction)


def test_a_cycles_wrench_is_the_mean_of_the_samples_since_the_last_cycle():
    """1 kHz feedback into a 500 Hz loop: a 1 ms impact between two cycles is kept as its
    impulse (the last sample alone reads 0 N), and a wrench slower than the cycles reads
    its last sample."""
    robot = StreamedRobot(lambda p, R: None, 0.002, OFFSET, SafetyLimits(), sample_period=0.001)
    tip = np.array([0.5, 0.0, 0.1])
    robot.on_wrench(np.zeros(6))
    robot.on_pose(tip, R_DOWN, 0.0)
    robot.cycle()
    for f in (80.0, 0.0):
        robot.on_wrench(np.array([0.0, 0.0, f, 0.0, 0.0, 0.0]))
        robot.on_pose(tip, R_DOWN, 0.002 if f == 0.0 else 0.001)
    robot.cycle()
    assert robot.wrench()[2] == pytest.approx(40.0)
    robot.on_pose(tip, R_DOWN, 0.004)  # no wrench sample for this cycle
    robot.cycle()
    assert robot.wrench()[2] == 0.0


def _tare_fed(wrench_at, tare_time=0.2) -> tuple[GuardedTouch, np.ndarray, int]:
    """A tare at rest on a streamed robot whose cycle k gets the samples ``wrench_at(k)``
    (k, 6), fed in the control thread itself (no feeder thread, a frozen clock: no
    watchdog, nothing timed). Returns the guarded touch after ``do_tare(DOWN)``, every
    sample fed during the tare and its cycles."""
    robot = StreamedRobot(lambda p, R: None, PERIOD, OFFSET, SafetyLimits(), clock=lambda: 0.0)
    tip = np.array([0.5, 0.0, 0.1])
    robot.on_wrench(np.zeros(6))
    robot.on_pose(tip, R_DOWN, 0.0)
    robot.cycle()  # takes the samples before the tare
    fed, k = [], [0]

    def cycle(integrate=True, _cycle=robot.cycle):
        k[0] += 1
        for w in wrench_at(k[0]):
            robot.on_wrench(w)
            fed.append(w)
        robot.on_pose(tip, R_DOWN, k[0] * PERIOD)
        return _cycle(integrate)

    robot.cycle = cycle
    motion = MotionConfig(tare_time=tare_time)
    gt = GuardedTouch(robot, motion, ApproachStiffness(2000.0, 2000.0), 0.0)
    gt.do_tare(DOWN)
    return gt, np.array(fed).reshape(-1, 6), k[0]


def test_the_tare_measures_the_noise_of_the_samples_not_of_the_cycles():
    """A 2 N RMS wrench delivered in bursts (ten samples every tenth cycle, none between: a
    loaded machine's queue): the noise is the samples' spread, not the cycles' (each
    burst's mean, then its last sample repeated)."""
    rng = np.random.default_rng(3)

    def bursts(k):
        return rng.normal(0.0, 2.0, (10, 6)) if k % 10 == 1 else np.zeros((0, 6))

    gt, fed, cycles = _tare_fed(bursts)
    assert len(fed) == 50 and cycles == 50  # 0.2 s of 4 ms cycles
    assert gt.noise == pytest.approx(float(np.std(fed[:, :3] @ DOWN, ddof=1)), rel=1e-12)
    with pytest.raises(TouchFault, match="within the wrench's noise"):
        gt.check_noise(0.5)


def test_a_tare_short_of_wrench_samples_goes_on_until_it_has_them_or_faults():
    """A best-effort wrench topic losing samples: one every fifth cycle. The tare goes on
    until half a sample per cycle of its 0.2 s has come (25 samples: 125 cycles); a wrench
    that never updates faults it, naming the topic's rate."""
    rng = np.random.default_rng(4)

    def lossy(k):
        return rng.normal(0.0, 2.0, (1, 6)) if k % 5 == 0 else np.zeros((0, 6))

    gt, fed, cycles = _tare_fed(lossy)
    assert len(fed) == 25 and cycles == 125
    assert gt.noise == pytest.approx(float(np.std(fed[:, :3] @ DOWN, ddof=1)), rel=1e-12)
    with pytest.raises(TouchFault, match="too rarely to measure its noise at rest: 0 samples"):
        _tare_fed(lambda k: np.zeros((0, 6)))


def test_a_short_tare_waits_for_enough_samples_to_tell_the_noise():
    """A 10 ms tare at 250 Hz is 2 cycles: its two samples, here 0.01 N apart, read a 2 N RMS
    noise as 0.007 N, and a 0.5 N threshold passed the check. The first tare goes on until
    the noise has NOISE_DOF degrees of freedom (21 samples: a sample a cycle), and the
    threshold faults; the next tare is its own 2 cycles, pooled with the first."""
    rng = np.random.default_rng(5)
    fed = []

    def noisy(k):
        w = np.zeros((1, 6))
        w[0, 2] = (0.0, 0.01)[k - 1] if k <= 2 else rng.normal(0.0, 2.0)
        fed.append(w[0, 2])
        return w

    gt, _, cycles = _tare_fed(noisy, tare_time=0.01)
    assert cycles == NOISE_DOF + 1 and gt.rest_noise.dof == NOISE_DOF
    assert gt.noise == pytest.approx(float(np.std(fed, ddof=1)), rel=1e-12)
    assert 1.0 < gt.noise < 4.0
    with pytest.raises(TouchFault, match="within the wrench's noise"):
        gt.check_noise(0.5)
    first = len(fed)
    gt.do_tare(DOWN)
    assert len(fed) - first == 2 and gt.rest_noise.dof == NOISE_DOF + 1
    with pytest.raises(TouchFault, match="within the wrench's noise"):
        gt.check_noise(0.5)


def test_the_first_tare_waits_for_a_sparse_wrench_topic_as_long_as_the_later_ones_would():
    """A wrench at a sixth of the cycles' rate, 10 ms tares at 250 Hz: the first tare's 21
    samples take 126 cycles (within its 4 x 2 x 21), a later one needs only 2."""
    rng = np.random.default_rng(7)

    def sparse(k):
        return rng.normal(0.0, 2.0, (1, 6)) if k % 6 == 0 else np.zeros((0, 6))

    gt, fed, cycles = _tare_fed(sparse, tare_time=0.01)
    assert len(fed) == NOISE_DOF + 1 and cycles == 6 * (NOISE_DOF + 1)
    assert 1.0 < gt.noise < 4.0


def test_the_pooled_noise_follows_the_latest_tares():
    """A quiet wrench after a noisy one: the oldest tares drop out once the newer ones hold
    NOISE_POOL_DOF degrees of freedom, so the pool reads the quiet noise."""
    noise = RestNoise()
    rng = np.random.default_rng(6)
    noise.add(rng.normal(0.0, 2.0, 21))
    assert 1.0 < noise.std < 4.0
    quiet = NOISE_POOL_DOF // 2
    for _ in range(quiet - 1):
        noise.add(rng.normal(0.0, 0.05, 3))
    assert noise.dof == NOISE_DOF + 2 * (quiet - 1) and noise.std > 0.2  # the noisy one in
    noise.add(rng.normal(0.0, 0.05, 3))
    assert noise.dof == NOISE_POOL_DOF and noise.std < 0.1
    noise.add(np.array([1.0]))  # one sample: no spread to pool
    assert noise.dof == NOISE_POOL_DOF


def test_stay_here_with_the_hold_correction_is_not_a_jump_at_1_kHz():
    """At 1 kHz one step is 0.3 mm (0.3 m/s): commanding the measured tip after a press
    sends it plus the hold correction (up to 0.5 mm from the arm), which is no jump; a real
    jump is still refused."""
    sent = []
    robot = StreamedRobot(lambda p, R: sent.append(p), 0.001, OFFSET, SafetyLimits())
    robot.on_wrench(np.zeros(6))
    stamp = [0.0]

    def feed(tip):
        stamp[0] += 0.001
        robot.on_wrench(np.zeros(6))  # every cycle: the wall-clock watchdog never decides
        robot.on_pose(tip - R_DOWN @ OFFSET, R_DOWN, stamp[0])
        return robot.cycle()

    held = np.array([0.5, 0.0, 0.1])
    feed(held)
    robot.command(held, R_DOWN)
    for _ in range(300):
        feed(held - [0.00025, 0.0, 0.0])  # the arm stays 0.25 mm short of the setpoint
    assert np.linalg.norm(robot._correction) == pytest.approx(HOLD_LIMIT)
    pressed = held - [0.0, 0.0, 0.003]  # pressed 3 mm below (the sweep's press)
    feed(pressed)
    robot.command(pressed, R_DOWN)  # "stay here"
    assert np.allclose(sent[-1] + R_DOWN @ OFFSET, pressed + robot._correction)
    with pytest.raises(TouchFault, match="step in one cycle"):
        robot.command(pressed + [0.0, 0.0, 0.001], R_DOWN)


@pytest.mark.parametrize("last_force, reflex", [(41.0, True), (36.5, True), (35.0, False)])
def test_a_feedback_stop_after_the_reflex_threshold_is_the_reflex(last_force, reflex):
    """franka_hardware stops streaming on a reflex (its controllers are deactivated): a
    silence right after a wrench within 90 % of the preset's reflex_threshold is a
    ReflexStop with that force; below it, the watchdog as before."""
    from touch_localizer.executor.result import ReflexStop

    limits = SafetyLimits(watchdog=0.02, reflex_threshold=40.0)
    robot = StreamedRobot(lambda p, R: None, 0.001, OFFSET, limits)
    tip = np.array([0.5, 0.0, 0.1])
    robot.on_wrench(np.array([0.0, 0.0, -last_force, 0.0, 0.0, 0.0]))
    robot.on_wrench(np.array([0.0, 0.0, -20.0, 0.0, 0.0, 0.0]))  # then one lower sample
    robot.on_pose(tip, R_DOWN, 0.0)
    robot.cycle()
    # no feedback after that sample: the robot stopped streaming (the cycle waits 20 ms)
    with pytest.raises(TouchFault) as err:
        robot.cycle()
    assert isinstance(err.value, ReflexStop) == reflex, str(err.value)
    if reflex:
        assert str(err.value).startswith("reflex:") and err.value.force == last_force
        assert "error_recovery" in str(err.value)
    else:
        assert "watchdog" in str(err.value)
