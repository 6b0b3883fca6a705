"""Expected information of candidate touches, as array operations over the belief.

The hypothesis space is a stack of felt label maps, one per yaw bin, shape (Y, H, W)
(Y = 1 when the yaw is known). A hypothesis is a cell q of bin y: "the first touch
landed at q of the map rotated by yaw y". A touch at displacement d (cells, (row, col),
nominal map frame, relative to the first touch) then lands at q + s * d, where s is the
displacement scale (the probabilistic method's uncertain displacement length, paper
Sec. "probabilistic registration": d_n = length_n * u, length ~ N(|d|, sigma_d)).

Outcome classes: a touch tells an outcome class k = outcome_of[label(first touch cell),
label(touched cell)]. With a known base height that is the touched label itself; with an
unknown base height it is the class of the height difference (Algorithm 2), see
``height_outcomes``.

The planner minimises an expected cost-to-go (Hebert et al. 2013 "next best touch";
Javdani et al. 2013 greedy entropy reduction), counting the chance that the touch itself
lands in the hole:

    J(d) = sum_{k not goal} p_k(d) * (1 + max(0, H_k(d) - log G) / log B)

p_k(d) the predictive outcome distribution, H_k(d) the entropy (nats) of the belief about
where the hole is after outcome k, G the number of hypothesis cells one touch of the goal
can cover (the goal region's area in cells), B the effective branching of one touch.
Outcomes in the goal cost nothing: the search is over.

Everything here is vectorised over hypotheses and candidates (no Python loops over cells).
When the belief has many cells, it is represented by a systematic resample of at most
``n_max`` hypotheses (equal weights, each carrying the log of its belief value, so the
entropy estimate stays unbiased for the full belief).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HypothesisSample:
    """A weighted set of hypotheses standing for the belief.

    flat: (N,) int64 indices into the flattened (Y, H, W) stack.
    weight: (N,) float64, sums to 1.
    neg_log_p: (N,) float64, -log of the hole-position belief at each hypothesis
        (marginal over yaw bins: hypotheses of different yaw at the same cell predict the
        same hole, because yaw bins are rotated about the goal centroid).
    face: (N,) int, felt label of the first-touch cell (the face hypothesis, Algorithm 2).
    """

    flat: np.ndarray
    weight: np.ndarray
    neg_log_p: np.ndarray
    face: np.ndarray


def belief_entropy(marginal: np.ndarray) -> float:
    """Entropy (nats) of a normalised non-negative array (any shape)."""
    p = marginal[marginal > 0]
    return float(-(p * np.log(p)).sum())


def sample_hypotheses(
    belief: np.ndarray,
    labels: np.ndarray,
    n_max: int,
    rng: np.random.Generator,
) -> HypothesisSample:
    """Represent a belief (Y, H, W) by at most ``n_max`` hypotheses.

    Small supports are taken whole with their own weights. Larger ones are drawn by
    systematic resampling (one uniform offset, n_max evenly spaced points on the CDF), which
    keeps every cell's expected count proportional to its mass with the least variance.
    """
    if belief.ndim != 3 or labels.shape != belief.shape:
        raise ValueError(f"belief and labels must both be (Y, H, W); got {belief.shape}, {labels.shape}")
    flat_b = belief.reshape(-1)
    marginal = belief.sum(axis=0).reshape(-1)
    total = float(marginal.sum())
    if not np.isfinite(total) or total <= 0:
        raise ValueError("belief has no mass")
    support = np.flatnonzero(flat_b > 0)
    if support.size <= n_max:
        idx = support
        w = flat_b[idx] / total
    else:
        cdf = np.cumsum(flat_b[support], dtype=np.float64)
        cdf /= cdf[-1]
        u = (rng.random() + np.arange(n_max)) / n_max
        pick = np.minimum(np.searchsorted(cdf, u, side="left"), support.size - 1)
        idx = support[pick]
        w = np.full(n_max, 1.0 / n_max)
    hw = belief.shape[1] * belief.shape[2]
    neg_log_p = -np.log(marginal[idx % hw] / total)
    face = labels.reshape(-1)[idx]
    return HypothesisSample(flat=idx.astype(np.int64), weight=w / w.sum(), neg_log_p=neg_log_p, face=face)


def touched_labels(
    labels: np.ndarray,
    outside_label: int,
    flat: np.ndarray,
    disp_cells: np.ndarray,
) -> np.ndarray:
    """Felt labels hit by hypotheses ``flat`` for displacements ``disp_cells``.

    labels: (Y, H, W); flat: (N,) indices into it; disp_cells: (..., 2) float (row, col).
    Returns (..., N) labels; a point off the grid reads ``outside_label``.
    """
    Y, H, W = labels.shape
    y, rem = np.divmod(flat, H * W)
    r0, c0 = np.divmod(rem, W)
    dr = np.rint(disp_cells[..., 0]).astype(np.int64)[..., None]
    dc = np.rint(disp_cells[..., 1]).astype(np.int64)[..., None]
    r = r0 + dr
    c = c0 + dc
    inside = (r >= 0) & (r < H) & (c >= 0) & (c < W)
    idx = y * (H * W) + np.clip(r, 0, H - 1) * W + np.clip(c, 0, W - 1)
    out = labels.reshape(-1)[idx]
    return np.where(inside, out, outside_label)


def outcome_likelihoods(
    labels: np.ndarray,
    outside_label: int,
    outcome_of: np.ndarray,
    n_outcomes: int,
    sample: HypothesisSample,
    candidates: np.ndarray,
    scales: np.ndarray,
    scale_weights: np.ndarray,
) -> np.ndarray:
    """L[m, k, n] = P(outcome k | hypothesis n, commanded displacement m).

    candidates: (M, 2) cells (row, col); scales, scale_weights: (S,) the displacement-length
    mixture (a single scale 1 for the deterministic model).
    """
    disp = candidates[:, None, :] * scales[None, :, None]  # (M, S, 2)
    touched = touched_labels(labels, outside_label, sample.flat, disp)  # (M, S, N)
    cls = outcome_of[sample.face[None, None, :], touched]  # (M, S, N)
    M, S, N = cls.shape
    sw = scale_weights.reshape(1, S, 1)
    L = np.empty((M, n_outcomes, N))
    for k in range(n_outcomes):  # loop over outcome classes (a handful), not cells
        L[:, k, :] = ((cls == k) * sw).sum(axis=1)
    return L


@dataclass(frozen=True)
class CandidateScores:
    """Scores of M candidate touches.

    cost: (M,) expected touches still needed after this one (J above), lower is better.
    p_goal: (M,) probability that the touch lands in the goal.
    p_outcome: (M, K) predictive outcome distribution.
    entropy_after: (M,) expected entropy (nats) of the hole belief after the touch (goal
        outcomes count as 0).
    """

    cost: np.ndarray
    p_goal: np.ndarray
    p_outcome: np.ndarray
    entropy_after: np.ndarray


def score_candidates(
    L: np.ndarray,
    sample: HypothesisSample,
    goal_outcomes: np.ndarray,
    log_goal_cells: float,
    log_branching: float,
) -> CandidateScores:
    """Expected cost-to-go of each candidate from its outcome likelihoods L (M, K, N).

    The posterior entropy after outcome k is estimated from the sample drawn from the
    prior P (self-normalised importance weights L_k):
        H_k = E_{P(.|k)}[-log P(q)] - E_{P(.|k)}[log L_k(q)] + log p_k,
    exact for a deterministic set (there it is log |S_k|).
    """
    w = sample.weight  # (N,)
    wl = L * w  # (M, K, N)
    p = wl.sum(axis=2)  # (M, K)
    with np.errstate(divide="ignore", invalid="ignore"):
        logL = np.where(L > 0, np.log(np.where(L > 0, L, 1.0)), 0.0)
        num = (wl * (sample.neg_log_p - logL)).sum(axis=2)
        H = np.where(p > 0, num / np.where(p > 0, p, 1.0) + np.log(np.where(p > 0, p, 1.0)), 0.0)
    H = np.maximum(H, 0.0)
    goal = np.asarray(goal_outcomes, dtype=bool)
    rest = ~goal
    p_goal = p[:, goal].sum(axis=1)
    per_outcome = 1.0 + np.maximum(0.0, H - log_goal_cells) / log_branching
    cost = (p[:, rest] * per_outcome[:, rest]).sum(axis=1)
    entropy_after = (p[:, rest] * H[:, rest]).sum(axis=1)
    return CandidateScores(cost=cost, p_goal=p_goal, p_outcome=p, entropy_after=entropy_after)
