"""Algorithm 2: unknown base height, handing over to Algorithm 1 (paper, Sec. 3.2).

Only height differences are known. The paper keeps one candidate set per region ("the first
touch was on region i"); we keep the finer, equivalent form: every cell p is a hypothesis that
fixes the base offset b(p) = z0 - felt(p), and a touch displaced by d reading z_t is
consistent when |felt(p + d) - felt(p) - (z_t - z0)| <= height_tolerance. For cells on a
face this is exactly the paper's per-region test; it also keeps a first touch that landed on
an edge. Touches are drawn at random within the search area (as the paper does) until all
remaining hypotheses agree on the base height (offsets within 2 x tolerance); Algorithm 1
then continues with that set and that base height.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.hypotheses import CandidateSet
from touch_localizer.methods.alg1 import Alg1
from touch_localizer.methods.base import Method, TouchRequest


class Alg2(Method):
    name = "alg2"
    works_without_base_height = True
    #: touch-bench runs it with a hidden base offset (its purpose); others get the base height
    bench_base_height_known = False

    def __init__(self, region_map, *, explore: str = "random", **kw):
        super().__init__(region_map, **kw)
        if explore not in ("random", "centroid"):
            raise ValueError(f"explore must be 'random' or 'centroid', got {explore!r}")
        self.explore = explore
        self.z0 = None
        self.base = None              # resolved base offset (m): map height = raw - base
        self.candidates: CandidateSet | None = None
        self.alg1: Alg1 | None = None

    @property
    def base_height_resolved(self) -> bool:
        return self.base is not None

    # -------------------------------------------------------------- propose
    def _propose(self) -> TouchRequest:
        if self.alg1 is not None:
            return self.alg1._propose()
        cells = self.candidates.cells()
        if self.explore == "centroid":
            hyp = self.candidates.estimate_cell()
            d = self._goal_shift_from(hyp)
        else:
            # a random point of the search area (the grid), seen from a random hypothesis
            hyp = cells[self.rng.integers(len(cells))]
            target = self.rng.integers([0, 0], self.felt.shape)
            d = target - hyp
            if not d.any():
                d = self._goal_shift_from(hyp)
        return TouchRequest.touch(self.displacement_of(d))

    # -------------------------------------------------------------- observe
    def _observe(self, request, outcome, label):
        if self.alg1 is not None:
            lab = self._classify(outcome.height)
            self.alg1.touches = self.touches - 1
            self.alg1._pending = request
            self.alg1.update(request, _shifted(outcome, self.base))
            if self.alg1.done:
                self._finish(self.alg1.status, self.alg1._found_at)
            return lab
        if outcome.height is None:
            # no contact: deeper than any face we could compare with; no height difference
            return self.felt.classify(None)
        z = float(outcome.height)
        shift = self.shift_of(request.point)
        if self.z0 is None:
            self.z0 = z
            self.candidates = CandidateSet(self.felt, np.ones(self.felt.shape, dtype=bool))
        else:
            dz = z - self.z0
            pred = self.felt.shifted_heights(shift) - self.felt.heights
            self.candidates.keep_where(np.abs(pred - dz) <= self.map.height_tolerance)
        if len(self.candidates) == 0:
            self._finish("inconsistent")
            return -1
        idx = self.candidates.flat_indices()
        offsets = self.z0 - self.felt.heights.ravel()[idx]
        # found: every remaining hypothesis says this touch is in the goal
        labels_here = self.candidates.predict(shift)
        if np.all(labels_here == self.felt.goal_label):
            self.base = float(np.mean(offsets))
            self._finish("found", found_at=request.point)
            return self.felt.goal_label
        if offsets.max() - offsets.min() <= 2 * self.map.height_tolerance:
            self.base = float(np.mean(offsets))
            self.alg1 = Alg1(self.map, max_touches=self.max_touches)
            self.alg1.start_from(self.candidates, self.touches)
        return self._classify(z) if self.base is not None else _common(labels_here)

    def _classify(self, z):
        return self.felt.classify(None if z is None else z - self.base)

    # -------------------------------------------------------------- reporting
    def _estimate(self) -> np.ndarray:
        if self.alg1 is not None:
            return self.alg1._estimate()
        if self.candidates is None or len(self.candidates) == 0:
            return np.zeros(2)
        return self.displacement_of(self._goal_shift_from(self.candidates.estimate_cell()))

    def candidate_area(self) -> float:
        return 0.0 if self.candidates is None else self.candidates.area()

    def candidate_mask(self) -> np.ndarray:
        if self.candidates is None:
            return np.ones(self.felt.shape, dtype=bool)
        return self.candidates.mask()


def _shifted(outcome, base):
    from dataclasses import replace
    if outcome.height is None:
        return outcome
    hs = None if outcome.heights is None else outcome.heights - base
    return replace(outcome, height=outcome.height - base, heights=hs)


def _common(labels: np.ndarray) -> int:
    """The label all hypotheses agree on, else -1 (unknown before the base is resolved)."""
    return int(labels[0]) if labels.size and np.all(labels == labels[0]) else -1
