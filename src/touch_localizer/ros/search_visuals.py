"""The belief grid and markers of a running search, published on their own thread.

Only the latest state is drawn: a slow viewer (or a large belief grid to serialise) never
slows the search or the robot.
"""

from __future__ import annotations

import threading

from nav_msgs.msg import OccupancyGrid
from visualization_msgs.msg import MarkerArray

from touch_localizer.methods.session import LocalizationRun
from touch_localizer.ros.convert import belief_grid, search_markers


class SearchVisuals:
    """Publishes /touch/belief and /touch/markers (latched) for ``node``."""

    def __init__(self, node, latched_qos, method_lock: threading.Lock):
        self.node = node
        self._method_lock = method_lock  # held while the search thread steps the method
        self._belief_pub = node.create_publisher(OccupancyGrid, "/touch/belief", latched_qos)
        self._marker_pub = node.create_publisher(MarkerArray, "/touch/markers", latched_qos)
        self._cond = threading.Condition()
        self._job = None
        self._stop = False
        self._thread = threading.Thread(target=self._loop, name="localizer-visuals", daemon=True)
        self._thread.start()

    def show(self, run: LocalizationRun, header, estimate, next_target, with_belief: bool):
        """Draw this state next (replacing one not drawn yet)."""
        with self._cond:
            self._job = (run, header, estimate, next_target, list(run.touches), with_belief)
            self._cond.notify()

    def stop(self):
        with self._cond:
            self._stop = True
            self._cond.notify()
        self._thread.join(timeout=2.0)

    def _loop(self):
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._job is not None or self._stop)
                if self._stop:
                    return
                job, self._job = self._job, None
            try:
                self._publish(*job)
            except Exception as e:  # noqa: BLE001 - visuals must never end a search
                self.node.get_logger().warn(f"belief/markers not published: {e!r}")

    def _publish(self, run, header, estimate, next_target, touches, with_belief):
        frame, region_map = run.frame, run.method.map
        if with_belief:
            with self._method_lock:
                b = run.method.belief()
            plane = float(frame.normal @ estimate)
            grid = belief_grid(b, region_map, frame.origin, frame.R, plane, header)
            self._belief_pub.publish(grid)
        tip = float(region_map.tip_radius)
        markers = search_markers(header, touches, estimate, next_target, tip, frame.approach)
        self._marker_pub.publish(markers)
