"""A touch oracle: simulated touches without physics, for fast Monte Carlo trials.

The oracle knows the true map-frame position p0 of the first touch (``trials.draw_first_touch``)
and answers a touch displaced by d from it with the felt height at ``p0 + d``.
Error knobs, all off by default:

- ``displacement_scale``: the robot moves ``scale * d`` while the method assumes d (the
  paper's 1.2 x test, Sec. 4.1);
- ``position_noise``: Gaussian lateral noise (m, per axis) on every executed position;
- ``height_noise``: Gaussian noise (m) on every reported height;
- ``true_map``: the map the oracle answers from (e.g. :func:`perturbed_map`), while the method
  reasons with the nominal one;
- ``base_offset``: added to every height (Algorithm 2 tests: the method does not know it).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage

from touch_localizer.core.region_map import RegionMap
from touch_localizer.methods.base import SWEEP, TouchOutcome, TouchRequest


class TouchOracle:
    """Answers :class:`TouchRequest` s for one trial.

    Attributes after each request: ``in_goal`` (the last touch truly entered the felt goal:
    the component of the goal's height class at the goal, ``FeltMap.goal_mask``),
    ``goal_distance`` (m from the last touch point to that component, 0 inside it),
    ``path_length`` (m of lateral motion so far: straight moves between touches, plus the
    swept path up to a drop), ``executed`` (list of (M, 2) true positions per request).
    """

    def __init__(
        self,
        true_map: RegionMap,
        p0,
        *,
        rng: np.random.Generator | None = None,
        displacement_scale: float = 1.0,
        position_noise: float = 0.0,
        height_noise: float = 0.0,
        base_offset: float = 0.0,
        sample_spacing: float | None = None,
    ):
        for k, v in (
            ("displacement_scale", displacement_scale),
            ("position_noise", position_noise),
            ("height_noise", height_noise),
        ):
            if not np.isfinite(v) or v < 0 or (k == "displacement_scale" and v == 0):
                raise ValueError(
                    f"{k} must be {'> 0' if k == 'displacement_scale' else '>= 0'}, got {v}"
                )
        self.map = true_map
        self.felt = true_map.felt()
        self.p0 = np.asarray(p0, dtype=float).reshape(2)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.scale = float(displacement_scale)
        self.position_noise = float(position_noise)
        self.height_noise = float(height_noise)
        self.base_offset = float(base_offset)
        self.sample_spacing = float(sample_spacing or 2 * true_map.resolution)
        self.in_goal = False
        self.goal_distance = float("inf")
        self.path_length = 0.0
        self.executed: list[np.ndarray] = []
        self._here = self.p0.copy()

    def true_position(self, d) -> np.ndarray:
        """Where a commanded displacement d (..., 2) actually goes, m, map frame."""
        d = np.asarray(d, dtype=float)
        p = self.p0 + self.scale * d
        if self.position_noise:
            p = p + self.rng.normal(0.0, self.position_noise, size=p.shape)
        return p

    def _heights(self, p) -> np.ndarray:
        h = self.felt.heights_at_xy(p) + self.base_offset
        if self.height_noise:
            h = h + self.rng.normal(0.0, self.height_noise, size=h.shape)
        return h

    def execute(self, request: TouchRequest) -> TouchOutcome:
        if request.kind == SWEEP:
            return self._sweep(request)
        p = self.true_position(request.point)
        self.path_length += float(np.hypot(*(p - self._here)))
        self._here = p
        self.executed.append(p[None, :])
        self._landed(p)
        return TouchOutcome(height=float(self._heights(p)))

    def _sweep(self, request: TouchRequest) -> TouchOutcome:
        cmd = resample_path(request.points, self.sample_spacing)
        true = self.true_position(cmd)
        hit = np.flatnonzero(self.felt.goal_at_cells(self.map.cells_of_xy(true)))
        dropped = hit.size > 0
        n = int(hit[0]) + 1 if dropped else len(cmd)
        cmd, true = cmd[:n], true[:n]
        hs = self._heights(true)
        self.path_length += float(np.hypot(*(true[0] - self._here)))
        self.path_length += float(np.sum(np.hypot(*np.diff(true, axis=0).T)))
        self._here = true[-1]
        self.executed.append(true)
        self._landed(true[-1])
        return TouchOutcome(height=float(hs[-1]), points=cmd, heights=hs, dropped=dropped)

    def _landed(self, p) -> None:
        """Where the last touch (or the sweep's last sample) truly is relative to the goal."""
        self.goal_distance = float(self.felt.goal_distance_at_xy(p))
        self.in_goal = self.goal_distance == 0.0


def resample_path(points: np.ndarray, spacing: float) -> np.ndarray:
    """Points every ``spacing`` m of arc length along a polyline (both ends included)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 1:
        return pts.copy()
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        return pts[:1].copy()
    q = np.append(np.arange(0.0, s[-1], spacing), s[-1])
    return np.stack([np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])], axis=1)


def perturbed_map(
    m: RegionMap, rng: np.random.Generator, *, edge_cells: int = 0, height_sigma: float = 0.0
) -> RegionMap:
    """A copy of ``m`` with map errors, for an oracle that disagrees with the method's map.

    Each region except the outside grows or shrinks (random sign) by up to ``edge_cells``
    cells, and each region height moves by N(0, height_sigma) m (clipped to half the
    tolerance gap so the map stays valid).
    """
    labels = m.labels.astype(np.int64)
    for lab in rng.permutation(m.n_regions):
        if lab == m.outside_label or edge_cells <= 0:
            continue
        k = int(rng.integers(1, edge_cells + 1))
        region = labels == lab
        if rng.random() < 0.5:
            grown = ndimage.binary_dilation(region, iterations=k)
            # do not let a face swallow the goal completely
            labels[grown & (labels != m.goal_label)] = lab
        else:
            shrunk = ndimage.binary_erosion(region, iterations=k)
            if lab == m.goal_label and not shrunk.any():
                continue
            rim = region & ~shrunk
            # the rim takes the label of the surrounding region (nearest other label)
            other = np.where(region, -1, labels)
            _, (ii, jj) = ndimage.distance_transform_edt(other < 0, return_indices=True)
            labels[rim] = other[ii[rim], jj[rim]]
    heights = m.region_heights.copy()
    if height_sigma > 0:
        heights += np.clip(
            rng.normal(0.0, height_sigma, size=heights.shape),
            -0.5 * m.height_tolerance,
            0.5 * m.height_tolerance,
        )
    # a copy with these fields changed (the felt-map cache starts empty, the checks run again)
    return dataclasses.replace(
        m, name=f"{m.name}~perturbed", labels=labels.astype(m.labels.dtype), region_heights=heights
    )
