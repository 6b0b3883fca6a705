"""Where the first touch of a trial lands (shared by the oracle benchmark and the sim).

docs/ARCHITECTURE.md, "Trials": the unknown of a localization run is the map-frame position
p0 of the first touch on the object (paper, Section 2). A trial draws it here, so the oracle
benchmark (``touch-bench``) and the physics sim (``touch-sim-bench``) test the same cases
for the same seed.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.region_map import RegionMap


def draw_first_touch(
    region_map: RegionMap, rng: np.random.Generator, initial_error: float | None = None
) -> np.ndarray:
    """Draw the true map-frame position of the first touch, (2,) m.

    Args:
        region_map: the map; its grid is the search area (the paper's 4 x 4 cm).
        rng: the trial's random generator (consumes exactly two uniform draws).
        initial_error: None -> uniform over the grid (cell edges included); otherwise the
            half-width in m of a square around the goal centroid, clipped to the grid.
    """
    xmin, xmax, ymin, ymax = region_map.extent()
    u = rng.random(2)
    if initial_error is None:
        lo = np.array([xmin, ymin])
        hi = np.array([xmax, ymax])
    else:
        e = float(initial_error)
        if not (np.isfinite(e) and e > 0):
            raise ValueError(f"initial_error must be a positive distance in m, got {initial_error}")
        g = region_map.goal_centroid()
        lo = np.maximum(g - e, [xmin, ymin])
        hi = np.minimum(g + e, [xmax, ymax])
    # Stay a hair inside the far edges so the point's nearest cell is inside the grid.
    eps = 1e-9 * region_map.resolution
    return lo + u * (hi - lo - eps)
