"""The object's bare surface as a height grid, and its collision boxes.

MuJoCo collides meshes as their convex hulls, which would fill a socket's hole. We build the
object from the map itself instead: each run of equal height cells becomes one box, and runs
that repeat on consecutive rows are merged into one rectangle (sim-facts: exact face heights
at 0.1 mm, 1-4 contacts, faster than a heightfield). Map frame: x = column, y = row, heights
along the map normal z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceGrid:
    """Bare heights of an object on a regular grid (map frame, metres).

    heights: (H, W) float, row = y index, col = x index.
    origin: (2,) map-frame x, y of the CENTRE of cell [0, 0].
    outside_height: height of the surface surrounding the grid (the map's outside region).
    """

    heights: np.ndarray
    resolution: float
    origin: np.ndarray
    outside_height: float
    name: str = "object"

    def __post_init__(self) -> None:
        h = np.asarray(self.heights, dtype=float)
        if h.ndim != 2 or h.size == 0:
            raise ValueError(f"heights must be a non-empty 2-D array, got shape {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("heights contain NaN or inf")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be > 0, got {self.resolution!r}")
        origin = np.asarray(self.origin, dtype=float).reshape(-1)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin must be 2 finite numbers, got {self.origin!r}")
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "origin", origin)

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the cell edges, map frame."""
        h, w = self.heights.shape
        half = self.resolution / 2
        return (
            self.origin[0] - half,
            self.origin[0] + (w - 0.5) * self.resolution,
            self.origin[1] - half,
            self.origin[1] + (h - 0.5) * self.resolution,
        )

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bare height under map-frame points (N, 2); outside the grid: outside_height."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        ij = np.floor((xy - self.origin) / self.resolution + 0.5).astype(int)
        h, w = self.heights.shape
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
        out = np.full(len(xy), float(self.outside_height))
        out[inside] = self.heights[ij[inside, 1], ij[inside, 0]]
        return out


@dataclass(frozen=True)
class Boxes:
    """Axis-aligned boxes in the map frame: centre x, y; half sizes x, y; top height."""

    center: np.ndarray  # (N, 2)
    half: np.ndarray  # (N, 2)
    top: np.ndarray  # (N,)


def _row_runs(row: np.ndarray) -> list[tuple[int, int, float]]:
    """Runs of equal values in one row as (start col, end col exclusive, value)."""
    change = np.flatnonzero(np.diff(row) != 0) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [len(row)]))
    return list(zip(starts.tolist(), ends.tolist(), row[starts].tolist(), strict=False))


def merge_boxes(grid: SurfaceGrid) -> Boxes:
    """Rectangles of equal height covering the grid: run-length per row, merged over rows.

    Loops run over runs (a few per row), not over cells.
    """
    heights = grid.heights
    open_rects: dict[tuple[int, int, float], int] = {}  # run -> first row
    rects: list[tuple[int, int, int, int, float]] = []  # c0, c1, r0, r1 (exclusive), h
    for r in range(heights.shape[0]):
        runs = set(_row_runs(heights[r]))
        for key in list(open_rects):
            if key not in runs:
                rects.append((key[0], key[1], open_rects.pop(key), r, key[2]))
        for key in runs:
            open_rects.setdefault(key, r)
    for key, r0 in open_rects.items():
        rects.append((key[0], key[1], r0, heights.shape[0], key[2]))
    arr = np.array(rects, dtype=float).reshape(-1, 5)
    res = grid.resolution
    x0 = grid.origin[0] - res / 2
    y0 = grid.origin[1] - res / 2
    center = np.stack(
        [x0 + (arr[:, 0] + arr[:, 1]) * res / 2, y0 + (arr[:, 2] + arr[:, 3]) * res / 2], axis=1
    )
    half = np.stack([(arr[:, 1] - arr[:, 0]) * res / 2, (arr[:, 3] - arr[:, 2]) * res / 2], axis=1)
    return Boxes(center=center, half=half, top=arr[:, 4].copy())


def step_test_grid(resolution: float = 0.0001) -> SurfaceGrid:
    """A small test object without a map file: 2 x 2 cm panel at 0, a 10 x 10 mm block 6 mm
    high in its middle with a 3.5 mm round hole 4 mm deep (bottom at 2 mm)."""
    n = int(round(0.02 / resolution))
    c = (np.arange(n) - (n - 1) / 2) * resolution
    x, y = np.meshgrid(c, c)
    h = np.zeros((n, n))
    h[(np.abs(x) <= 0.005) & (np.abs(y) <= 0.005)] = 0.006
    h[np.hypot(x, y) <= 0.00175] = 0.002
    return SurfaceGrid(
        heights=h,
        resolution=resolution,
        origin=np.array([c[0], c[0]]),
        outside_height=0.0,
        name="step_test",
    )


def grid_from_map(region_map) -> SurfaceGrid:
    """The BARE surface of a ``touch_localizer.core.region_map.RegionMap`` (no tip dilation: the
    physics of the spherical tip does that)."""
    return SurfaceGrid(
        heights=region_map.surface_heights(),
        resolution=region_map.resolution,
        origin=np.asarray(region_map.origin, dtype=float),
        outside_height=float(region_map.region_heights[region_map.outside_label]),
        name=region_map.name,
    )
