"""Hypothesis sets over map cells: the deterministic registration's S(k) (paper, Alg. 1).

A hypothesis is a cell p of the map: "the first touch landed at p". A touch displaced by the
cell shift s from the first touch is predicted to read ``felt.labels[p + s]`` (outside label
off the grid, see :class:`~touch_localizer.core.felt_map.FeltMap`). :class:`CandidateSet` keeps the
cells consistent with every touch so far; each update is one vectorised array operation:
a dense boolean grid while the set is large, flat index arrays once it is small.

Reusable pieces for other methods (e.g. information-gain touch selection):
``FeltMap.predict(cells, shift)``, ``FeltMap.shifted_labels(shift)``,
:meth:`CandidateSet.cells`, :meth:`CandidateSet.predict`, :func:`nearest_to_centroid`.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.grid_index import cells_of_flat
from touch_localizer.methods.hypotheses import HypothesisModel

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


def nearest_in_mask(mask: np.ndarray) -> np.ndarray:
    """[row, col] of the True cell of a 2-D mask nearest the centroid of the True cells.

    The dense form of :func:`nearest_to_centroid`, without listing the cells (tie sets can
    hold millions of cells on a 2000 x 2000 map).
    """
    rows = mask.sum(axis=1, dtype=np.int64)
    cols = mask.sum(axis=0, dtype=np.int64)
    n = rows.sum()
    ci = (rows * np.arange(mask.shape[0])).sum() / n
    cj = (cols * np.arange(mask.shape[1])).sum() / n
    ri, rj = int(round(ci)), int(round(cj))
    if (
        0 <= ri < mask.shape[0]
        and 0 <= rj < mask.shape[1]
        and mask[ri, rj]
        and (ri - ci) ** 2 + (rj - cj) ** 2 <= 0.5
    ):
        return np.array([ri, rj])
    d2 = ((np.arange(mask.shape[0]) - ci) ** 2)[:, None] + ((np.arange(mask.shape[1]) - cj) ** 2)[
        None, :
    ]
    d2[~mask] = np.inf
    return np.array(np.unravel_index(int(np.argmin(d2)), mask.shape))


class CandidateSet(HypothesisModel):
    """The set S of first-touch cells consistent with all touches so far.

    Large sets are a dense boolean grid restricted to their bounding box (updates cost the
    box's area, which shrinks with the set); small ones are flat index arrays.
    """

    def __init__(self, felt, mask: np.ndarray):
        self.felt = felt
        self._h, self._w = felt.shape
        self._sub = None  # dense: bool grid over self._box
        self._box = (0, self._h, 0, self._w)
        self._idx = None  # sparse: flat indices, ascending
        self._set_dense(np.asarray(mask, dtype=bool), (0, self._h, 0, self._w))

    @classmethod
    def of_label(cls, felt, label: int) -> CandidateSet:
        """S(0): every cell whose felt label is ``label`` (the first touch read ``label``)."""
        return cls(felt, felt.labels == label)

    # ----------------------------------------------------------------- storage
    def _set_dense(self, sub, box):
        """Store the members given as a bool grid ``sub`` over ``box``; shrink or sparsify."""
        n = int(np.count_nonzero(sub))
        self._n = n
        i0, _, j0, _ = box
        if n < SPARSE_BELOW:
            ij = np.argwhere(sub)
            self._idx = (ij[:, 0] + i0) * self._w + (ij[:, 1] + j0)
            self._sub = None
            return
        rows = np.flatnonzero(sub.any(axis=1))
        cols = np.flatnonzero(sub.any(axis=0))
        self._box = (
            i0 + int(rows[0]),
            i0 + int(rows[-1]) + 1,
            j0 + int(cols[0]),
            j0 + int(cols[-1]) + 1,
        )
        self._sub = sub[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
        self._idx = None

    def __len__(self) -> int:
        return self._n

    def flat_indices(self) -> np.ndarray:
        """(N,) flat indices (row * W + col) of the member cells, ascending."""
        if self._sub is None:
            return self._idx
        i0, _, j0, _ = self._box
        ij = np.argwhere(self._sub)
        return (ij[:, 0] + i0) * self._w + (ij[:, 1] + j0)

    def cells(self) -> np.ndarray:
        """(N, 2) int [row, col] of the member cells."""
        return cells_of_flat(self.flat_indices(), (self._h, self._w))

    def mask(self) -> np.ndarray:
        """(H, W) bool grid of the members."""
        m = np.zeros((self._h, self._w), dtype=bool)
        if self._sub is not None:
            i0, i1, j0, j1 = self._box
            m[i0:i1, j0:j1] = self._sub
        else:
            m.ravel()[self._idx] = True
        return m

    def contains(self, cell) -> bool:
        i, j = (int(v) for v in cell)
        if self._sub is not None:
            i0, i1, j0, j1 = self._box
            return i0 <= i < i1 and j0 <= j < j1 and bool(self._sub[i - i0, j - j0])
        if not (0 <= i < self._h and 0 <= j < self._w):
            return False
        k = i * self._w + j
        pos = np.searchsorted(self._idx, k)
        return pos < self._idx.size and self._idx[pos] == k

    def area(self) -> float:
        """m^2 covered by the members."""
        return self._n * self.felt.resolution**2

    def candidate_area(self) -> float:
        return self.area()

    def goal_mass(self, shift) -> float:
        return float(np.mean(self.in_goal(shift))) if self._n else 0.0

    # ----------------------------------------------------------------- reasoning
    def predict(self, shift) -> np.ndarray:
        """(N,) felt labels predicted for a touch at cell shift [drow, dcol], per member
        (in :meth:`flat_indices` order)."""
        if self._sub is not None:
            return self.felt.shifted_labels(shift, self._box)[self._sub]
        return self.felt.predict(self.cells(), shift)

    def predict_heights(self, shift) -> np.ndarray:
        """(N,) felt heights (m) at p + shift per member (outside height off the grid)."""
        if self._sub is not None:
            return self.felt.shifted_heights(shift, self._box)[self._sub]
        return self.felt.heights_at_cells(self.cells() + np.asarray(shift))

    def own_heights(self) -> np.ndarray:
        """(N,) felt heights (m) of the members themselves."""
        if self._sub is not None:
            i0, i1, j0, j1 = self._box
            return self.felt.heights[i0:i1, j0:j1][self._sub]
        return self.felt.heights.ravel()[self._idx]

    def in_goal(self, shift) -> np.ndarray:
        """(N,) bool per member (in :meth:`flat_indices` order): a touch at cell shift lands in
        the felt goal (``FeltMap.goal_mask``)."""
        if self._sub is not None:
            return self.felt.shifted_goal(shift, self._box)[self._sub]
        return self.felt.goal_at_cells(self.cells() + np.asarray(shift))

    def keep_consistent(self, shift, label: int) -> None:
        """S <- {p in S : label(p + shift) = label} (paper, Alg. 1 step 4)."""
        if self._sub is not None:
            self._set_dense(
                self._sub & (self.felt.shifted_labels(shift, self._box) == label), self._box
            )
        else:
            keep = self.felt.predict(self.cells(), shift) == label
            self._idx = self._idx[keep]
            self._n = int(self._idx.size)

    def keep_where(self, grid: np.ndarray) -> None:
        """S <- S intersected with a dense (H, W) boolean grid."""
        grid = np.asarray(grid, dtype=bool)
        if self._sub is not None:
            i0, i1, j0, j1 = self._box
            self._set_dense(self._sub & grid[i0:i1, j0:j1], self._box)
        else:
            self._idx = self._idx[grid.ravel()[self._idx]]
            self._n = int(self._idx.size)

    def keep_members(self, keep: np.ndarray) -> None:
        """Keep the members where ``keep`` (N,) bool, in :meth:`flat_indices` order, is True."""
        keep = np.asarray(keep, dtype=bool)
        if self._sub is not None:
            sub = self._sub.copy()
            sub[sub] = keep
            self._set_dense(sub, self._box)
        else:
            self._idx = self._idx[keep]
            self._n = int(self._idx.size)

    def estimate_cell(self, exclude: np.ndarray | None = None) -> np.ndarray | None:
        """p_e: the member nearest the centroid of S (paper, Alg. 1 step 2). Needs N > 0.

        ``exclude``: (H, W) bool, members not to pick (their centroid still counts); None
        when every member is excluded."""
        if self._n == 0:
            raise ValueError("the candidate set is empty")
        if exclude is None:
            if self._sub is not None:
                return nearest_in_mask(self._sub) + [self._box[0], self._box[2]]
            return nearest_to_centroid(self.cells())
        cells = self.cells()
        ok = ~exclude[cells[:, 0], cells[:, 1]]
        if not ok.any():
            return None
        c = cells.mean(axis=0)
        cand = cells[ok]
        return cand[int(np.argmin(((cand - c) ** 2).sum(axis=1)))]
