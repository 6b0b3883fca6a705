"""The Localize action server's plumbing, with a stand-in method and a fake robot.

The method and map here are deliberately trivial (touch 1 mm further along x each time; the
hole starts 2.5 mm from the guess), so these tests check the node: goal validation, contact
matching by id, timeouts, cancel, one goal at a time, feedback and published topics. The
real methods and maps run in test_e2e_*.py.
"""

from __future__ import annotations

import math
import os
import threading
import time

import numpy as np
import pytest
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402

import touch_msgs.action  # noqa: E402
from touch_localizer.core.region_map import RegionMap, save_map  # noqa: E402
from touch_localizer.methods.base import Method, TouchRequest  # noqa: E402
from touch_localizer.ros.client import LocalizeClient, make_goal  # noqa: E402
from touch_localizer.ros.fake_robot import create_fake_robot_node  # noqa: E402
from touch_localizer.ros.localizer_node import create_localizer_node  # noqa: E402

DOMAIN = 1 + (os.getpid() * 7 + 11) % 101
STEP = 0.001
HOLE_X = 0.0025  # m from the guess along robot x
PANEL, HOLE = 0.0, -0.004
GUESS = (0.4, 0.05, 0.2)
BASE = 0.1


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


def stub_make_method(name, region_map, **params):
    if name != "stub":
        raise ValueError(f"unknown method {name!r}; valid: stub")
    return StepMethod(region_map, **params)


def surface(start, approach):
    h = HOLE if start[0] - GUESS[0] > HOLE_X else PANEL
    return np.array([start[0], start[1], BASE + h])


class Harness:
    def __init__(self, maps_dir, make_method=stub_make_method, domain=DOMAIN):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = create_localizer_node(
            context=self.context, maps_dir=lambda: maps_dir, make_method=make_method
        )
        self.robot = create_fake_robot_node(surface, context=self.context)
        from nav_msgs.msg import OccupancyGrid
        from rclpy.qos import DurabilityPolicy, QoSProfile

        from touch_msgs.msg import SearchState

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
def h(tmp_path_factory):
    maps = tmp_path_factory.mktemp("maps")
    save_map(stub_map(), maps / "stub.yaml")
    harness = Harness(maps)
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


def wait_until(pred, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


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
    fb = h.client.feedback
    assert [s.touches for s in fb] == [1, 2, 3, 4]
    # one contact -> next target latency per touch but the last (none across goals)
    assert len(h.node.link.latencies) - n_lat == 3
    assert [s.last_region for s in fb] == ["panel", "panel", "panel", "hole"]
    assert wait_until(lambda: len(h.states) >= n_states + 4)
    assert wait_until(lambda: len(h.grids) > 0)
    g = h.grids[-1]
    assert (g.info.width, g.info.height) == (20, 20) and max(g.data) == 100
    # every target of this goal starts above the highest face and points down the map normal
    for t in h.robot.targets[-4:]:
        assert t.start.z == pytest.approx(BASE + PANEL + 0.005)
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
        ({"method": "no_such_method"}, "unknown method"),
        ({"touch_timeout": 0.0}, "touch_timeout"),
        ({"method_params": "[1, 2"}, "method_params"),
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
    from action_msgs.msg import GoalStatus

    h.robot.mute = True
    n = len(h.robot.targets)
    assert h.client.send_goal(goal(touch_timeout=30.0))
    assert wait_until(lambda: len(h.robot.targets) > n), "no target issued"
    t0 = time.monotonic()
    assert h.client.cancel(timeout=5.0)
    result = h.client.wait(timeout=10.0)
    assert result is not None and result.error_code == result.ERROR_CANCELED
    assert h.client.status == GoalStatus.STATUS_CANCELED
    assert time.monotonic() - t0 < 5.0, "cancel must not wait for the touch timeout"


def test_second_goal_is_rejected_while_one_runs(h):
    h.robot.mute = True
    n = len(h.robot.targets)
    assert h.client.send_goal(goal(touch_timeout=30.0))
    assert wait_until(lambda: len(h.robot.targets) > n)
    other = LocalizeClient(node_name="second_client", context=h.context)
    try:
        assert other.wait_for_server(timeout=5.0)
        assert not other.send_goal(goal()), "a second goal must be rejected while one runs"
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
    assert [s.last_region for s in h.client.feedback] == ["panel", "panel", "panel", "hole"]
    assert wait_until(lambda: h.node.link.ignored[kind] > before[kind])


def test_late_answer_to_a_timed_out_target_is_stale(h):
    h.robot.mute = True
    result = run_goal(h, goal(touch_timeout=0.3))
    assert result.error_code == result.ERROR_TIMEOUT
    late = h.robot._contact_for(h.robot.targets[-1])
    before = h.node.link.ignored["stale"]
    h.robot.pub.publish(late)
    assert wait_until(lambda: h.node.link.ignored["stale"] == before + 1)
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
    assert wait_until(lambda: len(h.robot.targets) > n)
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
