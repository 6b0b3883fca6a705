"""Candidate touches for the information-gain planner.

A good candidate set matters more than a fine evaluation of a poor one. We combine:

1. A dense screen over EVERY displacement at a coarse resolution: the predictive outcome
   distribution p_k(d) = sum_q P(q) [outcome(q, q + d) = k] is a cross-correlation of the
   belief (split by first-touch face) with each region's indicator, so FFTs give it for all
   d at once; the screen scores each d with the deterministic cost-to-go (posterior entropy
   H_k ~ H(P) + log p_k) and keeps the best local minima and the best goal-landing moves.
2. The paper's centroid move p_g - p_e (Algorithm 1 step 3), always included.
3. Moves that land in the goal if one of the most likely hypotheses is true (p_g - q).
4. Goal moves of random hypotheses (spread over the support).

Exact scores come from ``expected_information`` on the chosen candidates.
All displacements here are in cells (row, col) of the hypothesis grid; the method converts
to metres at its interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from scipy import ndimage

from touch_localizer.core.grid_index import bins_of_flat, plane_index_of_flat, unflatten


def _block_mean(a: np.ndarray, f: int) -> np.ndarray:
    """(..., H, W) -> (..., H/f, W/f) block means (H, W multiples of f)."""
    *lead, H, W = a.shape
    return a.reshape(*lead, H // f, f, W // f, f).mean(axis=(-3, -1))


@dataclass
class OutcomeScreen:
    """Precomputed FFTs of the region indicators of every yaw bin at a coarse resolution.

    labels: (Y, H, W) felt labels; outside_label: label off the grid; n_labels: R;
    outcome_of: (R, R) outcome class of (first-touch face, touched label); n_outcomes: K;
    goal_outcome: the class meaning "landed in the goal"; screen_cells: the coarse grid's
    largest side (the factor f = ceil(max(H, W) / screen_cells)).
    """

    labels: np.ndarray
    outside_label: int
    n_labels: int
    outcome_of: np.ndarray
    n_outcomes: int
    goal_outcome: int
    screen_cells: int = 96

    def __post_init__(self) -> None:
        Y, H, W = self.labels.shape
        f = max(1, int(np.ceil(max(H, W) / self.screen_cells)))
        self.factor = f
        Hp, Wp = -(-H // f) * f, -(-W // f) * f
        padded = np.full((Y, Hp, Wp), self.outside_label, dtype=self.labels.dtype)
        padded[:, :H, :W] = self.labels
        self.Hc, self.Wc = Hp // f, Wp // f
        # FFT size: any lag in (-(Hc-1), Hc-1) must not wrap.
        self.P = sfft.next_fast_len(2 * self.Hc, real=True)
        self.Q = sfft.next_fast_len(2 * self.Wc, real=True)
        ind = np.stack(
            [_block_mean((padded == j).astype(np.float32), f) for j in range(self.n_labels)], axis=1
        )
        self.F_ind = sfft.rfft2(ind, s=(self.P, self.Q), workers=1).astype(
            np.complex64
        )  # (Y, R, P, Q')
        self.F_one = sfft.rfft2(np.ones((self.Hc, self.Wc), np.float32), s=(self.P, self.Q)).astype(
            np.complex64
        )
        # coarse cell index of every fine cell of the (unpadded) grid
        rr, cc = unflatten(np.arange(H * W), (H, W))
        self._coarse_of_cell = (rr // f) * self.Wc + (cc // f)
        self._shape = (Y, H, W)

    def outcome_maps(self, flat: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """p[k, P, Q]: outcome probabilities for every coarse lag (circular indexing).

        flat, weight: hypotheses (flat indices into the (Y, H, W) stack) and their weights,
        the whole support or a large sample of it (the screen only ranks displacements: a
        16 k sample puts p within about 0.004 of the exact value). The belief is split by
        first-touch face (Algorithm 2); yaw classes without mass are skipped.
        """
        Y, H, W = self._shape
        Hc, Wc = self.Hc, self.Wc
        y, rem = bins_of_flat(flat, self._shape), plane_index_of_flat(flat, self._shape)
        ys = np.flatnonzero(np.bincount(y, minlength=Y) > 0)
        fc = self.labels.reshape(-1)[flat].astype(np.int64)
        HWc = Hc * Wc
        key = (fc * Y + y) * HWc + self._coarse_of_cell[rem]
        B = np.bincount(key, weights=weight / weight.sum(), minlength=self.n_labels * Y * HWc)
        B = B.reshape(self.n_labels, Y, Hc, Wc)[:, ys]
        faces = np.flatnonzero(B.sum(axis=(1, 2, 3)) > 0)
        B = B[faces]
        F_B = np.conj(
            sfft.rfft2(B.astype(np.float32), s=(self.P, self.Q), workers=1)
        )  # (F, Y', P, Q')
        F_ind = self.F_ind[ys]
        mass_face = B.sum(axis=(1, 2, 3))
        acc = np.zeros((self.n_outcomes,) + F_B.shape[2:], dtype=F_B.dtype)
        off = np.zeros((self.n_outcomes,), dtype=np.float64)
        for a, i in enumerate(faces):  # a handful of faces and labels, not cells
            for j in range(self.n_labels):
                # correlation of the face-i belief with label j's indicator, summed over yaw
                acc[self.outcome_of[i, j]] += (F_B[a] * F_ind[:, j]).sum(axis=0)
            # mass that lands off the coarse grid reads "outside"
            k_off = self.outcome_of[i, self.outside_label]
            acc[k_off] -= F_B[a].sum(axis=0) * self.F_one
            off[k_off] += mass_face[a]
        p = sfft.irfft2(acc, s=(self.P, self.Q), workers=1)
        p += off[:, None, None]
        return np.clip(p, 0.0, 1.0)

    def valid_lags(self) -> tuple[np.ndarray, np.ndarray]:
        """(P, Q) arrays of the coarse lag (row, col) at each circular index; NaN if wrapped."""
        lr = np.arange(self.P)
        lr = np.where(lr < self.P // 2, lr, lr - self.P).astype(float)
        lc = np.arange(self.Q)
        lc = np.where(lc < self.Q // 2, lc, lc - self.Q).astype(float)
        lr[np.abs(lr) > self.Hc] = np.nan
        lc[np.abs(lc) > self.Wc] = np.nan
        return np.broadcast_to(lr[:, None], (self.P, self.Q)), np.broadcast_to(
            lc[None, :], (self.P, self.Q)
        )


def screen_cost(
    p: np.ndarray, goal_outcome: int, entropy: float, log_goal_cells: float, log_branching: float
) -> np.ndarray:
    """Deterministic cost-to-go of every lag from its outcome probabilities p (K, P, Q)."""
    with np.errstate(divide="ignore"):
        H = entropy + np.log(np.maximum(p, 1e-300))
    per = 1.0 + np.maximum(0.0, H - log_goal_cells) / log_branching
    rest = np.ones(p.shape[0], bool)
    rest[goal_outcome] = False
    return (p[rest] * per[rest]).sum(axis=0)


def best_local_minima(
    score: np.ndarray, lag_r: np.ndarray, lag_c: np.ndarray, n: int, separation: int = 2
) -> np.ndarray:
    """Up to n lags (row, col) at the lowest local minima of score, invalid lags excluded."""
    valid = np.isfinite(lag_r) & np.isfinite(lag_c)
    s = np.where(valid, score, np.inf)
    local = s <= ndimage.minimum_filter(s, size=2 * separation + 1, mode="wrap")
    cand = np.flatnonzero(local & valid)
    if cand.size == 0:
        return np.zeros((0, 2))
    order = cand[np.argsort(s.reshape(-1)[cand], kind="stable")[:n]]
    return np.stack([lag_r.reshape(-1)[order], lag_c.reshape(-1)[order]], axis=1)


def goal_moves(goal_rc: np.ndarray, cells_rc: np.ndarray) -> np.ndarray:
    """Displacements (cells) that put each hypothesis' first-touch cell onto the goal centroid."""
    return goal_rc[None, :] - cells_rc


def neighbours(cands: np.ndarray, step: float) -> np.ndarray:
    """The 8 neighbours of each candidate at ``step`` cells (for a local refinement)."""
    offs = (
        np.array([[-1, -1], [-1, 0], [-1, 1], [0, -1], [0, 1], [1, -1], [1, 0], [1, 1]], float)
        * step
    )
    return (cands[:, None, :] + offs[None]).reshape(-1, 2)
