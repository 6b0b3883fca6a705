"""Insertion after localization: the checked request and the request for a reported hole.

ROS-free. After a successful Localize the tool (pin, probe or connector) is inserted at the
reported hole along the map's approach axis (paper, Sec. 4: the robot inserts the pin under
Cartesian impedance with lateral compliance). The robot side owns the motion (the sim's
``touch_sim_fr3.insertion``, served as ``touch_msgs/action/Insert``); this module holds the
one check every insertion goal passes before anything moves, and the goal a client derives
from the map and the reported hole (docs/ARCHITECTURE.md, "Insertion").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from touch_localizer.core.region_map import RegionMap

#: Limits of an insertion goal (a refused goal names the one it breaks).
MAX_DEPTH = 0.02  # m: deeper than any shipped map's nominal insertion
MAX_FORCE = 30.0  # N: the guarded touch's collision limit (executor.motion.max_move_force)
MAX_TIME = 30.0  # s of robot time for the descent
AXIS_TOLERANCE = 1e-3  # |axis| must be within this of 1

#: Defaults of the goal a client derives from a map (insertion_for).
NOMINAL_DEPTH = 0.005  # m below the hole opening (a 3.5 mm audio plug seats about 5 mm deeper)
DEPTH_MARGIN = 0.0005  # m: the requested depth stays this far above the hole's floor
DEFAULT_MAX_FORCE = 15.0  # N: well above the 5 N the insertion presses with, under MAX_FORCE
DEFAULT_TIME_LIMIT = 3.0  # s: the descent takes ~1 s at 10 mm/s


@dataclass(frozen=True)
class InsertRequest:
    """A checked insertion goal; robot frame, metres, newtons, seconds."""

    entry: np.ndarray  # (3,) the hole opening on the insertion axis
    axis: np.ndarray  # (3,) unit insertion direction (into the object)
    depth: float  # how far past the entry the tool's end must reach
    max_force: float  # a sustained contact force above this ends the insertion (failed)
    time_limit: float  # the depth must be reached within this much descent time


def check_insert(entry, axis, depth, max_force, time_limit) -> InsertRequest:
    """The checked request; raises ValueError naming the problem (nothing has moved yet)."""
    vals = np.concatenate([np.ravel(entry), np.ravel(axis), [depth, max_force, time_limit]])
    if vals.size != 9:
        raise ValueError("entry and axis must be 3-vectors")
    if not np.all(np.isfinite(vals.astype(float))):
        raise ValueError("non-finite value in the insertion goal (entry, axis, depth, force, time)")
    a = np.asarray(axis, dtype=float).reshape(3)
    norm = float(np.linalg.norm(a))
    if abs(norm - 1.0) > AXIS_TOLERANCE:
        raise ValueError(f"insertion axis must be a unit vector, its norm is {norm:.6g}")
    if not 0.0 < depth <= MAX_DEPTH:
        raise ValueError(f"insertion depth {depth * 1e3:.3g} mm not in (0, {MAX_DEPTH * 1e3:g}] mm")
    if not 0.0 < max_force <= MAX_FORCE:
        raise ValueError(f"max_force {max_force:.3g} N not in (0, {MAX_FORCE:g}] N")
    if not 0.0 < time_limit <= MAX_TIME:
        raise ValueError(f"time_limit {time_limit:.3g} s not in (0, {MAX_TIME:g}] s")
    return InsertRequest(
        entry=np.asarray(entry, dtype=float).reshape(3).copy(),
        axis=a / norm,
        depth=float(depth),
        max_force=float(max_force),
        time_limit=float(time_limit),
    )


def hole_opening_height(region_map: RegionMap) -> float:
    """m along map z: the goal's top edge (highest bare height bordering the goal region)."""
    goal = region_map.labels == region_map.goal_label
    border = np.zeros_like(goal)
    border[1:, :] |= goal[:-1, :]
    border[:-1, :] |= goal[1:, :]
    border[:, 1:] |= goal[:, :-1]
    border[:, :-1] |= goal[:, 1:]
    border &= ~goal
    if not border.any():
        return float(region_map.region_heights[region_map.goal_label])
    return float(region_map.surface_heights()[border].max())


def insertion_depth(region_map: RegionMap) -> float:
    """m: the nominal depth, or less where the hole's floor is nearer than that + a margin."""
    floor = hole_opening_height(region_map) - float(
        region_map.region_heights[region_map.goal_label]
    )
    return float(min(NOMINAL_DEPTH, floor - DEPTH_MARGIN))


def insertion_for(
    region_map: RegionMap,
    hole_robot,
    map_rotation: np.ndarray,
    base_height: float,
    max_force: float = DEFAULT_MAX_FORCE,
    time_limit: float = DEFAULT_TIME_LIMIT,
) -> InsertRequest:
    """The insertion goal at a reported hole: its position across the map normal, the hole
    opening's height along it (from the map and the base height), the map's approach axis."""
    R = np.asarray(map_rotation, dtype=float).reshape(3, 3)
    n = R[:, 2]  # map z (out of the object) in the robot frame
    p = np.asarray(hole_robot, dtype=float).reshape(3)
    entry = p - n * (p @ n) + n * (float(base_height) + hole_opening_height(region_map))
    depth = insertion_depth(region_map)
    if not math.isfinite(depth) or depth <= 0:
        raise ValueError(f"map {region_map.name!r}: the hole is too shallow to insert into")
    return check_insert(entry, -n, depth, max_force, time_limit)
