"""A stand-in robot: answers touch_msgs/ProbeTarget with touch_msgs/Contact from a surface function.

Used by the tests (and by users who want to exercise the localizer without the sim). The
surface is a callable `surface(start (3,), approach (3,)) -> contact point (3,) or None`
(None: no contact within travel); `surface_of_map` builds one from the core's touch oracle.
Misbehaviours for fault tests: `mute` (never answer), `duplicate` (answer twice), `stale_first`
(first repeat the previous answer's id), `unknown_first` (first answer an id never issued).
"""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from touch_localizer.core.frames import MapFrame
from touch_localizer.core.region_map import load_map
from touch_localizer.core.trials import draw_first_touch
from touch_localizer.ros.convert import fill_point, point_array
from touch_localizer.ros.entrypoint import run_node
from touch_msgs.msg import Contact, ProbeTarget


class FakeRobot(Node):
    """Answers each ProbeTarget once with the Contact of ``surface`` (see module docstring)."""

    def __init__(
        self,
        surface: Callable,
        *,
        context=None,
        node_name: str = "fake_robot",
        frame_id: str = "fr3_link0",
    ):
        super().__init__(node_name, context=context)
        self.surface = surface
        self.frame_id = frame_id
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(Contact, "/touch/contact", qos)
        self.create_subscription(ProbeTarget, "/touch/probe_target", self._on_target, qos)
        self.mute = False
        self.duplicate = False
        self.stale_first = False
        self.unknown_first = False
        self.touch_time = 0.0  # s a touch takes (the answer waits this long)
        self.targets: list = []
        self.seen: set[int] = set()
        self.answered: list[int] = []
        self.lock = threading.Lock()
        # s: from publishing a Contact to receiving the next ProbeTarget (the robot's idle
        # time the localizer causes, transport both ways included)
        self.latencies: list[float] = []
        self.last_contact_time: float | None = None

    def _contact_for(self, t) -> Contact:
        c = Contact()
        c.header.stamp = self.get_clock().now().to_msg()
        c.header.frame_id = self.frame_id
        c.target_id = t.target_id
        start, approach = point_array(t.start), point_array(t.approach)
        hit = self.surface(start, approach)
        if hit is None:
            c.status = Contact.NO_CONTACT
            end = start + t.max_travel * approach
            fill_point(c.point, end)
            c.travel = float(t.max_travel)
        else:
            hit = np.asarray(hit, dtype=float)
            travel = float(approach @ (hit - start))
            if travel > t.max_travel:
                c.status = Contact.NO_CONTACT
                fill_point(c.point, start + t.max_travel * approach)
                c.travel = float(t.max_travel)
            else:
                c.status = Contact.CONTACT
                fill_point(c.point, hit)
                c.travel = travel
                c.force = float(t.force_threshold)
        if t.mode == ProbeTarget.MODE_SWEEP:
            c.samples = [c.point]
        return c

    def _on_target(self, t):
        now = time.monotonic()
        with self.lock:
            if t.target_id in self.seen:  # a re-sent target: answer each id once
                return
            self.seen.add(t.target_id)
            if self.last_contact_time is not None:
                self.latencies.append(now - self.last_contact_time)
                self.last_contact_time = None
            self.targets.append(t)
            mute = self.mute
        if mute:
            return
        if self.touch_time > 0:  # the robot moving: this node serves one target at a time
            time.sleep(self.touch_time)
        if self.unknown_first:
            bogus = self._contact_for(t)
            bogus.target_id = (t.target_id + 1000003) % (2**32)
            self.pub.publish(bogus)
        if self.stale_first and self.answered:
            stale = self._contact_for(t)
            stale.target_id = self.answered[-1]
            self.pub.publish(stale)
        c = self._contact_for(t)
        with self.lock:
            self.last_contact_time = time.monotonic()
        self.pub.publish(c)
        if self.duplicate:
            self.pub.publish(c)
        with self.lock:
            self.answered.append(t.target_id)


def create_fake_robot_node(
    surface: Callable, *, context=None, node_name: str = "fake_robot", frame_id: str = "fr3_link0"
) -> FakeRobot:
    return FakeRobot(surface, context=context, node_name=node_name, frame_id=frame_id)


def surface_of_map(
    region_map,
    first_touch_map,
    guess_robot,
    R,
    base_height: float,
    height_at: Callable | None = None,
):
    """Surface function for an object whose map frame puts the initial guess at first_touch_map.

    The true object pose: p_robot = R p_map + t with t chosen so that the guess's lateral
    position corresponds to map point first_touch_map (docs/ARCHITECTURE.md, "Trials").
    `height_at(xy (N,2)) -> (N,)` felt heights in the map frame (the core's oracle); by default
    the map's bare surface heights of the cell under the point (outside: the outside region).
    """
    R = np.asarray(R, dtype=float)
    guess = np.asarray(guess_robot, dtype=float)
    p0 = np.asarray(first_touch_map, dtype=float)
    if height_at is None:
        heights = region_map.surface_heights()

        def height_at(xy):
            ij = region_map.cells_of_xy(np.atleast_2d(xy))
            H, W = heights.shape
            inside = (ij[:, 0] >= 0) & (ij[:, 0] < H) & (ij[:, 1] >= 0) & (ij[:, 1] < W)
            out = np.full(len(ij), float(region_map.region_heights[region_map.outside_label]))
            out[inside] = heights[ij[inside, 0], ij[inside, 1]]
            return out

    frame = MapFrame(R, guess, base_height=base_height)  # anchored at the guess

    def surface(start, approach):
        d = frame.displacement_of(start)  # displacement from the guess, map frame
        h = float(height_at((p0 + d)[None, :])[0])
        return start + (h - frame.height_of(start)) * frame.normal

    return surface


def main(argv=None) -> int:
    """A fake robot process for one hidden object pose (identity orientation)."""
    p = argparse.ArgumentParser(
        prog="fake_robot",
        description="Answer /touch/probe_target with /touch/contact from a map's felt surface "
        "(no physics), and publish /ground_truth/hole. For tests and dry runs.",
    )
    p.add_argument("--map", default="audio_socket")
    p.add_argument("--guess", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
    p.add_argument("--base-height", type=float, required=True)
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="draw where the first touch lands (trials.draw_first_touch)",
    )
    p.add_argument(
        "--p0",
        type=float,
        nargs=2,
        default=None,
        metavar=("X", "Y"),
        help="map-frame position of the first touch (instead of --seed)",
    )
    p.add_argument("--touch-time", type=float, default=0.0, help="s each touch takes")
    args = p.parse_args(argv)

    try:
        m = load_map(args.map)
    except (ValueError, OSError) as e:
        p.error(str(e))
    p0 = (
        np.asarray(args.p0)
        if args.p0 is not None
        else draw_first_touch(m, np.random.default_rng(args.seed))
    )
    felt = m.felt()
    R = np.eye(3)
    guess = np.asarray(args.guess, dtype=float)
    surface = surface_of_map(m, p0, guess, R, args.base_height, height_at=felt.heights_at_xy)
    xy = guess[:2] + (m.goal_centroid() - p0)
    top = float(np.max(m.region_heights))

    def make_node(_stop):
        node = create_fake_robot_node(surface)
        node.touch_time = max(0.0, args.touch_time)
        gt = node.create_publisher(
            PointStamped,
            "/ground_truth/hole",
            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        )
        hole = PointStamped()
        hole.header.frame_id = "fr3_link0"
        hole.header.stamp = node.get_clock().now().to_msg()
        fill_point(hole.point, [xy[0], xy[1], args.base_height + top])
        gt.publish(hole)
        node.get_logger().info(
            f"fake robot: first touch at map {np.round(p0, 5).tolist()}, "
            f"hole at {np.round(xy, 5).tolist()}"
        )
        return node

    return run_node(make_node, prog="fake_robot")


if __name__ == "__main__":
    raise SystemExit(main())
