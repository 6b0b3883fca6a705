"""Algorithm 1: deterministic map registration with a known base height (paper, Sec. 3.1).

S(0) = cells of the first touch's region; each step touches at d = p_g - p_e (p_e the member
of S nearest its centroid) and keeps the hypotheses that predict the region felt there.
Noise-free, the true cell is never removed and S shrinks strictly (paper, Appendix): the
touch aimed from p_e lands in the goal if p_e is the truth, so a miss removes p_e.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.methods.base import CandidateSetMethod, TouchRequest
from touch_localizer.methods.candidate_set import CandidateSet


class Alg1(CandidateSetMethod):
    name = "alg1"

    def __init__(self, region_map, **kw):
        super().__init__(region_map, **kw)
        self.candidates: CandidateSet | None = None

    def _propose(self) -> TouchRequest:
        d = self._goal_shift_from(self.candidates.estimate_cell())
        return TouchRequest.touch(self.displacement_of(d))

    def _observe(self, request, outcome, label):
        shift = self.shift_of(request.point)
        if self.candidates is None:  # step 1: S(0)
            self.candidates = CandidateSet.of_label(self.felt, label)
        else:  # step 4
            self.candidates.keep_consistent(shift, label)
        if label == self.felt.goal_label:
            self._finish(
                "found",
                found_at=self._hole_of_cells(self.candidates.cells(), fallback=request.point),
            )
        elif len(self.candidates) == 0:
            self._finish("inconsistent")
        return label

    def _estimate(self) -> np.ndarray:
        if self.candidates is None or len(self.candidates) == 0:
            return np.zeros(2)
        p_e = self.candidates.estimate_cell()
        return self.displacement_of(self._goal_shift_from(p_e))
