"""The sim's /insert action server (touch_msgs/action/Insert): a thin adapter.

A goal is handed to the sim node's worker thread (the arm serves one request at a time) as
an ``InsertJob``; the action's execute callback waits for it, sending the depth as feedback.
The checks and the motion are the ROS-free ``touch_sim_fr3.Simulation.insert``.
"""

from __future__ import annotations

import threading

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup

from touch_msgs.action import Insert
from touch_sim_fr3.insertion import InsertResult

SERVER = "/insert"
WAIT_SLICE = 0.1  # s: the execute callback checks for shutdown this often


class InsertJob:
    """One insertion for the worker thread; ``run(sim)`` fills ``result``."""

    def __init__(self, goal, frame: str, feedback):
        self.goal = goal
        self.frame = frame
        self.feedback = feedback
        self.result = None
        self.done = threading.Event()

    def run(self, sim) -> None:
        g = self.goal
        try:
            if g.entry.header.frame_id != self.frame:
                self.result = _refused(
                    f"entry frame '{g.entry.header.frame_id}' is not the robot frame '{self.frame}'"
                )
                return
            p, a = g.entry.point, g.axis
            self.result = sim.insert(
                [p.x, p.y, p.z],
                [a.x, a.y, a.z],
                g.depth,
                g.max_force,
                g.time_limit,
                feedback=self.feedback,
            )
        except Exception as exc:  # noqa: BLE001 - the goal must end, the node keep serving
            self.result = InsertResult(reason=f"internal error: {exc!r}")
        finally:
            self.done.set()


def _refused(reason: str) -> InsertResult:
    return InsertResult(reason=f"refused: {reason}")


class InsertServer:
    """/insert on ``node``; ``submit(job)`` queues a job for the node's worker thread."""

    def __init__(self, node, submit, frame: str, stop: threading.Event):
        self.node = node
        self.submit = submit
        self.frame = frame
        self.stop = stop
        self._busy = threading.Lock()
        self.server = ActionServer(
            node,
            Insert,
            SERVER,
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            cancel_callback=lambda _h: CancelResponse.REJECT,  # a push is short (<= 30 s)
            callback_group=ReentrantCallbackGroup(),
        )

    def _on_goal(self, _goal) -> GoalResponse:
        # one insertion at a time (the arm does one thing at a time)
        return GoalResponse.REJECT if self._busy.locked() else GoalResponse.ACCEPT

    def _execute(self, handle):
        with self._busy:

            def feedback(depth: float) -> None:
                handle.publish_feedback(Insert.Feedback(depth=float(depth)))

            job = InsertJob(handle.request, self.frame, feedback)
            self.submit(job)
            while not job.done.wait(WAIT_SLICE):
                if self.stop.is_set():
                    handle.abort()
                    return Insert.Result(reason="sim_node shut down")
            r = job.result
            out = Insert.Result(
                inserted=bool(r.inserted),
                depth_reached=float(r.depth),
                peak_force=float(r.peak_force),
                sim_time=float(r.sim_time),
                reason=r.reason,
            )
            self.node.get_logger().info(
                f"insert: {'inserted' if r.inserted else 'not inserted'}, depth "
                f"{r.depth * 1e3:.2f} mm, peak force {r.peak_force:.1f} N, lateral "
                f"{r.lateral * 1e3:.2f} mm, "
                f"{r.sim_time:.2f} s sim: {r.reason}"
            )
            if r.inserted:
                handle.succeed()
            else:
                handle.abort()
            return out
