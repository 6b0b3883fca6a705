"""A probability grid over first-touch cells: the probabilistic registration's P (paper, Sec. 3.3).

Reusable by other methods (e.g. information-gain touch selection): :func:`length_bins`,
:meth:`Belief.likelihood`, :meth:`Belief.update`, :meth:`Belief.mode_cell`,
:meth:`Belief.mass_area`.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.hypotheses import nearest_to_centroid


def length_bins(mu: float, sigma: float, n: int, span: float = 2.45):
    """N_d displacement lengths over [mu - span*sigma, mu + span*sigma] and their weights.

    ``span = 2.45``: the Gaussian is at 5 % of its peak at the interval ends (paper, Sec. 3.3).
    Lengths below 0 are dropped. Returns ((K,) lengths m, (K,) weights summing to 1), K <= n.
    """
    if n == 1 or sigma <= 0:
        return np.array([mu]), np.array([1.0])
    lengths = np.linspace(mu - span * sigma, mu + span * sigma, n)
    lengths = lengths[lengths >= 0]
    w = np.exp(-0.5 * ((lengths - mu) / sigma) ** 2)
    return lengths, w / w.sum()


class Belief:
    """P(p): probability that the first touch landed in cell p; (H, W), sums to 1."""

    def __init__(self, felt, prior: np.ndarray | None = None):
        self.felt = felt
        p = np.ones(felt.shape) if prior is None else np.asarray(prior, dtype=float).copy()
        if p.shape != felt.shape or not np.all(np.isfinite(p)) or np.any(p < 0) or p.sum() <= 0:
            raise ValueError("prior must be a finite, non-negative (H, W) grid with mass")
        self.p = p / p.sum()

    def likelihood(self, shifts: np.ndarray, weights: np.ndarray, label: int) -> np.ndarray:
        """(H, W): sum_n w_n [felt(p + shift_n) = label] (marginal over displacement lengths).

        Duplicate shifts (short displacements round to the same cell) are merged first.
        """
        shifts = np.asarray(shifts, dtype=np.int64).reshape(-1, 2)
        uniq, inv = np.unique(shifts, axis=0, return_inverse=True)
        w = np.bincount(inv.ravel(), weights=np.asarray(weights, float), minlength=len(uniq))
        like = np.zeros(self.felt.shape)
        for s, wn in zip(uniq, w):
            like += wn * (self.felt.shifted_labels(s) == label)
        return like

    def update(self, likelihood: np.ndarray, floor: float) -> bool:
        """P <- P (L + floor), normalised. False (P unchanged) if no mass would remain."""
        post = self.p * (likelihood + floor)
        total = post.sum()
        if not (total > 0 and np.isfinite(total)):
            return False
        self.p = post / total
        return True

    def mode_cell(self, rel: float = 1e-9, exclude: np.ndarray | None = None) -> np.ndarray:
        """p_e = argmax P; among (near-)ties the one nearest the ties' centroid.

        With a flat belief ``argmax`` alone would pick the first cell in memory order; the
        centroid rule makes the method equal Algorithm 1 on a uniform belief. Cells in the
        (H, W) bool ``exclude`` are skipped unless that would leave none.
        """
        flat = self.p.ravel()
        if exclude is not None and not np.all(exclude):
            flat = np.where(exclude.ravel(), -1.0, flat)
        top = flat.max()
        idx = np.flatnonzero(flat >= top * (1 - rel))
        w = self.felt.shape[1]
        return nearest_to_centroid(np.stack([idx // w, idx % w], axis=1))

    def mass_area(self, epsilon: float = 0.01) -> float:
        """m^2 of the smallest set of cells holding 1 - epsilon of the belief."""
        flat = self.p.ravel()
        # cells below epsilon / (10 N) hold less than epsilon / 10 together: skip sorting them
        vals = flat[flat > epsilon / (10 * flat.size)]
        vals = np.sort(vals)[::-1]
        k = int(np.searchsorted(np.cumsum(vals), 1 - epsilon)) + 1
        return min(k, vals.size) * self.felt.resolution ** 2

    def support_mask(self, epsilon: float = 0.01) -> np.ndarray:
        """(H, W) bool: the cells of :meth:`mass_area` (ties at the threshold included)."""
        flat = self.p.ravel()
        vals = np.sort(flat[flat > epsilon / (10 * flat.size)])[::-1]
        k = min(int(np.searchsorted(np.cumsum(vals), 1 - epsilon)), vals.size - 1)
        return self.p >= vals[k]
