"""Hypothesis sets over map cells: the deterministic registration's S(k) (paper, Alg. 1).

A hypothesis is a cell p of the map: "the first touch landed at p". A touch displaced by the
cell shift s from the first touch is predicted to read ``felt.labels[p + s]`` (outside label
off the grid, see :class:`~touch_localizer.felt_map.FeltMap`). :class:`CandidateSet` keeps the
cells consistent with every touch so far; each update is one vectorised array operation:
a dense boolean grid while the set is large, flat index arrays once it is small.

Reusable pieces for other methods (e.g. information-gain touch selection):
``FeltMap.predict(cells, shift)``, ``FeltMap.shifted_labels(shift)``,
:meth:`CandidateSet.cells`, :meth:`CandidateSet.predict`, :func:`nearest_to_centroid`.
"""

from __future__ import annotations

import numpy as np

#: Below this many cells the set is kept as index arrays instead of a dense mask.
SPARSE_BELOW = 1 << 14


def nearest_to_centroid(cells: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """The cell of ``cells`` (N, 2) nearest their (weighted) centroid (paper, Alg. 1 step 2).

    When the centroid is itself a member it is returned (distance 0).
    """
    cells = np.asarray(cells)
    c = np.average(cells, axis=0, weights=weights)
    d2 = ((cells - c) ** 2).sum(axis=1)
    return cells[int(np.argmin(d2))]


class CandidateSet:
    """The set S of first-touch cells consistent with all touches so far."""

    def __init__(self, felt, mask: np.ndarray):
        self.felt = felt
        self._h, self._w = felt.shape
        self._mask = None
        self._idx = None
        self._set_mask(np.asarray(mask, dtype=bool))

    @classmethod
    def of_label(cls, felt, label: int) -> "CandidateSet":
        """S(0): every cell whose felt label is ``label`` (the first touch read ``label``)."""
        return cls(felt, felt.labels == label)

    # ----------------------------------------------------------------- storage
    def _set_mask(self, mask):
        n = int(np.count_nonzero(mask))
        if n >= SPARSE_BELOW:
            self._mask, self._idx = mask, None
        else:
            self._mask, self._idx = None, np.flatnonzero(mask)
        self._n = n

    def __len__(self) -> int:
        return self._n

    def flat_indices(self) -> np.ndarray:
        """(N,) flat indices (row * W + col) of the member cells, ascending."""
        return np.flatnonzero(self._mask) if self._mask is not None else self._idx

    def cells(self) -> np.ndarray:
        """(N, 2) int [row, col] of the member cells."""
        idx = self.flat_indices()
        return np.stack([idx // self._w, idx % self._w], axis=1)

    def mask(self) -> np.ndarray:
        """(H, W) bool grid of the members."""
        if self._mask is not None:
            return self._mask.copy()
        m = np.zeros(self._h * self._w, dtype=bool)
        m[self._idx] = True
        return m.reshape(self._h, self._w)

    def area(self) -> float:
        """m^2 covered by the members."""
        return self._n * self.felt.resolution ** 2

    # ----------------------------------------------------------------- reasoning
    def predict(self, shift) -> np.ndarray:
        """(N,) felt labels predicted for a touch at cell shift [drow, dcol], per member."""
        if self._mask is not None:
            return self.felt.shifted_labels(shift).ravel()[self.flat_indices()]
        return self.felt.predict(self.cells(), shift)

    def keep_consistent(self, shift, label: int) -> None:
        """S <- {p in S : label(p + shift) = label} (paper, Alg. 1 step 4)."""
        if self._mask is not None:
            self._set_mask(self._mask & (self.felt.shifted_labels(shift) == label))
        else:
            keep = self.felt.predict(self.cells(), shift) == label
            self._idx = self._idx[keep]
            self._n = int(self._idx.size)

    def keep_where(self, grid: np.ndarray) -> None:
        """S <- S intersected with a dense (H, W) boolean grid."""
        grid = np.asarray(grid, dtype=bool)
        if self._mask is not None:
            self._set_mask(self._mask & grid)
        else:
            self._idx = self._idx[grid.ravel()[self._idx]]
            self._n = int(self._idx.size)

    def keep_members(self, keep: np.ndarray) -> None:
        """Keep the members where ``keep`` (N,) bool, in :meth:`flat_indices` order, is True."""
        idx = self.flat_indices()[np.asarray(keep, dtype=bool)]
        if self._mask is not None:
            m = np.zeros(self._h * self._w, dtype=bool)
            m[idx] = True
            self._set_mask(m.reshape(self._h, self._w))
        else:
            self._idx, self._n = idx, int(idx.size)

    def estimate_cell(self) -> np.ndarray:
        """p_e: the member nearest the centroid of S (paper, Alg. 1 step 2). Needs N > 0."""
        if self._n == 0:
            raise ValueError("the candidate set is empty")
        return nearest_to_centroid(self.cells())
