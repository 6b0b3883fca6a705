"""What a spherical probe tip feels: the bare map dilated by the tip, and its labels.

A tip of radius r whose centre is above (x, y) stops where the sphere first meets the
surface; its lowest point (what the robot reports, see touch_msgs/Contact) is then at
``max over the disk |q - (x, y)| <= r of h(q) + sqrt(r^2 - |q - (x, y)|^2) - r``
(grey-scale dilation with a spherical structuring element). Region borders therefore move by
up to r, holes shrink by r and faces narrower than the tip vanish (maps/README.md, "felt" map).

Every felt height is classified into the region whose height is within the map's
``height_tolerance``; heights that match none (the tip resting on an edge) get the label
:data:`EDGE`. The methods reason with these felt labels: a hypothesis is a cell p of the map
(where the first touch landed, paper Sec. 3.1), and a touch displaced by d from the first
touch is predicted to read ``felt.labels[p + d]``, or the outside region off the grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from touch_localizer.core.map_error import MapError

#: Label of a felt height that matches no region (the tip on an edge between faces).
EDGE = -1


@dataclass(eq=False)
class FeltMap:
    """Felt heights and labels of a :class:`RegionMap` for its tip radius.

    Attributes:
        region_map: the bare map.
        heights: (H, W) m, felt height (lowest point of the tip) for a tip above each cell.
        labels: (H, W) int16, region label of ``heights`` or :data:`EDGE`.
    """

    region_map: object
    heights: np.ndarray
    labels: np.ndarray

    @classmethod
    def from_region_map(cls, m) -> FeltMap:
        heights = felt_heights(
            m.surface_heights(),
            m.resolution,
            m.tip_radius,
            float(m.region_heights[m.outside_label]),
        )
        labels = classify_heights(heights, m.region_heights, m.height_tolerance)
        if not np.any(labels == m.goal_label):
            raise MapError(
                f"map '{m.name}': the goal region '{m.region_names[m.goal_label]}' "
                f"vanishes for a tip of radius {m.tip_radius} m (the tip cannot "
                "reach its bottom)"
            )
        return cls(region_map=m, heights=heights, labels=labels.astype(np.int16))

    # -------------------------------------------------------------- basics
    @property
    def shape(self):
        return self.labels.shape

    @property
    def goal_label(self) -> int:
        return self.region_map.goal_label

    @property
    def outside_label(self) -> int:
        return self.region_map.outside_label

    @property
    def resolution(self) -> float:
        return self.region_map.resolution

    def classify(self, height) -> int:
        """Region label of one measured height (m, map datum), :data:`EDGE` if none matches.

        ``None`` (no contact within the travel) reads as the lowest region: the tip went
        deeper than every face (into a through hole, or past the part's edge).
        Raises ValueError for NaN or infinite heights.
        """
        m = self.region_map
        if height is None:
            return int(np.argmin(m.region_heights))
        h = float(height)
        if not np.isfinite(h):
            raise ValueError(f"contact height must be a finite number of metres, got {height}")
        return int(classify_heights(np.array([h]), m.region_heights, m.height_tolerance)[0])

    def label_name(self, label: int) -> str:
        return "inconsistent" if label == EDGE else self.region_map.region_names[label]

    # -------------------------------------------------------------- predictions
    def labels_at_cells(self, ij) -> np.ndarray:
        """(..., 2) int [row, col] -> (...) felt labels; cells off the grid read outside."""
        ij = np.asarray(ij, dtype=np.int64)
        h, w = self.shape
        ok = (ij[..., 0] >= 0) & (ij[..., 0] < h) & (ij[..., 1] >= 0) & (ij[..., 1] < w)
        out = np.full(ij.shape[:-1], self.outside_label, dtype=np.int16)
        out[ok] = self.labels[ij[..., 0][ok], ij[..., 1][ok]]
        return out

    def labels_at_xy(self, xy) -> np.ndarray:
        """(..., 2) map-frame [x, y] m -> (...) felt labels at the nearest cells."""
        return self.labels_at_cells(self.region_map.cells_of_xy(xy))

    def heights_at_cells(self, ij) -> np.ndarray:
        """(..., 2) int [row, col] -> (...) felt heights, m (outside height off the grid)."""
        ij = np.asarray(ij, dtype=np.int64)
        h, w = self.shape
        ok = (ij[..., 0] >= 0) & (ij[..., 0] < h) & (ij[..., 1] >= 0) & (ij[..., 1] < w)
        m = self.region_map
        out = np.full(ij.shape[:-1], m.region_heights[m.outside_label], dtype=float)
        out[ok] = self.heights[ij[..., 0][ok], ij[..., 1][ok]]
        return out

    def heights_at_xy(self, xy) -> np.ndarray:
        """(..., 2) map-frame [x, y] m -> (...) felt heights, m (outside height off the grid)."""
        return self.heights_at_cells(self.region_map.cells_of_xy(xy))

    def predict(self, cells, shift) -> np.ndarray:
        """Predicted felt labels for hypotheses ``cells`` and one cell displacement.

        Args:
            cells: (N, 2) int [row, col], hypothesised first-touch cells.
            shift: (2,) int [drow, dcol] or (K, 2) for K displacements at once.
        Returns:
            (N,) int16 labels, or (K, N) for K displacements; off-grid -> outside label.
        """
        cells = np.asarray(cells, dtype=np.int64)
        shift = np.asarray(shift, dtype=np.int64)
        if shift.ndim == 1:
            return self.labels_at_cells(cells + shift)
        return self.labels_at_cells(cells[None, :, :] + shift[:, None, :])

    def shifted_labels(self, shift, window=None) -> np.ndarray:
        """Array A with ``A[p] = felt label at p + shift`` (outside label off the grid).

        The whole-grid form of :meth:`predict`, for per-touch updates of dense masks and
        beliefs: one copy of the label grid, no per-cell Python work. ``window`` =
        (i0, i1, j0, j1) restricts it to rows i0..i1-1 and columns j0..j1-1 (shape of that
        window); default: the whole grid, (H, W).
        """
        return _shifted(self.labels, shift, window, self.outside_label)

    def shifted_heights(self, shift, window=None) -> np.ndarray:
        """Like :meth:`shifted_labels` for the felt heights (outside height off the grid)."""
        m = self.region_map
        return _shifted(self.heights, shift, window, float(m.region_heights[m.outside_label]))

    # -------------------------------------------------------------- goal
    def goal_mask(self) -> np.ndarray:
        return self.labels == self.goal_label

    def goal_target_cell(self) -> np.ndarray:
        """(2,) [row, col]: the felt goal cell nearest the felt goal's centroid (paper's p_g).

        Using a goal cell (not the bare centroid, which may lie off a ring-shaped goal) makes
        the touch aimed by the estimate p_e land in the goal if p_e is the truth, which is
        what guarantees Algorithm 1's strict shrinking (paper, Appendix).
        """
        if getattr(self, "_goal_cell", None) is None:
            ij = np.argwhere(self.goal_mask())
            c = ij.mean(axis=0)
            self._goal_cell = ij[np.argmin(((ij - c) ** 2).sum(axis=1))]
            self._goal_cell.flags.writeable = False
        return self._goal_cell

    def goal_area(self) -> float:
        """m^2 of the felt goal region."""
        if getattr(self, "_goal_area", None) is None:
            self._goal_area = float(self.goal_mask().sum()) * self.resolution**2
        return self._goal_area

    def n_outcomes(self) -> int:
        """Distinct touch outcomes: the regions that occur in the felt map (+ outside)."""
        lab = set(np.unique(self.labels).tolist()) | {self.outside_label}
        lab.discard(EDGE)
        return len(lab)


def _shifted(grid: np.ndarray, shift, window, fill) -> np.ndarray:
    """``out[p] = grid[p + shift]`` for p in ``window`` (i0, i1, j0, j1); ``fill`` off the grid."""
    h, w = grid.shape
    i0, i1, j0, j1 = (0, h, 0, w) if window is None else window
    di, dj = (int(v) for v in shift)
    out = np.full((i1 - i0, j1 - j0), fill, dtype=grid.dtype)
    # rows r in [i0, i1) with 0 <= r + di < h, likewise columns
    r0, r1 = max(i0, -di), min(i1, h - di)
    c0, c1 = max(j0, -dj), min(j1, w - dj)
    if r1 > r0 and c1 > c0:
        out[r0 - i0 : r1 - i0, c0 - j0 : c1 - j0] = grid[r0 + di : r1 + di, c0 + dj : c1 + dj]
    return out


def felt_heights(
    surface: np.ndarray, resolution: float, tip_radius: float, outside_height: float
) -> np.ndarray:
    """Dilate a (H, W) bare height grid by a spherical tip; off-grid reads ``outside_height``.

    The surface is piecewise flat, so the max over the tip's disk of
    ``h(q) + sqrt(r^2 - rho^2) - r`` is, for every height level z, attained at the nearest
    cell of that level: felt(x) = max_z [z + sqrt(r^2 - d_z(x)^2) - r] over the levels with
    d_z(x) <= r, d_z the Euclidean distance transform to the level's cells. That is exact on
    the grid and costs one EDT per level (a brute-force disk dilation costs (r / cell)^2 per
    cell: 22 000 for the 4.25 mm probe tip at 0.1 mm).
    """
    surface = np.asarray(surface, dtype=float)
    r = tip_radius / resolution  # tip radius in cells
    n = int(np.floor(r))
    if n < 1:
        return surface.copy()
    # pad with the outside surface so that the tip feels it beyond the grid edge
    padded = np.pad(surface, n, mode="constant", constant_values=outside_height)
    felt = np.full(padded.shape, -np.inf)
    for z in np.unique(padded):
        d = ndimage.distance_transform_edt(padded != z)  # cells
        ok = d <= r
        cand = z + (np.sqrt(np.maximum(r * r - d * d, 0.0)) - r) * resolution
        felt = np.where(ok & (cand > felt), cand, felt)
    return felt[n:-n, n:-n]


def classify_heights(
    heights: np.ndarray, region_heights: np.ndarray, tolerance: float
) -> np.ndarray:
    """Label of the nearest region height for every height, :data:`EDGE` beyond tolerance.

    The one height classifier: the felt map's labels, a touch's label (``FeltMap.classify``)
    and the infogain outcome classes (``methods.infogain.outcomes``) all use it. With equal
    distances to two levels the lower level wins.
    """
    rh = np.asarray(region_heights, dtype=float)
    order = np.argsort(rh)
    srt = rh[order]
    h = np.asarray(heights, dtype=float)
    k = np.clip(np.searchsorted(srt, h), 1, len(srt) - 1)
    lo, hi = srt[k - 1], srt[k]
    nearest = np.where(np.abs(h - lo) <= np.abs(hi - h), k - 1, k)
    lab = order[nearest].astype(np.int64)
    lab[np.abs(h - srt[nearest]) > tolerance] = EDGE
    return lab


def rises_agree(predicted, measured, tolerance: float) -> np.ndarray:
    """Whether predicted height differences match a measured one (the unknown base height
    test of Algorithm 2, paper Sec. 3.2): ``|predicted - measured| <= tolerance``, elementwise.
    """
    return np.abs(np.asarray(predicted) - measured) <= tolerance
