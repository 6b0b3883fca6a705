"""Client of the robot's /insert action (touch_msgs/action/Insert): insertion after Localize.

``InsertClient.insert(request)`` sends a checked ``core.insertion.InsertRequest`` (from
``core.insertion.insertion_for``: the reported hole, the map, the base height) and waits for
the result. The client spins its own node, in the calling thread, while it waits.
"""

from __future__ import annotations

from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from touch_localizer.core.insertion import InsertRequest
from touch_msgs.action import Insert

DEFAULT_SERVER = "/insert"


def make_insert_goal(req: InsertRequest, frame_id: str = "fr3_link0"):
    g = Insert.Goal()
    g.entry.header.frame_id = frame_id
    g.entry.point.x, g.entry.point.y, g.entry.point.z = (float(v) for v in req.entry)
    g.axis.x, g.axis.y, g.axis.z = (float(v) for v in req.axis)
    g.depth, g.max_force, g.time_limit = float(req.depth), float(req.max_force), req.time_limit
    return g


def insert_summary(result) -> dict:
    """The JSON fields of an insertion (demo.sh's last line, sim_bench's runs)."""
    return {
        "inserted": bool(result.inserted),
        "insert_depth_mm": round(float(result.depth_reached) * 1e3, 3),
        "insert_peak_force_n": round(float(result.peak_force), 2),
        "insert_sim_s": round(float(result.sim_time), 3),
        "insert_reason": result.reason,
    }


class InsertClient:
    """Sends Insert goals and spins its own node only inside ``insert`` (the calling thread):
    a goal sent while another thread spins can have its response handled before rclpy's
    ActionClient has registered the request ("Ignoring unexpected goal response")."""

    def __init__(self, server: str = DEFAULT_SERVER, context=None):
        self.node = Node("touch_insert_client", context=context)
        self._action = ActionClient(self.node, Insert, server)
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self.node)
        self.feedback: list[float] = []

    def _wait(self, future, timeout: float):
        self._executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.result() if future.done() else None

    def insert(self, req: InsertRequest, frame_id: str = "fr3_link0", timeout: float = 120.0):
        """Insert.Result, or None when no server answered or the goal was rejected in time."""
        if not self._action.wait_for_server(timeout_sec=10.0):
            return None
        self.feedback = []
        handle = self._wait(
            self._action.send_goal_async(
                make_insert_goal(req, frame_id),
                feedback_callback=lambda m: self.feedback.append(m.feedback.depth),
            ),
            10.0,
        )
        if handle is None or not handle.accepted:
            return None
        answer = self._wait(handle.get_result_async(), timeout)
        return None if answer is None else answer.result

    def destroy(self) -> None:
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
