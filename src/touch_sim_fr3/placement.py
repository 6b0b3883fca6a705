"""Where the object is: the trial draw shared with the oracle benchmark, and ground truth.

docs/ARCHITECTURE.md "Trials": the sim is told where the localizer's first touch will go
(the initial guess, robot frame), draws the map point p0 that this touch lands on with
``touch_localizer.core.trials.draw_first_touch`` and places the object so that the guess lands on
p0. The localizer never learns the placement; the sim publishes it as ground truth.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.insertion import hole_opening_height
from touch_localizer.core.trials import draw_first_touch
from touch_sim_fr3.scene import Placement


def place_for_trial(
    region_map,
    guess: np.ndarray,
    map_rotation: np.ndarray,
    base_height: float,
    yaw: float,
    rng: np.random.Generator,
    initial_error: float | None = None,
) -> tuple[Placement, np.ndarray]:
    """Placement such that the guess (robot frame) lies over map point p0 (drawn with ``rng``).

    base_height: coordinate of the map's height datum along the map normal, robot frame.
    Returns (placement, p0 (2,) m map frame).
    """
    guess = np.asarray(guess, dtype=float).reshape(3)
    if not np.all(np.isfinite(guess)) or not np.isfinite(base_height) or not np.isfinite(yaw):
        raise ValueError("guess, base_height and yaw must be finite")
    p0 = draw_first_touch(region_map, rng, initial_error)
    return placement_from_p0(p0, guess, map_rotation, base_height, yaw), p0


def placement_from_p0(
    p0: np.ndarray, guess: np.ndarray, map_rotation: np.ndarray, base_height: float, yaw: float
) -> Placement:
    """t = guess - R [p0, 0], then its component along the normal set to base_height."""
    R_map = np.asarray(map_rotation, dtype=float)
    tmp = Placement(map_rotation=R_map, yaw=float(yaw), translation=np.zeros(3))
    n = tmp.normal
    t = np.asarray(guess, dtype=float) - tmp.rotation @ np.array([p0[0], p0[1], 0.0])
    t = t - n * (t @ n) + n * float(base_height)
    return Placement(map_rotation=R_map, yaw=float(yaw), translation=t)


def hole_opening_map(region_map) -> np.ndarray:
    """(3,) map frame: goal centroid at the height of the goal's top edge (the highest bare
    height among the cells bordering the goal region, ``core.insertion.hole_opening_height``)."""
    c = region_map.goal_centroid()
    return np.array([c[0], c[1], hole_opening_height(region_map)])
