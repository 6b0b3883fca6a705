"""`localizer_node`: the touch_msgs/action/Localize server.

A thin adapter around the ROS-free core (touch_localizer.methods): each touch the core's
method proposes a displacement in the map frame relative to the first touch; the node turns it
into a ProbeTarget in the robot frame, waits for the Contact with the same target id, turns the
contact back into a height along the map normal and hands it to the method (paper, Alg. 1/2:
the touched region is read from the contact height). After every touch it sends feedback and
publishes SearchState, the belief (OccupancyGrid) and markers, all in the robot frame.

Behaviour the users rely on (README, "Localizer node"):
- One goal at a time: a goal arriving while another runs is REJECTED (logged with the id of
  the running goal). A touching robot must never have its motion re-planned under it by a
  second caller; cancel the running goal first. Preemption is deliberately not offered.
- Invalid goals (unknown map or method, a map name that is a path or contains "..", NaN or
  infinite numbers, zero max_touches, a non-positive touch_timeout, bad method_params) are
  accepted only to be aborted at once with error_code ERROR_INVALID_GOAL and a message giving
  the reason, before any ProbeTarget is sent: the action protocol cannot carry a reason with
  a rejection, a result can.
- Contacts are matched by target id. Stale (an earlier target), duplicate (already answered)
  or unknown ids are ignored and logged.
- A target not answered within the goal's touch_timeout aborts the goal (ERROR_TIMEOUT) with a
  message naming the target id and position; the node keeps serving new goals.
- Cancel works at any point, including while waiting for a contact.
- Targets are volatile (a restarted robot must never execute an old one). Before the first
  target the node waits (within touch_timeout) until a robot is connected; when a new
  subscriber of /touch/probe_target appears while a target is pending (a robot restarted
  mid-search), the pending target is sent again with the same id. Robots must answer a
  repeated target_id once.
"""

from __future__ import annotations

import math
import re
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from touch_localizer.ros.convert import (
    belief_grid,
    fill_point,
    point_array,
    rotation_of_quaternion,
    search_markers,
)
from touch_localizer.ros.map_estimate_tf import MapEstimatePublisher

GOAL_POLICY = "reject"  # a second goal while one runs is rejected (see module docstring)
_BARE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_\-]*$")

# name: (default, description, (min, max) or None). Defaults mirror config/localizer.yaml.
PARAMETERS: dict[str, tuple] = {
    "frame_id": ("fr3_link0", "robot base frame of targets, states, belief and markers", None),
    "approach_clearance": (
        0.005,
        "m: a touch starts this far above the highest face of the map (along the map normal)",
        (0.0005, 0.1),
    ),
    "travel_margin": (
        0.003,
        "m: travel allowed below the lowest face before NO_CONTACT",
        (0.0, 0.1),
    ),
    "unknown_base_travel": (
        0.05,
        "m: max travel per touch when the base height is unknown "
        "(touches start at the initial guess's height)",
        (0.001, 0.5),
    ),
    "approach_speed": (
        0.015,
        "m/s along the approach (the paper's robot: 0.01-0.02)",
        (0.001, 0.1),
    ),
    "force_threshold": (4.0, "N: contact force threshold sent with each target", (0.5, 50.0)),
    "press_force": (3.0, "N: pressing force during sweeps", (0.5, 50.0)),
    "sample_spacing": (
        0.0005,
        "m: lateral spacing of sweep samples (the paper's delta_min)",
        (0.00005, 0.01),
    ),
    "drop_depth": (
        0.002,
        "m: a sweep ends when the tip falls this far (into the hole)",
        (0.0001, 0.05),
    ),
    "publish_belief": (True, "publish the candidate belief as nav_msgs/OccupancyGrid", None),
    "max_touches_limit": (1000, "goals asking for more touches than this are invalid", (1, 100000)),
}


def _yaw_of(method) -> tuple[float, bool]:
    """(yaw rad, observable) for SearchState/Result: a method with yaw hypotheses
    (docs/ARCHITECTURE.md, "Unknown yaw")
    reports its estimate, NaN when the map's symmetry hides the yaw; the others work with
    the given orientation (yaw 0)."""
    estimate = getattr(method, "yaw_estimate", None)
    if estimate is None:
        return 0.0, True
    yaw = float(estimate()[0])
    return (yaw, True) if np.isfinite(yaw) else (0.0, False)


class InvalidGoal(ValueError):
    """A goal that cannot be run; the message is the reason given to the caller."""


class _Stop(Exception):
    """Ends a running goal with an error code and message."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


@dataclass
class _Run:
    """Everything one goal needs, fixed when it starts."""

    goal_id: str
    method_name: str
    region_map: object
    method: object
    R: np.ndarray  # (3, 3) map orientation in the robot frame
    first_touch: np.ndarray  # (3,) robot frame: the initial guess
    base_known: bool
    base_height: float
    max_touches: int
    touch_timeout: float
    start_height: float  # along the map normal, robot frame
    max_travel: float
    touches: list = field(default_factory=list)  # (contact point (3,), label or None, name)
    lock: threading.Lock = field(default_factory=threading.Lock)  # method state


def _default_core():
    from touch_localizer import methods
    from touch_localizer.core import region_map

    return region_map.maps_dir, region_map.load_map, methods.make_method


def _make_outcome(height, points=None, heights=None, dropped=False):
    """The core's touch outcome (methods.TouchOutcome) for one contact."""
    from touch_localizer.methods import TouchOutcome

    kwargs = {"height": height}
    if points is not None:
        kwargs.update(points=points, heights=heights)
    try:
        return TouchOutcome(**kwargs, dropped=dropped)
    except TypeError:
        return TouchOutcome(**kwargs)


def create_localizer_node(
    *,
    context=None,
    node_name: str = "localizer_node",
    maps_dir: Callable[[], Path] | None = None,
    load_map: Callable | None = None,
    make_method: Callable | None = None,
    make_outcome: Callable | None = None,
    parameter_overrides: dict | None = None,
):
    """The localizer node. Core functions may be injected (tests use stand-ins)."""
    from geometry_msgs.msg import Point
    from nav_msgs.msg import OccupancyGrid
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )
    from rclpy.action import ActionServer, CancelResponse, GoalResponse
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.event_handler import PublisherEventCallbacks
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header
    from visualization_msgs.msg import MarkerArray

    from touch_msgs.action import Localize
    from touch_msgs.msg import Contact, ProbeTarget, SearchState

    if maps_dir is None or load_map is None or make_method is None:
        d_maps_dir, d_load_map, d_make_method = _default_core()
        maps_dir = maps_dir or d_maps_dir
        load_map = load_map or d_load_map
        make_method = make_method or d_make_method
    make_outcome = make_outcome or _make_outcome
    Result = Localize.Result

    class _Node(Node):
        def __init__(self):
            overrides = [Parameter(k, value=v) for k, v in (parameter_overrides or {}).items()]
            super().__init__(node_name, context=context, parameter_overrides=overrides)
            self._declare_parameters()
            self._group = ReentrantCallbackGroup()
            self._lock = threading.Lock()
            self._active_goal: str | None = None
            self._pending_id: int | None = None
            self._pending_contact = None
            self._wake = threading.Event()
            self._answered: deque[int] = deque(maxlen=4096)
            self._issued: deque[int] = deque(maxlen=4096)
            # target ids unique across restarts of the node, so a late answer to a target of a
            # previous node instance is recognised as unknown (random base, 31 bits).
            self._next_id = int.from_bytes(np.random.default_rng().bytes(4), "little") % (2**31)
            self._map_cache: dict[str, tuple[float, object]] = {}
            self.latencies: deque[float] = deque(maxlen=10000)  # s: contact in -> next target out
            self._contact_arrival = None
            self.ignored_contacts = {"duplicate": 0, "stale": 0, "unknown": 0}
            self.shutting_down = False
            self.had_goal = False
            self._vis_cond = threading.Condition()
            self._vis_job = None
            self._vis_stop = False
            self._vis_thread = threading.Thread(
                target=self._visuals_loop, name="localizer-visuals", daemon=True
            )
            self._vis_thread.start()

            reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            latched = QoSProfile(
                depth=1,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
            self._pending_msg = None
            self._pending_subscribers = 0
            self.resent_targets = 0
            self._target_pub = self.create_publisher(
                ProbeTarget,
                "/touch/probe_target",
                reliable,
                callback_group=self._group,
                event_callbacks=PublisherEventCallbacks(matched=self._on_target_subscriber),
            )
            self._state_pub = self.create_publisher(SearchState, "/touch/search_state", reliable)
            self._belief_pub = self.create_publisher(OccupancyGrid, "/touch/belief", latched)
            self._marker_pub = self.create_publisher(MarkerArray, "/touch/markers", latched)
            self._map_tf = MapEstimatePublisher(self)  # fr3_link0 -> touch_map_estimate
            self.create_subscription(
                Contact, "/touch/contact", self._on_contact, reliable, callback_group=self._group
            )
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
                f"serving /localize (maps in {maps_dir()}, one goal at a time: "
                f"{GOAL_POLICY} while busy)"
            )

        # ---------------- visuals (belief grid, markers) on their own thread ----------------
        def _visuals_loop(self):
            while True:
                with self._vis_cond:
                    self._vis_cond.wait_for(lambda: self._vis_job is not None or self._vis_stop)
                    if self._vis_stop:
                        return
                    job, self._vis_job = self._vis_job, None
                try:
                    self._publish_visuals(*job)
                except Exception as e:  # noqa: BLE001 - visuals must never end a search
                    self.get_logger().warn(f"belief/markers not published: {e!r}")

        def _publish_visuals(self, run, header, estimate, nxt, touches):
            belief_fn = getattr(run.method, "belief", None)
            if self.p("publish_belief") and callable(belief_fn):
                with run.lock:  # not while the search thread updates the method
                    b = belief_fn()
                if b is not None:
                    n = run.R[:, 2]
                    self._belief_pub.publish(
                        belief_grid(
                            b, run.region_map, run.first_touch, run.R, float(n @ estimate), header
                        )
                    )
            self._marker_pub.publish(
                search_markers(
                    header, touches, estimate, nxt, float(run.region_map.tip_radius), -run.R[:, 2]
                )
            )

        def begin_shutdown(self):
            """Abort a running goal at once (the executor is about to stop)."""
            self.shutting_down = True
            self._wake.set()

        def destroy_node(self):
            self.begin_shutdown()
            with self._vis_cond:
                self._vis_stop = True
                self._vis_cond.notify()
            self._vis_thread.join(timeout=2.0)
            return super().destroy_node()

        # ---------------- parameters ----------------
        def _declare_parameters(self):
            for name, (default, description, bounds) in PARAMETERS.items():
                desc = ParameterDescriptor(name=name, description=description)
                if isinstance(default, bool):
                    desc.type = ParameterType.PARAMETER_BOOL
                elif isinstance(default, int):
                    desc.type = ParameterType.PARAMETER_INTEGER
                    if bounds:
                        desc.integer_range = [
                            IntegerRange(from_value=int(bounds[0]), to_value=int(bounds[1]), step=1)
                        ]
                elif isinstance(default, float):
                    desc.type = ParameterType.PARAMETER_DOUBLE
                    if bounds:
                        desc.floating_point_range = [
                            FloatingPointRange(
                                from_value=float(bounds[0]), to_value=float(bounds[1]), step=0.0
                            )
                        ]
                else:
                    desc.type = ParameterType.PARAMETER_STRING
                self.declare_parameter(name, default, desc)

        def p(self, name):
            return self.get_parameter(name).value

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
            self._wake.set()  # wake a wait for a contact at once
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
                    run = self._prepare(goal_id, goal_handle.request)
                except InvalidGoal as e:
                    self.get_logger().warn(f"goal {goal_id} invalid: {e}")
                    raise _Stop(Result.ERROR_INVALID_GOAL, f"invalid goal: {e}") from None
                return self._run(goal_handle, run, t0)
            except _Stop as stop:
                return self._end(goal_handle, run, t0, stop.code, stop.message)
            except Exception as e:  # noqa: BLE001 - a bug: report it, never leave the goal hanging
                self.get_logger().error(f"goal {goal_id}: internal error {e!r}")
                return self._end(
                    goal_handle,
                    run,
                    t0,
                    Result.ERROR_INTERNAL,
                    f"internal error: {type(e).__name__}: {e}",
                )
            finally:
                with self._lock:
                    self._active_goal = None
                    self._contact_arrival = None  # the last contact has no next target
                    self._pending_id = None
                    self._pending_msg = None
                    self._pending_contact = None

        # ---------------- goal validation ----------------
        def _resolve_map(self, name: str):
            if not name:
                raise InvalidGoal("map_name is empty")
            if ".." in name or "/" in name or "\\" in name or not _BARE_NAME.match(name):
                raise InvalidGoal(
                    f"map_name {name!r} must be a bare map name (letters, digits, "
                    "'_' or '-'; no path, no '..')"
                )
            root = Path(maps_dir()).resolve()
            path = root / f"{name}.yaml"
            if not path.is_file() or path.resolve().parent != root:
                known = sorted(p.stem for p in root.glob("*.yaml"))
                raise InvalidGoal(
                    f"unknown map {name!r} (maps in {root}: {', '.join(known) or 'none'})"
                )
            mtime = path.stat().st_mtime
            cached = self._map_cache.get(name)
            if cached and cached[0] == mtime:
                return cached[1]
            try:
                m = load_map(path)
            except ValueError as e:
                raise InvalidGoal(f"map {name!r} cannot be loaded: {e}") from None
            self._map_cache[name] = (mtime, m)
            return m

        def _prepare(self, goal_id: str, g) -> _Run:
            guess = point_array(g.initial_guess.point)
            if not np.all(np.isfinite(guess)):
                raise InvalidGoal(f"initial_guess is not finite: {guess.tolist()}")
            frame = self.p("frame_id")
            if g.initial_guess.header.frame_id not in ("", frame):
                raise InvalidGoal(
                    f"initial_guess is in frame {g.initial_guess.header.frame_id!r}; "
                    f"this localizer works in {frame!r}"
                )
            try:
                R = rotation_of_quaternion(g.map_orientation)
            except ValueError as e:
                raise InvalidGoal(str(e)) from None
            if g.max_touches <= 0:
                raise InvalidGoal("max_touches must be > 0")
            if g.max_touches > self.p("max_touches_limit"):
                raise InvalidGoal(
                    f"max_touches {g.max_touches} exceeds max_touches_limit "
                    f"{self.p('max_touches_limit')}"
                )
            if not (math.isfinite(g.touch_timeout) and g.touch_timeout > 0):
                raise InvalidGoal(
                    f"touch_timeout must be a finite number > 0 s (got {g.touch_timeout})"
                )
            if g.base_height_known and not math.isfinite(g.base_height):
                raise InvalidGoal("base_height is not finite")
            for name in ("yaw_min", "yaw_max"):
                if not math.isfinite(getattr(g, name)):
                    raise InvalidGoal(f"{name} is not finite")
            if g.yaw_max < g.yaw_min:
                raise InvalidGoal("yaw_max < yaw_min")
            params = {}
            if g.method_params.strip():
                try:
                    params = yaml.safe_load(g.method_params)
                except yaml.YAMLError as e:
                    raise InvalidGoal(f"method_params is not YAML/JSON: {e}") from None
                if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
                    raise InvalidGoal("method_params must be a mapping of names to values")
            clash = sorted(
                set(params) & {"max_touches", "base_height_known", "yaw_min", "yaw_max", "yaw_bins"}
            )
            if clash:
                raise InvalidGoal(
                    f"method_params may not set {', '.join(clash)}: use the goal's own fields"
                )
            if not g.method:
                raise InvalidGoal("method is empty")
            region_map = self._resolve_map(g.map_name)
            params["max_touches"] = int(g.max_touches)
            if not g.base_height_known:
                params["base_height_known"] = False
            if g.yaw_bins > 1 and g.yaw_max > g.yaw_min:
                params.update(
                    yaw_min=float(g.yaw_min), yaw_max=float(g.yaw_max), yaw_bins=int(g.yaw_bins)
                )
            try:
                method = make_method(g.method, region_map, **params)
            except (ValueError, TypeError) as e:
                raise InvalidGoal(f"method {g.method!r}: {e}") from None

            heights = np.asarray(region_map.region_heights, dtype=float)
            n = R[:, 2]
            if g.base_height_known:
                start = float(g.base_height) + heights.max() + self.p("approach_clearance")
                travel = (
                    heights.max()
                    - heights.min()
                    + self.p("approach_clearance")
                    + self.p("travel_margin")
                )
            else:
                start = float(n @ guess)
                travel = self.p("unknown_base_travel")
            return _Run(
                goal_id=goal_id,
                method_name=g.method,
                region_map=region_map,
                method=method,
                R=R,
                first_touch=guess,
                base_known=bool(g.base_height_known),
                base_height=float(g.base_height),
                max_touches=int(g.max_touches),
                touch_timeout=float(g.touch_timeout),
                start_height=start,
                max_travel=float(travel),
            )

        # ---------------- the touch loop ----------------
        def _wait_for_robot(self, goal_handle, run: _Run):
            """Until a robot is connected: a Contact publisher exists and the target publisher has
            a subscriber. Targets are volatile (a robot restarting must never execute an old
            one), so one sent before discovery completes would be lost."""
            deadline = time.monotonic() + run.touch_timeout
            while not (
                self.count_publishers("/touch/contact") > 0
                and self._target_pub.get_subscription_count() > 0
            ):
                if self.shutting_down:
                    raise _Stop(Result.ERROR_CANCELED, "the localizer is shutting down")
                if goal_handle.is_cancel_requested:
                    raise _Stop(Result.ERROR_CANCELED, "canceled before the first touch")
                if time.monotonic() > deadline:
                    raise _Stop(
                        Result.ERROR_TIMEOUT,
                        "no robot connected: nothing publishes /touch/contact or subscribes "
                        f"to /touch/probe_target (waited touch_timeout {run.touch_timeout:g} s)",
                    )
                self._wake.wait(0.02)

        def _run(self, goal_handle, run: _Run, t0: float):
            self._wait_for_robot(goal_handle, run)
            with run.lock:
                request = run.method.propose()
            target = self._issue(run, request)
            while True:
                contact = self._wait_for_contact(goal_handle, run, target)
                outcome = self._outcome(run, request, target, contact)
                with run.lock:
                    run.method.update(request, outcome)
                    self._record_touch(run, contact, outcome)
                    found = bool(getattr(run.method, "found", False))
                    done = bool(getattr(run.method, "done", False)) or found
                    more = not done and len(run.touches) < run.max_touches
                    if more and goal_handle.is_cancel_requested:
                        raise _Stop(
                            Result.ERROR_CANCELED, f"canceled after {len(run.touches)} touches"
                        )
                    request = run.method.propose() if more else None
                n_touches = len(run.touches)
                # The next target leaves before feedback and visuals: they must not add to the
                # robot's idle time between touches.
                next_target = self._issue(run, request) if request is not None else None
                state = self._publish_state(goal_handle, run, next_target)
                if found:
                    hole = point_array(contact.point)
                    return self._end(
                        goal_handle,
                        run,
                        t0,
                        Result.ERROR_NONE,
                        f"hole found after {n_touches} touches",
                        hole=hole,
                        state=state,
                    )
                status = str(getattr(run.method, "status", ""))
                if next_target is None and (status == "max_touches" or not done):
                    raise _Stop(
                        Result.ERROR_MAX_TOUCHES,
                        f"max_touches ({run.max_touches}) used without reaching the hole",
                    )
                if done:
                    raise _Stop(
                        Result.ERROR_INCONSISTENT,
                        f"no hypothesis is consistent with the {n_touches} touches "
                        f"(method status {status or 'done'}: map or robot error)",
                    )
                target = next_target

        def _robot_point(self, run: _Run, d) -> np.ndarray:
            """Map-frame displacement from the first touch (2,) -> start point (3,), robot frame."""
            q = run.first_touch + run.R[:, :2] @ np.asarray(d, dtype=float)
            n = run.R[:, 2]
            return q + (run.start_height - n @ q) * n

        def _issue(self, run: _Run, request):
            pts = np.atleast_2d(np.asarray(request.points, dtype=float))
            if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0 or not np.all(np.isfinite(pts)):
                raise _Stop(Result.ERROR_INTERNAL, f"method proposed invalid points {pts!r}")
            msg = ProbeTarget()
            msg.header = self._header()
            with self._lock:
                self._next_id = (self._next_id + 1) % (2**32)
                msg.target_id = self._next_id
            sweep = getattr(request, "kind", "touch") == "sweep"
            msg.mode = ProbeTarget.MODE_SWEEP if sweep else ProbeTarget.MODE_TOUCH
            fill_point(msg.start, self._robot_point(run, pts[0]))
            fill_point(msg.approach, -run.R[:, 2])
            msg.max_travel = run.max_travel
            msg.approach_speed = float(self.p("approach_speed"))
            msg.force_threshold = float(self.p("force_threshold"))
            if sweep:
                msg.waypoints = [fill_point(Point(), self._robot_point(run, d)) for d in pts[1:]]
                msg.press_force = float(self.p("press_force"))
                msg.sample_spacing = float(self.p("sample_spacing"))
                msg.drop_depth = float(self.p("drop_depth"))
            with self._lock:
                self._pending_id = msg.target_id
                self._pending_msg = msg
                self._pending_contact = None
                self._issued.append(msg.target_id)
                self._wake.clear()
                arrival = self._contact_arrival
                self._contact_arrival = None
            with self._lock:
                self._pending_subscribers = self._target_pub.get_subscription_count()
            self._target_pub.publish(msg)
            if arrival is not None:
                self.latencies.append(time.monotonic() - arrival)
            return msg

        def _on_target_subscriber(self, info):
            """A new subscriber of /touch/probe_target (a robot (re)started, a viewer): targets
            are volatile, so the pending one is sent again for it (same id; the localizer takes
            one answer per id, and robots must answer a repeated target_id once)."""
            if info.current_count_change <= 0:
                return
            n_now = self._target_pub.get_subscription_count()
            with self._lock:
                # only a subscriber that matched after the target went out needs it again (the
                # event may be handled after a match that preceded the publication)
                msg = (
                    self._pending_msg
                    if self._pending_contact is None and n_now > self._pending_subscribers
                    else None
                )
                if msg is not None:
                    self.resent_targets += 1
                    self._pending_subscribers = n_now
            if msg is not None:
                self.get_logger().info(
                    f"new subscriber on /touch/probe_target: re-sent pending target {msg.target_id}"
                )
                self._target_pub.publish(msg)

        def _on_contact(self, msg):
            arrival = time.monotonic()
            with self._lock:
                tid = msg.target_id
                if tid == self._pending_id and self._pending_contact is None:
                    self._pending_contact = msg
                    self._contact_arrival = arrival
                    self._answered.append(tid)
                    self._wake.set()
                    return
                kind = (
                    "duplicate"
                    if tid in self._answered
                    else "stale"
                    if tid in self._issued
                    else "unknown"
                )
                self.ignored_contacts[kind] += 1
            self.get_logger().warn(
                f"ignored a Contact with {kind} target id {tid} (waiting for {self._pending_id})"
            )

        def _wait_for_contact(self, goal_handle, run: _Run, target):
            deadline = time.monotonic() + run.touch_timeout
            while True:
                with self._lock:
                    contact = self._pending_contact
                if contact is not None:
                    return contact
                if self.shutting_down:
                    raise _Stop(Result.ERROR_CANCELED, "the localizer is shutting down")
                if goal_handle.is_cancel_requested:
                    raise _Stop(
                        Result.ERROR_CANCELED,
                        f"canceled after {len(run.touches)} touches (target "
                        f"{target.target_id} was pending)",
                    )
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    p = point_array(target.start)
                    raise _Stop(
                        Result.ERROR_TIMEOUT,
                        f"the robot did not answer target {target.target_id} (touch "
                        f"{len(run.touches) + 1} at [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m) "
                        f"within touch_timeout {run.touch_timeout:g} s",
                    )
                # woken by a contact or a cancel request; the timeout bounds the cancel check
                # for clients whose cancel races the wait.
                self._wake.wait(min(remaining, 0.05))

        def _height(self, run: _Run, p: np.ndarray) -> float:
            h = float(run.R[:, 2] @ p)
            return h - run.base_height if run.base_known else h

        def _outcome(self, run: _Run, request, target, contact):
            if contact.status == Contact.FAULT:
                raise _Stop(
                    Result.ERROR_ROBOT_FAULT,
                    f"robot fault on target {target.target_id}: "
                    f"{contact.reason or 'no reason given'}",
                )
            if contact.status == Contact.NO_CONTACT:
                return make_outcome(None)
            p = point_array(contact.point)
            if not np.all(np.isfinite(p)):
                raise _Stop(
                    Result.ERROR_ROBOT_FAULT,
                    f"robot answered target {target.target_id} with a non-finite contact point",
                )
            if target.mode == ProbeTarget.MODE_SWEEP:
                s = np.array([point_array(q) for q in contact.samples]).reshape(-1, 3)
                if not np.all(np.isfinite(s)):
                    raise _Stop(
                        Result.ERROR_ROBOT_FAULT,
                        f"robot answered sweep {target.target_id} with non-finite samples",
                    )
                d = (s - run.first_touch) @ run.R[:, :2]  # R^T (s - p0), first two rows
                hs = s @ run.R[:, 2] - (run.base_height if run.base_known else 0.0)
                return make_outcome(
                    self._height(run, p), points=d, heights=hs, dropped=bool(contact.dropped)
                )
            return make_outcome(self._height(run, p))

        def _region_of(self, run: _Run, outcome):
            """(label, name) of the region a touch height reads as, for display."""
            if outcome.height is None:
                return None, "no contact"
            if not run.base_known:
                return None, f"z={outcome.height:.4f}"
            rm = run.region_map
            heights = np.asarray(rm.region_heights, dtype=float)
            i = int(np.argmin(np.abs(heights - outcome.height)))
            if abs(heights[i] - outcome.height) > float(rm.height_tolerance):
                return None, "inconsistent"
            return i, str(rm.region_names[i])

        def _record_touch(self, run: _Run, contact, outcome):
            # the method's own reading of the touch (felt map, core) when it offers one
            name_fn = getattr(run.method, "last_region", None)
            if callable(name_fn):
                label = getattr(run.method, "last_label", None)
                label = None if label is None or label < 0 else int(label)
                name = name_fn()
            else:
                label, name = self._region_of(run, outcome)
            run.touches.append((point_array(contact.point), label, name))

        def _header(self):
            return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.p("frame_id"))

        def _estimate_robot(self, run: _Run) -> np.ndarray:
            est = np.asarray(run.method.estimate(), dtype=float).reshape(2)
            q = run.first_touch + run.R[:, :2] @ est
            n = run.R[:, 2]
            top = (
                run.base_height + float(np.max(run.region_map.region_heights))
                if run.base_known
                else float(n @ run.touches[0][0])
            )
            return q + (top - n @ q) * n

        def _publish_state(self, goal_handle, run: _Run, next_target):
            header = self._header()
            st = SearchState(
                header=header, goal_id=run.goal_id, method=run.method_name, touches=len(run.touches)
            )
            estimate = self._estimate_robot(run)
            fill_point(st.estimate, estimate)
            st.candidate_area = float(run.method.candidate_area())
            st.last_region = run.touches[-1][2]
            st.base_height_resolved = bool(
                run.base_known or getattr(run.method, "base_height_resolved", False)
            )
            st.yaw, st.yaw_observable = _yaw_of(run.method)
            self._map_tf.publish(header, run.R, st.yaw, run.region_map, estimate)
            feedback = Localize.Feedback(state=st)
            goal_handle.publish_feedback(feedback)
            self._state_pub.publish(st)
            nxt = point_array(next_target.start) if next_target is not None else None
            with self._vis_cond:  # the latest state only: a slow viewer never slows the search
                self._vis_job = (run, header, estimate, nxt, list(run.touches))
                self._vis_cond.notify()
            return st

        def _end(self, goal_handle, run, t0, code, message, hole=None, state=None):
            res = Result()
            res.error_code = code
            res.message = message
            res.success = code == Result.ERROR_NONE
            res.elapsed = time.monotonic() - t0
            res.hole_position.header = self._header()
            if run is not None:
                res.touches = len(run.touches)
                if hole is None and run.touches:
                    try:
                        hole = self._estimate_robot(run)
                    except Exception:  # noqa: BLE001 - the estimate is a courtesy on failure
                        hole = None
                if hole is not None:
                    fill_point(res.hole_position.point, hole)
                res.yaw, res.yaw_observable = _yaw_of(run.method)
            line = (
                f"goal {bytes(goal_handle.goal_id.uuid).hex()}: {message} "
                f"({res.touches} touches, {res.elapsed:.2f} s)"
            )
            if res.success:  # rclpy: one severity per call site
                self.get_logger().info(line)
            else:
                self.get_logger().warn(line)
            if res.success:
                goal_handle.succeed()
            elif code == Result.ERROR_CANCELED and goal_handle.is_cancel_requested:
                goal_handle.canceled()
            else:
                goal_handle.abort()
            return res

    return _Node()


def main(argv=None) -> int:
    import faulthandler
    import signal
    import sys

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # `kill -USR1`: dump the threads
    # SIGINT/SIGTERM only set a flag: a KeyboardInterrupt raised at a random point of a
    # worker thread's lock or C call could hang the shutdown.
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    rclpy.init(
        args=argv if argv is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO
    )
    node = executor = None
    try:
        node = create_localizer_node()
        executor = MultiThreadedExecutor(num_threads=4)
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.begin_shutdown()
        if executor is not None:
            # let a running goal send its (aborted) result before the executor stops
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline and node is not None and node._active_goal:
                executor.spin_once(timeout_sec=0.05)
            if node is not None and node.had_goal:  # the result goes out after execute returns
                end = time.monotonic() + 0.5
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.05)
            executor.shutdown(timeout_sec=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
