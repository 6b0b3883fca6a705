"""Decision-region stopping: stop exploring once one touch is sure to land in the hole.

The paper stops only when a touch happens to land in the hole. But the search can stop
deciding earlier: as soon as every remaining hypothesis (probabilistic: at least 1 - eps of
the belief) puts the hole at the same place within the insertion tolerance, go there
(decision-region determination; Javdani et al. 2014). The touch that goes there counts.

Hypothesis q (first touch at cell q of yaw bin y) puts the hole at g - q relative to the
first touch (yaw bins are rotated about the goal centroid g, so the hole does not depend on
y). Touching at displacement d succeeds under q when q + d lies in the target region: the
felt goal region, intersected, when a tolerance is given, with the disc of radius
tolerance / 2 about g. So if all survivors pass at d, any two of them put the hole within
``tolerance`` of each other (and within tolerance / 2 of the touched point), and never are
two survivors that disagree by more than the tolerance both accepted.

The check is exact over the whole support of the belief (not a sample), so a sampled
planner can never stop while an unsampled survivor disagrees.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from touch_localizer.core.grid_index import unflatten
from touch_localizer.methods.infogain.scoring import touched_labels


def target_stack(
    labels: np.ndarray,
    goal_label: int,
    goal_rc: np.ndarray,
    resolution: float,
    tolerance: float | None,
) -> np.ndarray:
    """(Y, H, W) uint8: 1 where a touch counts as "at the hole" for the decision.

    labels: (Y, H, W) felt labels; goal_rc: (2,) goal centroid (row, col, cells);
    tolerance: metres (the largest allowed disagreement between survivors) or None for the
    felt goal region alone.
    """
    target = labels == goal_label
    if tolerance is not None:
        if not np.isfinite(tolerance) or tolerance <= 0:
            raise ValueError(
                f"decision tolerance must be a positive number of metres, got {tolerance!r}"
            )
        H, W = labels.shape[1:]
        r = np.arange(H)[:, None] - goal_rc[0]
        c = np.arange(W)[None, :] - goal_rc[1]
        disc = (r * r + c * c) * resolution**2 <= (tolerance / 2.0) ** 2
        target &= disc[None]
    return target.astype(np.uint8)


def goal_mass(
    support: np.ndarray,
    mass: np.ndarray,
    target: np.ndarray,
    disp_cells: np.ndarray,
    scales: np.ndarray | None = None,
    scale_weights: np.ndarray | None = None,
    bin_scale: np.ndarray | None = None,
) -> np.ndarray:
    """Exact belief mass whose touch at each displacement lands in the target region.

    support, mass: (n,) flat indices into the (Y, H, W) stack of every hypothesis with
    mass, and the mass; target: (Y, H, W); disp_cells: (M, 2) cells (row, col). Returns (M,).
    With a displacement-scale mixture, a hypothesis counts with the weight of the scales
    under which it lands in the target.
    """
    w = mass / mass.sum()
    if scales is None:
        scales = np.ones(1)
        scale_weights = np.ones(1)
    disp = np.asarray(disp_cells, float)[:, None, :] * np.asarray(scales)[None, :, None]
    hit = touched_labels(target, 0, support, disp, bin_scale)  # (M, S, N): 1 inside the target
    p_hit = (hit * np.asarray(scale_weights)[None, :, None]).sum(axis=1)  # (M, N)
    return p_hit @ w


def decision_displacement(
    support: np.ndarray,
    mass: np.ndarray,
    target: np.ndarray,
    candidates: np.ndarray,
    epsilon: float,
    scales: np.ndarray | None = None,
    scale_weights: np.ndarray | None = None,
    bin_scale: np.ndarray | None = None,
) -> tuple[np.ndarray | None, float]:
    """The first candidate (in the given order of preference) whose touch lands in the target
    for at least 1 - epsilon of the belief, and its mass; (None, best mass) if none does.

    epsilon = 0 (deterministic sets): every survivor must land in the target.
    """
    if not 0.0 <= epsilon < 1.0:
        raise ValueError(f"epsilon must be in [0, 1), got {epsilon!r}")
    if len(candidates) == 0:
        return None, 0.0
    gm = goal_mass(support, mass, target, candidates, scales, scale_weights, bin_scale)
    ok = np.flatnonzero(gm >= 1.0 - epsilon - 1e-12)
    if ok.size:
        return np.asarray(candidates[ok[0]], float), float(gm[ok[0]])
    return None, float(gm.max())


def survivors_disagreement(belief: np.ndarray, resolution: float, epsilon: float = 0.0) -> float:
    """Largest distance (m) between the holes predicted by two survivors.

    Survivors: the whole support (epsilon = 0) or the most likely cells holding at least
    1 - epsilon of the mass. The hole of hypothesis q is g - q, so the disagreement is the
    largest distance between two survivor cells (any yaw bin). Used by tests and reports.
    """
    marg = belief.sum(axis=0)
    flat = marg.reshape(-1)
    if epsilon > 0:
        order = np.argsort(flat)[::-1]
        cum = np.cumsum(flat[order]) / flat.sum()
        keep = order[: int(np.searchsorted(cum, 1.0 - epsilon) + 1)]
    else:
        keep = np.flatnonzero(flat > 0)
    r, c = unflatten(keep, marg.shape)
    pts = np.stack([r, c], axis=1).astype(float)
    # the diameter of a point set is attained on its convex hull; the hull is small
    if len(pts) > 3:
        try:
            pts = pts[ConvexHull(pts).vertices]
        except QhullError:  # collinear: the extremes along each axis suffice
            pts = pts[
                [pts[:, 0].argmin(), pts[:, 0].argmax(), pts[:, 1].argmin(), pts[:, 1].argmax()]
            ]
    d = np.sqrt(((pts[:, None, :] - pts[None, :, :]) ** 2).sum(-1)).max() if len(pts) > 1 else 0.0
    return float(d * resolution)
