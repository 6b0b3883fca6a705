"""Python client of the /localize action, in the style of nav2's simple commander.

    import rclpy
    from touch_localizer.ros.client import LocalizeClient, make_goal

    rclpy.init()
    with LocalizeClient() as client:          # leaving the block cancels a running goal
        client.wait_for_server(timeout=10.0)
        goal = make_goal("audio_socket", "alg1", guess=(0.5, 0.0, 0.12), base_height=0.1)
        if client.send_goal(goal):
            while not client.is_done():
                state = client.get_feedback(timeout=1.0)   # touch_msgs/SearchState or None
            result = client.get_result()                    # touch_msgs/action/Localize.Result

The client spins its own node on a background thread, so every call returns within its
timeout whatever the caller's own executor does. `cancel()` works at any time. Leaving the
`with` block (normally, on an exception or a KeyboardInterrupt) cancels a goal that is still
running, waits briefly for the server to acknowledge, and destroys the client: the robot is
never left searching for a client that has gone. A server that dies in mid-goal is noticed
on the ROS graph: once its action server has been unseen for ``SERVER_GONE_S``,
`server_lost` is True and `wait()` / `get_feedback()` return at once (within about 3 s of a
SIGKILL: the localizer's DDS lease is 2 s, ros/participant_lease.py).
`seconds_since_news()` tells a caller that a server still seen has gone silent.
"""

from __future__ import annotations

import json
import math
import threading
import time
import uuid
from collections.abc import Sequence

from action_msgs.srv import CancelGoal
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from touch_msgs.action import Localize

DEFAULT_SERVER = "/localize"
CANCEL_ACK_TIMEOUT = 3.0  # s to wait for the server to acknowledge a cancel on exit
# Discovery can miss a live server for a moment: it counts as gone after this long unseen.
SERVER_GONE_S = 0.5
GRAPH_CHECK_S = 0.1  # s between looks at the graph while a goal runs
HANDSHAKE_TRY_S = 1.0  # s for the server to answer one handshake request (wait_for_server)


def make_goal(
    map_name: str,
    method: str,
    guess: Sequence[float],
    *,
    base_height: float | None = None,
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    max_touches: int = 50,
    touch_timeout: float = 30.0,
    method_params: str | dict = "",
    yaw_range: tuple[float, float] = (0.0, 0.0),
    yaw_bins: int = 0,
    frame_id: str = "fr3_link0",
):
    """A Localize goal from plain values (metres, radians; orientation as x, y, z, w).

    base_height None means unknown (the localizer runs Algorithm 2 first)."""
    g = Localize.Goal()
    g.map_name = map_name
    g.method = method
    g.initial_guess.header.frame_id = frame_id
    g.initial_guess.point.x, g.initial_guess.point.y, g.initial_guess.point.z = map(float, guess)
    q = g.map_orientation
    q.x, q.y, q.z, q.w = map(float, orientation)
    g.base_height_known = base_height is not None
    g.base_height = float(base_height) if base_height is not None else 0.0
    g.max_touches = int(max_touches)
    g.touch_timeout = float(touch_timeout)
    g.method_params = (
        json.dumps(method_params) if isinstance(method_params, dict) else method_params
    )
    g.yaw_min, g.yaw_max = map(float, yaw_range)
    g.yaw_bins = int(yaw_bins)
    return g


class LocalizeClient:
    """Send a Localize goal, poll or wait for it, read its feedback, cancel it."""

    def __init__(
        self, node_name: str = "touch_localize_client", server: str = DEFAULT_SERVER, context=None
    ):
        self.node = Node(node_name, context=context)
        self._action = ActionClient(self.node, Localize, server)
        # the handshake of wait_for_server: a cancel of a goal id that exists nowhere
        self._probe = self.node.create_client(CancelGoal, f"{server}/_action/cancel_goal")
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self.node)
        # Held while spinning and while a request is sent: rclpy's ActionClient sends a
        # request, then registers its future, and a response processed in between is
        # dropped ("Ignoring unexpected goal response"): the goal runs on the server while
        # this client times out and reports it rejected (seen in a loaded demo run).
        self._requests = threading.Lock()
        self._stop = threading.Event()
        self._cond = threading.Condition()
        self._goal_handle = None
        self._result = None  # Localize.Result once done
        self._status = None  # action_msgs/GoalStatus status code once done
        self.feedback: list = []  # every SearchState received for the current goal
        self._seen_feedback = 0
        self._last_news = time.monotonic()  # goal accepted, or its latest feedback
        self._lost = False  # the server left the graph while the goal ran
        self._unseen_since: float | None = None
        self._next_check = 0.0
        self.refusal = ""  # why the last send_goal returned False
        # last: the spin thread reads every attribute above (started earlier, it could die on
        # one not yet set, and with it every goal's responses)
        self._thread = threading.Thread(target=self._spin, name=f"{node_name}-spin", daemon=True)
        self._thread.start()

    def __enter__(self) -> LocalizeClient:
        return self

    def __exit__(self, *_exc) -> None:
        try:
            if not self.is_done():
                self.cancel(timeout=CANCEL_ACK_TIMEOUT)
        finally:
            self.destroy()

    def _spin(self):
        while not self._stop.is_set():
            try:
                with self._requests:
                    self._executor.spin_once(timeout_sec=0.05)
                    self._watch_server()
            except Exception:  # context shut down under us: stop spinning
                if self._stop.is_set() or not self.node.context.ok():
                    return
                raise

    def _watch_server(self) -> None:
        """While a goal runs: the server unseen on the graph for SERVER_GONE_S is lost."""
        now = time.monotonic()
        if now < self._next_check:
            return
        self._next_check = now + GRAPH_CHECK_S
        with self._cond:
            running = self._goal_handle is not None and self._result is None
        if not running or self._lost:
            self._unseen_since = None
            return
        if self._action.server_is_ready():
            self._unseen_since = None
            return
        self._unseen_since = self._unseen_since or now
        if now - self._unseen_since >= SERVER_GONE_S:
            with self._cond:
                self._lost = True
                self._cond.notify_all()

    def _wait_future(self, future, timeout: float | None):
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            return None
        return future.result()

    # ---------------- public API ----------------
    def wait_for_server(self, timeout: float = 10.0) -> bool:
        """True once the /localize server is available and has answered this client (False
        after timeout s).

        Seeing the server is one direction of discovery; the server seeing this client is
        the other, and a goal sent in between went unanswered (a default-tier run: "no
        answer within 10 s", the server never called back). So the server must first answer
        a request that changes nothing: a cancel of a random goal id (with a zero stamp it
        cancels that id only: action_msgs/srv/CancelGoal), repeated until one is answered."""
        deadline = time.monotonic() + timeout
        if not self._action.wait_for_server(timeout_sec=timeout):
            return False
        # the probe is an endpoint of its own: a request sent before it sees the server's
        # cancel service would be dropped, and cost a whole try
        if not self._probe.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
            return False
        while (left := deadline - time.monotonic()) > 0:
            request = CancelGoal.Request()
            request.goal_info.goal_id.uuid = list(uuid.uuid4().bytes)
            with self._requests:
                future = self._probe.call_async(request)
            if self._wait_future(future, min(HANDSHAKE_TRY_S, left)) is not None:
                return True
        return False

    def send_goal(self, goal, timeout: float = 10.0) -> bool:
        """Send a goal; True if accepted. False if rejected (server busy) or no answer in
        time; ``refusal`` then says which."""
        self.refusal = ""
        with self._cond:
            self._goal_handle = None
            self._result = None
            self._status = None
            self.feedback = []
            self._seen_feedback = 0
            self._lost = False
        with self._requests:
            future = self._action.send_goal_async(goal, feedback_callback=self._on_feedback)
        handle = self._wait_future(future, timeout)
        if handle is None or not handle.accepted:
            self.refusal = (
                f"no answer within {timeout:g} s"
                if handle is None
                else "rejected: the localizer runs one goal at a time (cancel the running one)"
            )
            return False
        with self._cond:
            self._goal_handle = handle
            self._last_news = time.monotonic()
        with self._requests:
            handle.get_result_async().add_done_callback(self._on_result)
        return True

    def _on_feedback(self, msg):
        with self._cond:
            self.feedback.append(msg.feedback.state)
            self._last_news = time.monotonic()
            self._cond.notify_all()

    def _on_result(self, future):
        wrapped = future.result()
        with self._cond:
            self._result = wrapped.result
            self._status = wrapped.status
            self._cond.notify_all()

    def server_available(self) -> bool:
        """True while the action server is discovered (it disappears when its process dies)."""
        return self._action.server_is_ready()

    @property
    def server_lost(self) -> bool:
        """True when the server left the ROS graph while the current goal ran (its process
        died): no result will come."""
        with self._cond:
            return self._lost

    def seconds_since_news(self) -> float:
        """s since the goal was accepted or its latest feedback arrived (a touch is done)."""
        with self._cond:
            return time.monotonic() - self._last_news

    def is_done(self) -> bool:
        """True when the goal has a result, or its server was lost (or there is no goal)."""
        with self._cond:
            return self._goal_handle is None or self._result is not None or self._lost

    def get_feedback(self, timeout: float = 0.0):
        """The next SearchState not yet returned (waits up to timeout s), else None."""
        with self._cond:
            self._cond.wait_for(
                lambda: (
                    len(self.feedback) > self._seen_feedback
                    or self._result is not None
                    or self._lost
                ),
                timeout=timeout,
            )
            if len(self.feedback) > self._seen_feedback:
                self._seen_feedback += 1
                return self.feedback[self._seen_feedback - 1]
            return None

    def wait_for_touch(self, touches: int, timeout: float = 5.0) -> bool:
        """Wait up to ``timeout`` s for the feedback of touch ``touches`` (its SearchState's
        touch count); True once it is in ``feedback``. Feedback and the result travel on
        channels of their own (a topic, a service), so the result may overtake the last
        touch's feedback: a caller that shows or counts every touch waits for it by its
        index (``result.touches``) instead of reading ``feedback`` at the result."""
        with self._cond:
            return self._cond.wait_for(
                lambda: any(int(s.touches) >= touches for s in self.feedback), timeout=timeout
            )

    def wait(self, timeout: float | None = None):
        """Block until the result arrives (or timeout s, or the server is lost); returns the
        result or None."""
        with self._cond:
            self._cond.wait_for(
                lambda: self._result is not None or self._goal_handle is None or self._lost,
                timeout=None if timeout is None or math.isinf(timeout) else timeout,
            )
            return self._result

    def get_result(self):
        """The Localize.Result, or None while the goal runs."""
        with self._cond:
            return self._result

    @property
    def status(self):
        """action_msgs/GoalStatus status code of the finished goal (None while it runs)."""
        with self._cond:
            return self._status

    def cancel(self, timeout: float = 5.0) -> bool:
        """Request cancellation of the current goal; True if the server accepted the request."""
        with self._cond:
            handle = self._goal_handle
        if handle is None:
            return False
        with self._requests:
            cancel = handle.cancel_goal_async()
        response = self._wait_future(cancel, timeout)
        return response is not None and len(response.goals_canceling) > 0

    def abandon(self) -> None:
        """Stop following the current goal without a cancel (its server is gone: a cancel
        would only wait for an answer that cannot come). Leaving the with-block then sends
        nothing."""
        with self._cond:
            self._goal_handle = None
            self._cond.notify_all()

    def destroy(self):
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._action.destroy()
        self._executor.remove_node(self.node)
        self.node.destroy_node()
        self._executor.shutdown(timeout_sec=0)
