"""The Localize action server's plumbing, with a stand-in method and a fake robot.

The method and map here are deliberately trivial (touch 1 mm further along x each time; the
hole starts 2.5 mm from the guess), so these tests check the node: goal validation, contact
matching by id, timeouts, cancel, one goal at a time, feedback and published topics. The
real methods and maps run in test_e2e_*.py.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
import rclpy
from action_msgs.msg import GoalStatus
from helpers import wait_until
from nav_msgs.msg import OccupancyGrid
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile

import touch_msgs.action
from touch_localizer.core.goal import GoalSize
from touch_localizer.core.region_map import RegionMap, save_map
from touch_localizer.methods.base import Method, TouchRequest
from touch_localizer.ros.client import LocalizeClient, make_goal
from touch_localizer.ros.fake_robot import create_fake_robot_node
from touch_localizer.ros.localizer_node import create_localizer_node
from touch_localizer.ros.localizer_params import PARAMETERS as LOCALIZER_PARAMETERS
from touch_msgs.msg import SearchState

STEP = 0.001
HOLE_X = 0.0025  # m from the guess along robot x
PANEL, HOLE = 0.0, -0.004
GUESS = (0.4, 0.05, 0.2)
BASE = 0.1
# s: the node publishes or counts within milliseconds in-process; the bound is for a loaded
# machine's thread scheduling
NODE = 10.0


def stub_map() -> RegionMap:
    """20 x 20 mm panel with a 4 x 4 mm hole in the middle (1 mm cells)."""
    labels = np.zeros((20, 20), dtype=int)
    labels[8:12, 8:12] = 1
    return RegionMap(
        name="stub",
        labels=labels,
        resolution=0.001,
        origin=np.array([-0.0095, -0.0095]),
        region_names=("panel", "hole"),
        region_heights=np.array([PANEL, HOLE]),
        goal_label=1,
        outside_label=0,
        tip_radius=0.0005,
        height_tolerance=0.0003,
    )


class StepMethod(Method):
    """Touch k * STEP along map x at touch k; found once a touch reads as the goal."""

    name = "stub"

    def _propose(self) -> TouchRequest:
        return TouchRequest.touch((self.touches * STEP, 0.0))

    def _observe(self, request, outcome, label):
        if label == self.map.goal_label:
            self._finish("found", found_at=request.point)
        return label

    def _estimate(self):
        return np.array([self.touches * STEP, 0.0])

    def candidate_area(self):
        return 1e-4 / (self.touches + 1)

    def candidate_mask(self):
        m = np.zeros(self.map.shape, dtype=bool)
        m[self.touches :, :] = True
        return m


# "slow" is a method that takes until SLOW_RELEASE is set to prepare
SLOW_STARTED, SLOW_RELEASE = threading.Event(), threading.Event()
SLOW_HOLD = 60.0  # s: how long "slow" prepares unless released


def stub_make_method(name, region_map, **params):
    if name == "slow":
        SLOW_STARTED.set()
        SLOW_RELEASE.wait(timeout=SLOW_HOLD)
    elif name != "stub":
        raise ValueError(f"unknown method {name!r}; valid: stub, slow")
    return StepMethod(region_map, **params)


def stub_size_of(name, params, region_map):
    """The stand-in methods' size: first-touch cells only (core.goal.SizeOf)."""
    return GoalSize(int(np.prod(region_map.shape)))


def surface(start, approach):
    h = HOLE if start[0] - GUESS[0] > HOLE_X else PANEL
    return np.array([start[0], start[1], BASE + h])


class Harness:
    def __init__(self, maps_dir, domain, make_method=stub_make_method):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = create_localizer_node(
            context=self.context,
            maps_dir=lambda: maps_dir,
            make_method=make_method,
            size_of=stub_size_of,
        )
        self.robot = create_fake_robot_node(surface, context=self.context)
        self.listener = rclpy.create_node("listener", context=self.context)
        self.states, self.grids = [], []
        self.listener.create_subscription(
            SearchState, "/touch/search_state", self.states.append, 10
        )
        self.listener.create_subscription(
            OccupancyGrid,
            "/touch/belief",
            self.grids.append,
            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        )
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        for n in (self.node, self.robot, self.listener):
            self.executor.add_node(n)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        self.client = LocalizeClient(context=self.context)
        assert self.client.wait_for_server(timeout=10.0)

    def reset_robot(self):
        r = self.robot
        r.mute = r.duplicate = r.stale_first = r.unknown_first = False

    def close(self):
        self.client.destroy()
        self.executor.shutdown(timeout_sec=2.0)
        for n in (self.node, self.robot, self.listener):
            n.destroy_node()
        rclpy.shutdown(context=self.context)
        self.thread.join(timeout=5.0)


@pytest.fixture(scope="module")
def h(tmp_path_factory, module_ros_domain_id):
    maps = tmp_path_factory.mktemp("maps")
    save_map(stub_map(), maps / "stub.yaml")
    harness = Harness(maps, module_ros_domain_id)
    yield harness
    harness.close()


@pytest.fixture(autouse=True)
def _reset(h):
    h.reset_robot()
    yield
    h.reset_robot()


def goal(**kw):
    args = {
        "map_name": "stub",
        "method": "stub",
        "guess": GUESS,
        "base_height": BASE,
        "max_touches": 20,
        "touch_timeout": 5.0,
    }
    args.update(kw)
    return make_goal(args.pop("map_name"), args.pop("method"), args.pop("guess"), **args)


def result_of(future, timeout: float, what: str):
    """An rclpy future's result, waited for on its done callback (the executor's thread)."""
    done = threading.Event()
    future.add_done_callback(lambda _future: done.set())
    assert done.wait(timeout), f"no {what} within {timeout} s"
    return future.result()


def run_goal(h, g, timeout=20.0):
    assert h.client.send_goal(g), "goal not accepted"
    result = h.client.wait(timeout=timeout)
    assert result is not None, "no result within the deadline"
    return result


def test_success_feedback_and_topics(h):
    n_states = len(h.states)
    n_lat = len(h.node.link.latencies)
    result = run_goal(h, goal())
    assert result.success and result.error_code == 0, result.message
    # touches at 0, 1, 2 mm read the panel; 3 mm is the first beyond the hole edge at 2.5 mm
    assert result.touches == 4
    assert result.hole_position.point.x == pytest.approx(GUESS[0] + 3 * STEP, abs=1e-9)
    assert result.hole_position.header.frame_id == "fr3_link0"
    # the result can overtake the last touch's feedback (another channel): wait for it by index
    assert h.client.wait_for_touch(result.touches)
    fb = h.client.feedback
    assert [s.touches for s in fb] == [1, 2, 3, 4]
    # one contact -> next target latency per touch but the last (none across goals)
    assert len(h.node.link.latencies) - n_lat == 3
    assert [s.last_region for s in fb] == ["panel", "panel", "panel", "hole"]
    wait_until(lambda: len(h.states) >= n_states + 4, NODE, "a search state per touch")
    wait_until(lambda: len(h.grids) > 0, NODE, "the belief grid")
    g = h.grids[-1]
    assert (g.info.width, g.info.height) == (20, 20) and max(g.data) == 100
    # every target of this goal starts above the highest face and points down the map normal
    clearance = LOCALIZER_PARAMETERS["approach_clearance"][0]
    for t in h.robot.targets[-4:]:
        assert t.start.z == pytest.approx(BASE + PANEL + clearance)
        assert (t.approach.x, t.approach.y, t.approach.z) == (0.0, 0.0, -1.0)


@pytest.mark.parametrize(
    "bad, reason",
    [
        ({"map_name": "nope"}, "unknown map"),
        ({"map_name": "../stub"}, "bare map name"),
        ({"map_name": "sub/stub"}, "bare map name"),
        ({"map_name": ".."}, "bare map name"),
        ({"guess": (math.nan, 0.0, 0.2)}, "initial_guess is not finite"),
        ({"max_touches": 0}, "max_touches must be > 0"),
        # the default max_touches_limit: core.goal.MAX_TOUCHES_LIMIT, a benchmark's cap too
        ({"max_touches": 3001}, "max_touches 3001 exceeds max_touches_limit 3000"),
        ({"method": "no_such_method"}, "unknown method"),
        ({"touch_timeout": 0.0}, "touch_timeout"),
        ({"method_params": "[1, 2"}, "method_params"),
        # size parameters have limits, checked before a method is built
        ({"yaw_range": (-1.0, 1.0), "yaw_bins": 2000}, "yaw_bins 2000 is out of range"),
        ({"yaw_bins": 4294967295}, "the limit is 1 .. 720"),
        ({"method_params": {"n_d": 10**6}}, "n_d 1000000 is out of range: the limit is 1 .. 100"),
        ({"method_params": {"scale_bins": 0}}, "the limit is 1 .. 50"),
        ({"method_params": {"spacing": 1e-9}}, "the limit is >= 1e-05 m"),
        # a quaternion more than 1e-3 from unit is refused, naming its norm
        ({"orientation": (0.0, 0.0, 0.0, 2.0)}, "norm 2"),
        ({"orientation": (0.0, 0.0, 0.0, 1.01)}, "norm 1.01"),
        # an empty frame_id is not read as the robot frame
        ({"frame_id": ""}, "initial_guess is in frame ''"),
        ({"frame_id": "world"}, "initial_guess is in frame 'world'"),
    ],
)
def test_invalid_goal_is_refused_with_reason_and_sends_nothing(h, bad, reason):
    before = len(h.robot.targets)
    result = run_goal(h, goal(**bad))
    assert not result.success
    assert result.error_code == result.ERROR_INVALID_GOAL
    assert reason in result.message
    assert result.touches == 0
    assert len(h.robot.targets) == before, "an invalid goal must not move the robot"


def test_timeout_names_the_target_and_node_keeps_serving(h):
    h.robot.mute = True
    result = run_goal(h, goal(touch_timeout=0.5))
    assert result.error_code == result.ERROR_TIMEOUT
    last = h.robot.targets[-1].target_id
    assert f"target {last}" in result.message
    h.robot.mute = False
    again = run_goal(h, goal())
    assert again.success and again.touches == 4, again.message


def test_cancel_while_waiting_for_a_contact(h):
    h.robot.mute = True
    n = len(h.robot.targets)
    assert h.client.send_goal(goal(touch_timeout=30.0))
    wait_until(lambda: len(h.robot.targets) > n, NODE, "a target")
    t0 = time.monotonic()
    assert h.client.cancel(timeout=7.0)
    result = h.client.wait(timeout=7.0)
    assert result is not None and result.error_code == result.ERROR_CANCELED
    assert h.client.status == GoalStatus.STATUS_CANCELED
    # half the touch timeout: a node that waited for it would take 30 s, and a loaded
    # machine's seconds stay well below
    assert time.monotonic() - t0 < 30.0 / 2, "cancel must not wait for the touch timeout"


def test_second_goal_is_rejected_while_one_runs(h):
    h.robot.mute = True
    n = len(h.robot.targets)
    assert h.client.send_goal(goal(touch_timeout=30.0))
    wait_until(lambda: len(h.robot.targets) > n, NODE, "a target")
    other = LocalizeClient(node_name="second_client", context=h.context)
    try:
        assert other.wait_for_server(timeout=5.0)  # its handshake cancels nothing
        assert not other.send_goal(goal()), "a second goal must be rejected while one runs"
        assert other.refusal.startswith("rejected: the localizer runs one goal"), other.refusal
        assert not h.client.is_done(), "the running goal must survive another client's handshake"
        assert h.client.cancel()
        assert (
            h.client.wait(timeout=10.0).error_code
            == touch_msgs.action.Localize.Result.ERROR_CANCELED
        )
        h.robot.mute = False
        assert other.send_goal(goal()), "the next goal after the first ended must be accepted"
        assert other.wait(timeout=20.0).success
    finally:
        other.destroy()


def test_a_running_goals_frame_cannot_change_under_it(h):
    from rclpy.parameter import Parameter

    h.robot.mute = True
    n = len(h.robot.targets)
    assert h.client.send_goal(goal(touch_timeout=30.0))
    try:
        wait_until(lambda: len(h.robot.targets) > n, NODE, "a target")
        r = h.node.set_parameters([Parameter("frame_id", value="panda_link0")])[0]
        assert not r.successful and "while a goal runs" in r.reason, r.reason
        assert h.node.get_parameter("frame_id").value == "fr3_link0"
        # a setting of the next target may change (its range is checked)
        assert h.node.set_parameters([Parameter("force_threshold", value=5.0)])[0].successful
    finally:
        assert h.client.cancel()
        assert h.client.wait(timeout=10.0) is not None
        h.node.set_parameters([Parameter("force_threshold", value=4.0)])
    r = h.node.set_parameters([Parameter("frame_id", value="fr3_link0")])[0]
    assert r.successful, "between goals the frame may change"


@pytest.mark.parametrize(
    "flag, kind",
    [("duplicate", "duplicate"), ("stale_first", "duplicate"), ("unknown_first", "unknown")],
)
def test_duplicate_stale_and_unknown_contacts_are_ignored(h, flag, kind):
    before = dict(h.node.link.ignored)
    setattr(h.robot, flag, True)
    result = run_goal(h, goal())
    assert result.success, result.message
    # an extra contact taken as the answer to the next target would change the touch sequence
    assert result.touches == 4
    assert h.client.wait_for_touch(result.touches), "the last touch's feedback never came"
    assert [s.touches for s in h.client.feedback] == [1, 2, 3, 4]
    assert [s.last_region for s in h.client.feedback] == ["panel", "panel", "panel", "hole"]
    wait_until(lambda: h.node.link.ignored[kind] > before[kind], NODE, f"an ignored {kind}")


def test_late_answer_to_a_timed_out_target_is_stale(h):
    h.robot.mute = True
    result = run_goal(h, goal(touch_timeout=0.3))
    assert result.error_code == result.ERROR_TIMEOUT
    late = h.robot._contact_for(h.robot.targets[-1])
    before = h.node.link.ignored["stale"]
    h.robot.pub.publish(late)
    wait_until(lambda: h.node.link.ignored["stale"] == before + 1, NODE, "the stale contact")
    h.robot.mute = False
    assert run_goal(h, goal()).success


def test_max_touches_ends_the_goal(h):
    result = run_goal(h, goal(max_touches=2))
    assert result.error_code == result.ERROR_MAX_TOUCHES
    assert result.touches == 2 and not result.success


def test_pending_target_is_resent_to_a_robot_that_appears_mid_search(h):
    """A robot restarted while a target is pending gets that target (same id) and the search
    goes on; the old (silent) robot's subscription is still matched."""
    h.robot.mute = True
    n = len(h.robot.targets)
    resent = h.node.link.resent
    assert h.client.send_goal(goal(touch_timeout=20.0))
    wait_until(lambda: len(h.robot.targets) > n, NODE, "a target")
    pending = h.robot.targets[-1].target_id
    late = create_fake_robot_node(surface, context=h.context, node_name="late_robot")
    h.executor.add_node(late)
    try:
        result = h.client.wait(timeout=20.0)
        assert result is not None and result.success, result and result.message
        assert result.touches == 4
        assert h.node.link.resent > resent
        assert late.targets[0].target_id == pending, "the late robot got the pending target"
    finally:
        h.executor.remove_node(late)
        late.destroy_node()


def test_a_quaternion_within_1e_3_of_unit_is_accepted(h):
    result = run_goal(h, goal(orientation=(0.0, 0.0, 0.0, 1.0009)))
    assert result.success and result.touches == 4, result.message


def test_the_node_answers_while_a_method_prepares(h):
    """A second goal is rejected and a cancel ends the goal at once while the method is
    still being built (it would otherwise hold the node until it is ready)."""
    SLOW_STARTED.clear()
    SLOW_RELEASE.clear()
    n = len(h.robot.targets)
    try:
        assert h.client.send_goal(goal(method="slow"))
        assert SLOW_STARTED.wait(timeout=10.0), "the method was never prepared"
        other = LocalizeClient(node_name="impatient_client", context=h.context)
        try:
            assert other.wait_for_server(timeout=5.0)
            assert not other.send_goal(goal()), "a second goal must be rejected while preparing"
        finally:
            other.destroy()
        # "at once": well before the method is ready (a cancel that waited for it would take
        # SLOW_HOLD); not a bound in real time, which a loaded machine stretches (4.3 s seen)
        t0 = time.monotonic()
        assert h.client.cancel(timeout=15.0)
        result = h.client.wait(timeout=20.0)
        assert result is not None and result.error_code == result.ERROR_CANCELED
        assert "while the method was being prepared" in result.message
        assert time.monotonic() - t0 < SLOW_HOLD / 2
        assert not SLOW_RELEASE.is_set(), "the cancel must not wait for the method"
        assert len(h.robot.targets) == n, "a canceled goal must not move the robot"
    finally:
        SLOW_RELEASE.set()
    assert run_goal(h, goal()).success, "the node serves the next goal"


def test_a_canceled_goal_delivers_its_result_to_a_plain_action_client(h):
    """The ros2 CLI's way: send, cancel, then ask for the result."""
    h.robot.mute = True
    n = len(h.robot.targets)
    node = rclpy.create_node("plain_action_client", context=h.context)
    client = ActionClient(node, touch_msgs.action.Localize, "/localize")
    h.executor.add_node(node)
    try:
        assert client.wait_for_server(timeout_sec=5.0)
        handle = result_of(client.send_goal_async(goal(touch_timeout=30.0)), NODE, "goal response")
        assert handle.accepted
        wait_until(lambda: len(h.robot.targets) > n, NODE, "a target")
        assert result_of(handle.cancel_goal_async(), NODE, "cancel response").goals_canceling
        result = result_of(handle.get_result_async(), 10.0, "result at the client")
        assert result.status == GoalStatus.STATUS_CANCELED
        assert result.result.error_code == touch_msgs.action.Localize.Result.ERROR_CANCELED
    finally:
        h.executor.remove_node(node)
        client.destroy()
        node.destroy_node()


def test_a_shutdown_aborts_with_its_own_code_not_canceled(tmp_path, ros_domain_id):
    save_map(stub_map(), tmp_path / "stub.yaml")
    other = Harness(tmp_path, ros_domain_id)
    try:
        other.robot.mute = True
        assert other.client.send_goal(goal(touch_timeout=30.0))
        wait_until(lambda: len(other.robot.targets) > 0, NODE, "a target")
        other.node.begin_shutdown()
        result = other.client.wait(timeout=10.0)
        assert result is not None
        assert result.error_code == result.ERROR_SHUTDOWN, result.message
        assert "shutting down" in result.message
    finally:
        other.close()


def test_the_client_sends_no_request_while_its_thread_processes_responses(h, monkeypatch):
    """rclpy's ActionClient registers a request's future only after sending it: a response
    processed in between is dropped and the goal, accepted by the server, looks rejected.
    The client's spin thread must not be inside spin_once while a request is sent."""
    client = h.client
    spinning = threading.Event()
    overlaps = []
    spin_once = client._executor.spin_once

    def spin_flagged(*a, **k):
        spinning.set()
        try:
            return spin_once(*a, **k)
        finally:
            spinning.clear()

    monkeypatch.setattr(client._executor, "spin_once", spin_flagged)
    send = client._action.send_goal_async

    def send_checked(*a, **k):
        overlaps.append(spinning.is_set())
        return send(*a, **k)

    monkeypatch.setattr(client._action, "send_goal_async", send_checked)
    # the spin thread is inside spin_once nearly all the time (its 50 ms wait)
    assert spinning.wait(timeout=5.0), "the client's thread never entered spin_once"
    h.robot.mute = True
    for _ in range(3):
        assert client.send_goal(goal(touch_timeout=30.0))
        assert client.cancel()
        client.wait(timeout=10.0)
    assert overlaps == [False, False, False]
