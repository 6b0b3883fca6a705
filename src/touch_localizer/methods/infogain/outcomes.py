"""What a touch tells: outcome classes, with the base height known or unknown.

A touch returns a height. With the base height known (Algorithm 1) the height names the
touched region, so the outcome class is the touched label. With the base height unknown
(Algorithm 2) only the difference to the first touch's height is meaningful: a hypothesis
"the first touch was on face i" predicts the difference z_j - z_i for a touch on face j.
Pairs (i, j) with the same difference (within the height tolerance) cannot be told apart
and form one class; the joint hypothesis (first-touch cell, face) is just the cell, since
the cell fixes its face.

Landing in the goal ends the search (the pin drops in), whatever the height says, so it is a
class of its own in both cases.

``outcome_of[i, j]``: class of a touch on label j when the first touch was on label i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from touch_localizer.core.felt_map import EDGE, classify_heights


@dataclass(frozen=True)
class OutcomeTable:
    """outcome_of: (R, R) int; n_outcomes: K; goal_outcome: the goal class;
    class_dz: (K,) the height difference of each class (known base: the region height;
    NaN for the goal class with an unknown base)."""

    outcome_of: np.ndarray
    n_outcomes: int
    goal_outcome: int
    class_dz: np.ndarray
    base_height_known: bool
    goal_reads_as: np.ndarray | None = None

    def classify(
        self,
        height: float,
        first_height: float | None,
        region_heights: np.ndarray,
        tolerance: float,
    ) -> int | None:
        """Outcome class of a measured height (None: no height).

        Known base: the region whose height is within ``tolerance`` (the goal included),
        else the EDGE class. Unknown base: the class whose height difference to the first
        touch is within 2 x tolerance (both readings carry the tolerance), else EDGE. The
        goal class is not reported from a height with an unknown base (landing there ends
        the search).
        """
        if height is None or not np.isfinite(height):
            return None
        edge = self.outcome_of.shape[1] - 1  # the EDGE label's class (a height between regions)
        if self.base_height_known:
            j = int(classify_heights(np.array([height]), region_heights, tolerance)[0])
            return int(self.outcome_of[0, edge if j == EDGE else j])
        if first_height is None:
            return None
        # the face-pair classes are the finite leading entries of class_dz (sorted)
        n = int(np.count_nonzero(np.isfinite(self.class_dz)))
        k = int(
            classify_heights(np.array([height - first_height]), self.class_dz[:n], 2 * tolerance)[0]
        )
        return int(self.outcome_of[0, edge]) if k == EDGE else k


def outcome_table(
    region_heights: np.ndarray, goal_label: int, tolerance: float, base_height_known: bool = True
) -> OutcomeTable:
    """Build the outcome classes for a map with R regions (see the module docstring).

    The table is (R + 1, R + 1): label R stands for the felt map's EDGE (a height between
    regions, the tip on an edge), which has an outcome class of its own.
    """
    z = np.asarray(region_heights, float)
    R = z.size
    if base_height_known:
        outcome_of = np.tile(np.arange(R + 1), (R + 1, 1))
        return OutcomeTable(outcome_of, R + 1, int(goal_label), np.append(z, np.nan), True)
    dz = z[None, :] - z[:, None]  # (i first face, j touched)
    non_goal = np.ones((R, R), bool)
    non_goal[:, goal_label] = False
    vals = np.sort(dz[non_goal])
    # cluster the differences: a new class wherever the gap exceeds 2 x tolerance
    starts = np.concatenate([[True], np.diff(vals) > 2 * tolerance])
    centres = np.array([c.mean() for c in np.split(vals, np.flatnonzero(starts)[1:])])
    n = centres.size
    edge_class, goal_class = n, n + 1
    outcome_of = np.full((R + 1, R + 1), edge_class, dtype=np.int64)
    outcome_of[:R, :R] = np.argmin(np.abs(dz[..., None] - centres), axis=-1)
    outcome_of[:, goal_label] = goal_class
    class_dz = np.concatenate([centres, [np.nan, np.nan]])
    # what a touch in the goal reads as, per first-touch face: the class of z_goal - z_i
    g_dz = z[goal_label] - z
    err = np.abs(g_dz[:, None] - centres[None, :])
    reads = np.where(err.min(axis=1) <= 2 * tolerance, err.argmin(axis=1), -1)
    reads = np.append(reads, -1)  # the EDGE pseudo-face
    return OutcomeTable(outcome_of, n + 2, goal_class, class_dz, False, reads.astype(np.int64))
