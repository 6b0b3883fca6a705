"""`localizer_node`: the touch_msgs/action/Localize server (docs/ARCHITECTURE.md, "Localizer node").

Translates messages and runs threads, nothing more: ``core.goal`` checks a goal, a
``methods.session.LocalizationRun`` steps the method and converts frames, ``TargetLink``
matches Contacts to ProbeTargets by id, ``SearchVisuals`` draws the belief. Per touch the run's
request becomes a ProbeTarget (robot frame) and the Contact with its id the next outcome
(paper, Alg. 1/2), then feedback and /touch/search_state follow. One goal at a time: a goal
arriving while another runs or prepares is REJECTED (a touching robot must never be
re-planned under it by a second caller). An invalid goal is accepted only to be aborted at
once with ERROR_INVALID_GOAL and the reason (a rejection cannot carry one). The method is
built on a worker thread, so cancel and shutdown are answered while it prepares.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from pathlib import Path

from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from touch_localizer.core.approach import Approach
from touch_localizer.core.goal import InvalidGoal, Limits, MapLibrary, SizeOf, check_goal
from touch_localizer.core.heap_reuse import keep_freed_memory
from touch_localizer.core.share_dirs import maps_dir as default_maps_dir
from touch_localizer.methods import Status, goal_size, session
from touch_localizer.methods import make_method as default_make_method
from touch_localizer.methods.session import LocalizationRun
from touch_localizer.ros import convert
from touch_localizer.ros.convert import fill_point, point_array
from touch_localizer.ros.entrypoint import run_node
from touch_localizer.ros.localizer_params import PARAMETERS, descriptor, refusal
from touch_localizer.ros.map_estimate_tf import MapEstimatePublisher
from touch_localizer.ros.participant_lease import use_short_lease
from touch_localizer.ros.search_visuals import SearchVisuals
from touch_localizer.ros.target_link import TargetLink
from touch_msgs.action import Localize
from touch_msgs.msg import SearchState

Result = Localize.Result
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# The search's states keep a history for late subscribers: a recorder (or viewer) whose
# subscription the localizer's writer matches only after a goal started (discovery lags under
# load, and after a localizer restart) still receives every state of the goal.
STATE_HISTORY = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
_ENDING_CODES = {
    Status.FOUND: Result.ERROR_NONE,
    Status.INCONSISTENT: Result.ERROR_INCONSISTENT,
    Status.MAX_TOUCHES: Result.ERROR_MAX_TOUCHES,
}


class _Stop(Exception):
    """Ends a running goal with an error code and message."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code, self.message = code, message


class LocalizerNode(Node):
    """The Localize action server. ``maps_dir``, ``make_method`` and ``size_of`` (what a goal's
    method will hold, for the goal check: ``core.goal.SizeOf``) may be replaced (tests)."""

    def __init__(
        self,
        *,
        context=None,
        node_name: str = "localizer_node",
        maps_dir: Callable[[], Path] = default_maps_dir,
        make_method: Callable = default_make_method,
        size_of: SizeOf = goal_size,
        parameter_overrides: dict | None = None,
    ):
        overrides = [Parameter(k, value=v) for k, v in (parameter_overrides or {}).items()]
        super().__init__(node_name, context=context, parameter_overrides=overrides)
        for name, (default, _, _) in PARAMETERS.items():
            why = refusal(name, self.declare_parameter(name, default, descriptor(name)).value)
            if why:
                raise ValueError(why)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._maps = MapLibrary(maps_dir())
        self._make_method = make_method
        self._size_of = size_of
        self._group = ReentrantCallbackGroup()
        self._lock = threading.Lock()  # goal bookkeeping
        self._method_lock = threading.Lock()  # the run's method: search thread vs visuals
        self._active_goal: str | None = None
        self._preparer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="localizer-prepare")
        self.shutting_down = self.had_goal = False

        self.link = TargetLink(self, RELIABLE, self._group)
        self._state_pub = self.create_publisher(SearchState, "/touch/search_state", STATE_HISTORY)
        self.visuals = SearchVisuals(self, LATCHED, self._method_lock)
        self._map_tf = MapEstimatePublisher(self)  # fr3_link0 -> touch_map_estimate on /tf
        self._server = ActionServer(
            self,
            Localize,
            "/localize",
            self._execute,
            goal_callback=self._on_goal,
            cancel_callback=self._on_cancel,
            handle_accepted_callback=lambda gh: gh.execute(),
            callback_group=self._group,
        )
        self.get_logger().info(
            f"serving /localize (maps in {self._maps.directory}, one goal at a time: "
            "reject while busy)"
        )

    def p(self, name):
        return self.get_parameter(name).value

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Runtime changes: refused with the reason when ``refusal`` says so (ranges and
        types are the descriptors')."""
        running = self._active_goal is not None
        for param in params:
            why = refusal(param.name, param.value, goal_running=running)
            if why:
                self.get_logger().warn(f"refused a parameter change: {why}")
                return SetParametersResult(successful=False, reason=why)
        return SetParametersResult(successful=True)

    def begin_shutdown(self):
        """Abort a running goal at once (the executor is about to stop)."""
        self.shutting_down = True
        self.link.wake.set()

    def destroy_node(self):
        self.begin_shutdown()
        self._preparer.shutdown(wait=False, cancel_futures=True)
        self.visuals.stop()
        return super().destroy_node()

    # ---------------- action callbacks ----------------
    def _on_goal(self, goal_request):
        with self._lock:
            if self._active_goal is not None:
                self.get_logger().warn(
                    f"rejected a Localize goal: busy with goal {self._active_goal} "
                    "(one goal at a time; cancel the running goal first)"
                )
                return GoalResponse.REJECT
            self._active_goal = "accepted"
        return GoalResponse.ACCEPT

    def _on_cancel(self, goal_handle):
        self.link.wake.set()  # wake a wait for a contact at once
        return CancelResponse.ACCEPT

    def _execute(self, goal_handle):
        t0 = time.monotonic()
        goal_id = bytes(goal_handle.goal_id.uuid).hex()
        with self._lock:
            self._active_goal = goal_id
            self.had_goal = True
        g = goal_handle.request
        self.get_logger().info(
            f"goal {goal_id} accepted: map {g.map_name!r}, method "
            f"{g.method!r}, max {g.max_touches} touches"
        )
        run = None
        try:
            try:
                run = self._prepare(goal_handle)
            except InvalidGoal as e:
                self.get_logger().warn(f"goal {goal_id} invalid: {e}")
                raise _Stop(Result.ERROR_INVALID_GOAL, f"invalid goal: {e}") from None
            return self._run(goal_handle, run, t0)
        except _Stop as stop:
            return self._end(goal_handle, run, t0, stop.code, stop.message)
        except Exception as e:  # noqa: BLE001 - a bug: report it, never leave the goal hanging
            self.get_logger().error(f"goal {goal_id}: internal error {e!r}")
            message = f"internal error: {type(e).__name__}: {e}"
            return self._end(goal_handle, run, t0, Result.ERROR_INTERNAL, message)
        finally:
            self.link.clear()
            with self._lock:
                self._active_goal = None

    def _check_stop(self, goal_handle, when: str):
        if self.shutting_down:
            raise _Stop(Result.ERROR_SHUTDOWN, "the localizer is shutting down")
        if goal_handle.is_cancel_requested:
            raise _Stop(Result.ERROR_CANCELED, f"canceled {when}")

    def _prepare(self, goal_handle) -> LocalizationRun:
        """Check the goal, then build its method on the worker thread, answering cancel and
        shutdown meanwhile (a method may take seconds to prepare, within core.goal's limits)."""
        limits = Limits(frame_id=self.p("frame_id"), max_touches=self.p("max_touches_limit"))
        goal = convert.goal_of(goal_handle.request)
        checked = check_goal(goal, limits, self._maps, self._size_of)
        approach = Approach(
            self.p("approach_clearance"),
            self.p("travel_margin"),
            self.p("unknown_base_travel"),
            self.p("lateral_margin"),
            self.p("map_aware_approach"),
        )
        future = self._preparer.submit(
            LocalizationRun.for_goal, checked, self._make_method, approach
        )
        while True:
            try:
                return future.result(timeout=0.05)
            except FutureTimeout:
                self._check_stop(goal_handle, "while the method was being prepared")

    # ---------------- the touch loop ----------------
    def _wait_for_robot(self, goal_handle, timeout: float):
        """Until a robot is connected (see TargetLink.robot_connected)."""
        deadline = time.monotonic() + timeout
        while not self.link.robot_connected():
            self._check_stop(goal_handle, "before the first touch")
            if time.monotonic() > deadline:
                raise _Stop(
                    Result.ERROR_TIMEOUT,
                    "no robot connected: nothing publishes /touch/contact or subscribes "
                    f"to /touch/probe_target (waited touch_timeout {timeout:g} s)",
                )
            self.link.wake.wait(0.02)

    def _run(self, goal_handle, run: LocalizationRun, t0: float):
        timeout = float(goal_handle.request.touch_timeout)
        self._wait_for_robot(goal_handle, timeout)
        with self._method_lock:
            request = run.propose()
        target = self._issue(run, request)
        while True:
            contact = self._wait_for_contact(goal_handle, run, target, timeout)
            outcome = self._outcome(run, request, target, contact)
            with self._method_lock:
                run.update(request, outcome, contact_point=point_array(contact.point))
                if not run.finished and goal_handle.is_cancel_requested:
                    raise _Stop(Result.ERROR_CANCELED, f"canceled after {len(run.touches)} touches")
                request = run.propose()
            # The next target leaves before feedback and visuals: they must not add to the
            # robot's idle time between touches.
            next_target = self._issue(run, request) if request is not None else None
            self._publish_state(goal_handle, run, next_target)
            if run.ending is not None:
                code = _ENDING_CODES[run.ending]
                hole = point_array(contact.point) if run.ending == Status.FOUND else None
                return self._end(goal_handle, run, t0, code, run.ending_message(), hole=hole)
            target = next_target

    def _issue(self, run: LocalizationRun, request):
        settings = {name: float(self.p(name)) for name in convert.TARGET_PARAMETERS}
        return self.link.send(convert.probe_target(self._header(), run, request, settings))

    def _wait_for_contact(self, goal_handle, run: LocalizationRun, target, timeout: float):
        def check():
            pending = f"after {len(run.touches)} touches (target {target.target_id} pending)"
            self._check_stop(goal_handle, pending)

        waited = self.link.wait_for_answer(timeout, check, self._robot_time)
        if waited.contact is None:
            p = point_array(target.start)
            clock = (
                f"within touch_timeout {timeout:g} s"
                if waited.robot_s >= timeout
                else f"and its clock (/clock under use_sim_time) stood still for "
                f"{waited.stalled_s:.3g} s, touch_timeout {timeout:g} s"
            )
            raise _Stop(
                Result.ERROR_TIMEOUT,
                f"the robot did not answer target {target.target_id} (touch "
                f"{len(run.touches) + 1} at [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m) {clock}",
            )
        return waited.contact

    def _robot_time(self) -> float:
        """s on the node's clock: the robot's (the sim's /clock under use_sim_time)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _outcome(self, run: LocalizationRun, request, target, contact):
        try:
            return convert.contact_outcome(run, request, contact)
        except session.RobotFault as e:
            raise _Stop(Result.ERROR_ROBOT_FAULT, f"target {target.target_id}: {e}") from None

    def _header(self):
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.p("frame_id"))

    def _publish_state(self, goal_handle, run: LocalizationRun, next_target):
        header = self._header()
        st = SearchState(header=header, goal_id=run_goal_id(goal_handle), method=run.name)
        st.touches = len(run.touches)
        estimate = run.estimate_robot()
        fill_point(st.estimate, estimate)
        st.candidate_area = float(run.method.candidate_area())
        st.last_region = run.touches[-1].region
        st.base_height_resolved = bool(run.method.base_height_resolved)
        st.yaw, st.yaw_observable = run.yaw()
        self._map_tf.publish(header, run.frame.R, st.yaw, run.method.map, estimate)
        goal_handle.publish_feedback(Localize.Feedback(state=st))
        self._state_pub.publish(st)
        nxt = point_array(next_target.start) if next_target is not None else None
        self.visuals.show(run, header, estimate, nxt, self.p("publish_belief"))

    def _end(self, goal_handle, run, t0, code, message, hole=None):
        res = Result(error_code=code, message=message, success=code == Result.ERROR_NONE)
        res.elapsed = time.monotonic() - t0
        res.hole_position.header = self._header()
        if run is not None:
            res.touches = len(run.touches)
            if hole is None and run.touches:
                hole = run.estimate_robot()
            if hole is not None:
                fill_point(res.hole_position.point, hole)
            res.yaw, res.yaw_observable = run.yaw()
        line = f"goal {run_goal_id(goal_handle)}: {message} "
        line += f"({res.touches} touches, {res.elapsed:.2f} s)"
        if res.success:  # rclpy: one severity per call site
            self.get_logger().info(line)
            goal_handle.succeed()
        else:
            self.get_logger().warn(line)
            if code == Result.ERROR_CANCELED and goal_handle.is_cancel_requested:
                goal_handle.canceled()
            else:
                goal_handle.abort()
        return res


def run_goal_id(goal_handle) -> str:
    return bytes(goal_handle.goal_id.uuid).hex()


def create_localizer_node(**kwargs) -> LocalizerNode:
    """The localizer node (keyword arguments of :class:`LocalizerNode`)."""
    return LocalizerNode(**kwargs)


def main(argv=None) -> int:
    keep_freed_memory()  # the updates' large arrays reuse freed pages (core/heap_reuse.py)
    lease = use_short_lease()  # a killed localizer leaves the ROS graph within 2 s

    def make_node(_stop):
        node = create_localizer_node()
        if lease is not None:
            node.get_logger().info(f"DDS participant lease 2 s ({lease})")
        return node

    def finish_goal(node, spin):
        node.begin_shutdown()
        # let a running goal send its (aborted) result before the executor stops
        spin(2.0, while_=lambda: node._active_goal)
        if node.had_goal:  # the result goes out after execute returns
            spin(0.5)

    return run_node(
        make_node,
        prog="localizer_node",
        argv=argv,
        make_executor=lambda: MultiThreadedExecutor(num_threads=4),
        on_stop=finish_goal,
    )


if __name__ == "__main__":
    raise SystemExit(main())
