"""Hypotheses over the first-touch cell AND the object's yaw (unknown orientation).

The paper needs the map's orientation (its rotation R); it names unknown orientation as
future work. We add a yaw about the map normal, unknown within [yaw_min, yaw_max], as
``yaw_bins`` discrete hypotheses. Each yaw bin gets the felt map rotated by that yaw, by
nearest-neighbour resampling, on one common canvas in the NOMINAL map frame (the frame the
method commands displacements in). Then a hypothesis is (yaw bin y, canvas cell q): "the
object is yawed by yaw_y and the first touch landed at q", and a touch at displacement d
lands at q + d in bin y's map, exactly like the known-yaw case in every bin.

Every bin is rotated about the goal centroid g, so the hole of hypothesis (y, q) is at
g - q relative to the first touch whatever the yaw: the estimate of the hole never needs the
yaw, and the hole belief is the sum of the bins.

Rotational symmetry: two yaws whose rotated maps agree up to resampling jitter (one cell)
predict the same outcome for every touch and the same hole, so they cannot and need not be
told apart. Such bins are merged into one class (one representative map, the prior is the
mean of the members' priors; which bins are equivalent: ``yaw_symmetry``); a round socket
with a centred hole collapses to a single bin. The yaw is reported when the surviving belief
sits in one class of one yaw.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from touch_localizer.methods.infogain.shifted_labels import PaddedLabels
from touch_localizer.methods.infogain.yaw_symmetry import symmetry_classes


def _rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


@dataclass
class HypothesisStack:
    """Rotated felt maps of the yaw classes on a common canvas.

    labels: (Y, H, W) int16, felt labels of each yaw class's representative on the canvas.
    prior: (Y, H, W) float64, where the first touch can be (the rotated search area), the
        mean of the member bins' indicator (so merged classes keep their prior weight).
    yaws: (Y,) rad, each class's representative yaw.
    class_yaws: list of Y arrays: all yaw bins merged into each class.
    origin: (2,) m, map-frame (x, y) of canvas cell [0, 0]'s centre; resolution: m/cell.
    goal_xy: (2,) m the pivot (goal centroid); goal_rc: (2,) its (row, col) on the canvas.
    """

    labels: np.ndarray
    prior: np.ndarray
    yaws: np.ndarray
    class_yaws: list
    origin: np.ndarray
    resolution: float
    goal_xy: np.ndarray
    goal_rc: np.ndarray
    outside_label: int
    goal_label: int
    n_labels: int
    bin_scale: np.ndarray = None
    bin_class: np.ndarray = None
    heights: np.ndarray = None  # (Y, H, W) float32 felt heights (unknown base height only)
    outside_height: float = 0.0
    # built on first use, kept with the stack (shared by the trials of a benchmark)
    _padded: PaddedLabels | None = field(default=None, init=False, repr=False, compare=False)
    _first: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        Y = self.labels.shape[0]
        if self.bin_scale is None:
            self.bin_scale = np.ones(Y)
        if self.bin_class is None:
            self.bin_class = np.arange(Y)

    def padded_labels(self) -> PaddedLabels | None:
        """The labels padded for gathers at shifted hypotheses (``shifted_labels``), built
        once; None when the stack is too large for them."""
        if self._padded is None and PaddedLabels.fits(self.labels.shape, self.n_labels):
            self._padded = PaddedLabels(self.labels, self.outside_label)
        return self._padded

    def first_touch_prior(self, label: int | None) -> tuple:
        """(support, mass, total): the prior's nonzero hypotheses given a first touch on
        ``label`` (None: any face; a tuple: any of these labels), their prior mass (an
        array, or one number when equal) and the sum of the prior times the label's
        indicator over the whole stack (summed
        as that array is, so a belief normalised by it has the same floats). Cached per
        label: the first touch of every trial asks for one of a few. Only stacks that get
        padded planes keep them (a 360-bin stack's supports would take GBs)."""
        if label in self._first:
            return self._first[label]
        keep = PaddedLabels.fits(self.labels.shape, self.n_labels)
        ones = self._unit_prior() if keep else None
        if ones is not None:
            # a prior of ones and zeros (every yaw class one bin): each hypothesis's mass is 1
            # and their sum is their count, exactly (sums of ones are exact below 2^53): no
            # float pass over the stack
            support = np.flatnonzero(ones & self._has_label(label))
            first = support, np.ones(0) if support.size == 0 else np.float64(1.0)
            first += (np.float64(support.size),)
        else:
            b = self.prior if label is None else self.prior * self._has_label(label)
            support = np.flatnonzero(b.reshape(-1) > 0)
            mass = b.reshape(-1)[support]
            if mass.size and np.all(mass == mass[0]):
                mass = mass[0]
            first = support, mass, b.sum()
        if keep:
            self._first[label] = first
        return first

    def _has_label(self, label) -> np.ndarray | bool:
        """(Y, H, W) bool: the hypotheses on ``label`` (a tuple: on one of these labels, a
        reading that several give, ``shared_goal``; None: True, any face)."""
        if label is None:
            return True
        if isinstance(label, tuple):
            return np.isin(self.labels, label)
        return self.labels == label

    def _unit_prior(self) -> np.ndarray | None:
        """(Y, H, W) bool where the prior is 1, when it is 1 or 0 everywhere, else None
        (made once)."""
        if "unit" not in self._first:
            p = self.prior
            ones = p == 1.0
            self._first["unit"] = ones if np.array_equal(ones, p != 0.0) else None
        return self._first["unit"]

    def first_touch_index(self, label: int | None) -> np.ndarray | None:
        """The padded-plane indices (``padded_labels().index``) of
        ``first_touch_prior(label)``'s support, cached likewise; None without padded planes."""
        padded = self.padded_labels()
        if padded is None:
            return None
        key = ("index", label)
        if key not in self._first:
            self._first[key] = padded.index(self.first_touch_prior(label)[0])
        return self._first[key]

    @property
    def shape(self) -> tuple:
        return self.labels.shape

    @property
    def edge_label(self) -> int:
        """The stack's label for a felt height matching no region (the felt map's EDGE)."""
        return self.n_labels - 1

    @property
    def yaw_observable(self) -> bool:
        """False when every yaw of the range is equivalent (a symmetric map)."""
        return len(self.class_yaws) > 1

    def disp_to_cells(self, d_xy: np.ndarray) -> np.ndarray:
        """(..., 2) displacement m (x, y) -> (..., 2) cells (row, col), float."""
        d = np.asarray(d_xy, float)
        return np.stack([d[..., 1], d[..., 0]], axis=-1) / self.resolution

    def cells_to_disp(self, d_rc: np.ndarray) -> np.ndarray:
        """(..., 2) cells (row, col) -> (..., 2) displacement m (x, y)."""
        d = np.asarray(d_rc, float)
        return np.stack([d[..., 1], d[..., 0]], axis=-1) * self.resolution

    def hole_of_cells(self, rc: np.ndarray) -> np.ndarray:
        """(..., 2) first-touch cells (row, col) -> (..., 2) hole relative to the first touch, m."""
        return self.cells_to_disp(self.goal_rc - np.asarray(rc, float))

    def yaw_estimate(self, belief: np.ndarray) -> tuple[float, float]:
        """(yaw, std) rad: the belief-weighted mean yaw of the surviving hypotheses and its
        spread. (NaN, NaN) when the yaw is not observable: some surviving class merges
        several yaws (the map's symmetry makes them equivalent)."""
        mass = np.bincount(
            self.bin_class,
            weights=belief.reshape(belief.shape[0], -1).sum(axis=1),
            minlength=len(self.class_yaws),
        )
        mass = mass / mass.sum()
        alive = np.flatnonzero(mass > 0)
        if any(len(self.class_yaws[k]) > 1 for k in alive):
            return float("nan"), float("nan")
        yaws = np.array([self.class_yaws[k][0] for k in alive])
        w = mass[alive]
        # circular mean (the range may wrap), spread about it
        mean = float(np.arctan2(w @ np.sin(yaws), w @ np.cos(yaws)))
        dev = np.angle(np.exp(1j * (yaws - mean)))
        return mean, float(np.sqrt(w @ dev**2))

    def scale_estimate(self, belief: np.ndarray) -> float:
        """Belief-weighted mean displacement scale (1 without scale hypotheses)."""
        m = belief.reshape(belief.shape[0], -1).sum(axis=1)
        return float(m @ self.bin_scale / m.sum())


def with_scales(stack: HypothesisStack, scales: np.ndarray) -> HypothesisStack:
    """Every bin of ``stack`` times every displacement scale (a systematic error: the robot
    executes s d when d is commanded; the paper's 1.2 x test). Bin b * n + j is bin b at
    scale j; the prior is shared equally."""
    scales = np.asarray(scales, float).reshape(-1)
    if scales.size == 0 or not np.all(np.isfinite(scales)) or np.any(scales <= 0):
        raise ValueError(f"displacement scales must be positive numbers, got {scales}")
    n = scales.size
    return replace(
        stack,
        labels=np.repeat(stack.labels, n, axis=0),
        prior=np.repeat(stack.prior, n, axis=0) / n,
        yaws=np.repeat(stack.yaws, n),
        bin_scale=np.tile(scales, len(stack.labels)) * np.repeat(stack.bin_scale, n),
        bin_class=np.repeat(stack.bin_class, n),
        heights=None if stack.heights is None else np.repeat(stack.heights, n, axis=0),
    )


def bin_yaws(yaw_min: float, yaw_max: float, yaw_bins: int) -> np.ndarray:
    """(yaw_bins,) rad: evenly spaced over [yaw_min, yaw_max] inclusive (one bin: the middle
    of the range; the full circle: no duplicate end)."""
    yaw_bins = int(yaw_bins)
    if yaw_bins < 1:
        raise ValueError(f"yaw_bins must be >= 1, got {yaw_bins}")
    if not (np.isfinite(yaw_min) and np.isfinite(yaw_max)) or yaw_max < yaw_min:
        raise ValueError(f"need finite yaw_min <= yaw_max (rad), got {yaw_min}, {yaw_max}")
    if yaw_max - yaw_min > 2 * np.pi + 1e-9:
        raise ValueError(f"the yaw range may span at most 2 pi, got {yaw_max - yaw_min:.3f} rad")
    if yaw_bins == 1:
        return np.array([0.5 * (yaw_min + yaw_max)])
    if np.isclose(yaw_max - yaw_min, 2 * np.pi):
        return yaw_min + np.arange(yaw_bins) * (2 * np.pi / yaw_bins)
    return np.linspace(yaw_min, yaw_max, yaw_bins)


def build_stack(
    felt_labels: np.ndarray,
    resolution: float,
    origin: np.ndarray,
    goal_xy: np.ndarray,
    outside_label: int,
    goal_label: int,
    n_labels: int,
    yaw_min: float = 0.0,
    yaw_max: float = 0.0,
    yaw_bins: int = 1,
    merge_symmetric: bool = True,
    felt_heights: np.ndarray | None = None,
    outside_height: float = 0.0,
) -> HypothesisStack:
    """Rotate the felt map into every yaw bin (about the goal centroid) and merge equivalents.

    felt_labels: (H, W) felt labels of the map (row = y, col = x; -1 = the felt map's EDGE,
    stored as label ``n_labels`` so the stack has n_labels + 1 labels); n_labels: the map's
    regions; origin: (2,) m of cell [0, 0]; goal_xy: (2,) m the pivot (the goal target).
    Yaw bins: :func:`bin_yaws`.
    """
    yaws = bin_yaws(yaw_min, yaw_max, yaw_bins)
    # the felt map's EDGE (-1, a height matching no region) becomes label n_labels
    felt_labels = np.asarray(felt_labels).astype(np.int16)
    felt_labels = np.where(felt_labels < 0, n_labels, felt_labels).astype(np.int16)
    origin = np.asarray(origin, float)
    g = np.asarray(goal_xy, float)
    if np.allclose(yaws, 0.0):
        lo, labels, class_yaws = origin, felt_labels[None].astype(np.int16), [yaws.copy()]
        prior = np.ones((1, *felt_labels.shape))
        hs = None if felt_heights is None else np.asarray(felt_heights, np.float32)[None]
    else:
        lo, planes, inside, hplanes = _rotated_planes(
            felt_labels, felt_heights, origin, g, resolution, yaws, outside_label, outside_height
        )
        classes = (
            symmetry_classes(planes, outside_label)
            if merge_symmetric
            else [[b] for b in range(len(yaws))]
        )
        reps = [m[len(m) // 2] if _is_contiguous(m) else m[0] for m in classes]
        labels, yaws, class_yaws = planes[reps], yaws[reps], [yaws[m] for m in classes]
        prior = np.stack([inside[m].mean(axis=0) for m in classes])
        hs = None if hplanes is None else hplanes[reps]
    goal_rc = np.array([(g[1] - lo[1]) / resolution, (g[0] - lo[0]) / resolution])
    return HypothesisStack(
        labels,
        prior,
        yaws,
        class_yaws,
        lo,
        float(resolution),
        g,
        goal_rc,
        int(outside_label),
        int(goal_label),
        int(n_labels) + 1,
        heights=hs,
        outside_height=float(outside_height),
    )


def _rotated_planes(felt_labels, felt_heights, origin, g, resolution, yaws, outside, out_h):
    """(canvas origin (2,), labels (Y, Hc, Wc), inside (Y, Hc, Wc) bool, felt heights or None):
    the map rotated about g by every yaw, nearest-neighbour, on the bounding box of the grid
    and of its rotations."""
    H, W = felt_labels.shape
    corners = (
        origin + np.array([[0, 0], [W - 1, 0], [0, H - 1], [W - 1, H - 1]], float) * resolution
    )
    pts = np.concatenate([corners] + [g + (corners - g) @ _rot(t).T for t in yaws])
    lo = origin + np.floor((pts.min(axis=0) - origin) / resolution) * resolution
    hi = origin + np.ceil((pts.max(axis=0) - origin) / resolution) * resolution
    Wc = int(round((hi[0] - lo[0]) / resolution)) + 1
    Hc = int(round((hi[1] - lo[1]) / resolution)) + 1
    xs = lo[0] + np.arange(Wc) * resolution
    ys = lo[1] + np.arange(Hc) * resolution
    X, Y = np.meshgrid(xs - g[0], ys - g[1])  # (Hc, Wc)
    planes = np.empty((len(yaws), Hc, Wc), np.int16)
    inside = np.empty((len(yaws), Hc, Wc), bool)
    heights = None if felt_heights is None else np.empty((len(yaws), Hc, Wc), np.float32)
    for b, t in enumerate(yaws):  # loop over yaw bins; each bin is one array resample
        c, s = np.cos(t), np.sin(t)
        # preimage of canvas point p in the unrotated map: g + R(-t) (p - g)
        col = np.rint((g[0] + c * X + s * Y - origin[0]) / resolution).astype(np.int64)
        row = np.rint((g[1] - s * X + c * Y - origin[1]) / resolution).astype(np.int64)
        planes[b], inside[b] = _nearest(felt_labels, row, col, outside)
        if heights is not None:
            heights[b] = _nearest(felt_heights, row, col, out_h)[0]
    return lo, planes, inside, heights


def _nearest(plane: np.ndarray, row: np.ndarray, col: np.ndarray, fill) -> tuple:
    """(values, inside): ``plane`` at the integer cells (row, col), ``fill`` off the plane."""
    H, W = plane.shape
    ok = (row >= 0) & (row < H) & (col >= 0) & (col < W)
    return np.where(ok, plane[np.clip(row, 0, H - 1), np.clip(col, 0, W - 1)], fill), ok


def _is_contiguous(members: list) -> bool:
    return len(members) == 0 or members[-1] - members[0] == len(members) - 1


# ---------------------------------------------------------------------- yawed objects
def yaw_point(p_xy: np.ndarray, yaw: float, pivot_xy: np.ndarray) -> np.ndarray:
    """(..., 2) object-frame points -> nominal-frame points of the object yawed by ``yaw``
    about ``pivot_xy`` (m)."""
    p = np.asarray(p_xy, float)
    g = np.asarray(pivot_xy, float)
    return g + (p - g) @ _rot(yaw).T


def yawed_map(region_map, yaw: float, pivot_xy: np.ndarray | None = None, pad: float | None = None):
    """A copy of ``region_map`` whose object is yawed by ``yaw`` (rad) about ``pivot_xy``
    (default: the goal centroid), in the nominal map frame, by nearest-neighbour resampling
    of the bare labels; the grid grows by ``pad`` m per side (default: enough to hold the
    rotated grid) so no part of the object is cut off. For oracles and tests: the truth
    of a yawed trial (the first touch: :func:`yaw_point` of the object-frame draw)."""
    m = region_map
    g = m.goal_centroid() if pivot_xy is None else np.asarray(pivot_xy, float)
    H, W = m.shape
    res = m.resolution
    if pad is None:
        corners = m.origin + np.array([[0, 0], [W - 1, 0], [0, H - 1], [W - 1, H - 1]], float) * res
        rc = yaw_point(corners, yaw, g)
        lo = np.minimum(rc.min(axis=0), corners.min(axis=0))
        hi = np.maximum(rc.max(axis=0), corners.max(axis=0))
        pad_cells = (
            int(
                np.ceil(
                    max((corners.min(axis=0) - lo).max(), (hi - corners.max(axis=0)).max()) / res
                )
            )
            + 1
        )
    else:
        pad_cells = int(np.ceil(pad / res))
    origin = m.origin - pad_cells * res
    Hn, Wn = H + 2 * pad_cells, W + 2 * pad_cells
    xs = origin[0] + np.arange(Wn) * res
    ys = origin[1] + np.arange(Hn) * res
    X, Y = np.meshgrid(xs, ys)
    pre = yaw_point(np.stack([X, Y], axis=-1), -yaw, g)  # object-frame preimage
    col = np.rint((pre[..., 0] - m.origin[0]) / res).astype(np.int64)
    row = np.rint((pre[..., 1] - m.origin[1]) / res).astype(np.int64)
    labels = _nearest(m.labels, row, col, m.outside_label)[0]
    return replace(
        m,
        name=f"{m.name}@yaw{np.degrees(yaw):+.1f}",
        labels=labels.astype(m.labels.dtype),
        resolution=res,
        origin=origin,
    )
