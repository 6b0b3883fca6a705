"""The method interface shared by every search strategy (docs/ARCHITECTURE.md, "Method interface").

A method reasons in the map frame, relative to the first touch point. The caller loops::

    method = make_method("alg1", region_map)
    while not method.done:
        request = method.propose()           # displacement(s) from the first touch, m
        outcome = <execute request>          # TouchOutcome: height (m) or None, sweep samples
        method.update(request, outcome)

The first ``propose()`` is the zero displacement (the touch at the initial guess). A method
is done when a touch landed in the goal (``found``), when no hypothesis is left, or after
``max_touches`` touches (a sweep counts as one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from touch_localizer.core.felt_map import EDGE

TOUCH = "touch"
SWEEP = "sweep"


@dataclass(frozen=True)
class TouchRequest:
    """What to do next. ``points`` (N, 2): m, map frame, displacements from the first touch.

    ``kind == "touch"``: N = 1, touch once at ``points[0]``. ``kind == "sweep"``: touch down
    at ``points[0]`` and slide, pressed, through the points in order (sampling heights).
    """

    kind: str
    points: np.ndarray

    @staticmethod
    def touch(d) -> TouchRequest:
        return TouchRequest(TOUCH, np.asarray(d, dtype=float).reshape(1, 2))

    @staticmethod
    def sweep(points) -> TouchRequest:
        return TouchRequest(SWEEP, np.asarray(points, dtype=float).reshape(-1, 2))

    @property
    def point(self) -> np.ndarray:
        """(2,) the (first) touch point."""
        return self.points[0]


@dataclass(frozen=True)
class TouchOutcome:
    """What the robot felt.

    Attributes:
        height: m along the map normal (map datum when the base height is known, raw
            otherwise) of the touch, or of the sweep's last sample; None = no contact
            within the travel.
        points: sweeps only: (M, 2) m, map frame, sample positions relative to the first
            touch (commanded path positions), in order.
        heights: sweeps only: (M,) m, the samples' heights (same datum as ``height``).
        dropped: sweeps only: the sweep ended because the tip fell into a hole (the last
            sample is after the drop).
        point: optional measured (2,) position of a touch relative to the first touch (the
            methods use the commanded displacement, as the paper does).
    """

    height: float | None
    points: np.ndarray | None = None
    heights: np.ndarray | None = None
    dropped: bool = False
    point: np.ndarray | None = None


@dataclass
class TouchRecord:
    """One executed touch as the method saw it (for plots and diagnostics)."""

    request: TouchRequest
    outcome: TouchOutcome
    label: int


class Method:
    """Base class. Subclasses implement :meth:`_propose` and :meth:`_observe`."""

    name = "base"
    #: False for methods that need the base height (heights in the map datum).
    works_without_base_height = False
    #: True for methods that decide the hole by registration when the goal's height class
    #: holds other cells (``FeltMap.goal_unique`` False); the others refuse such maps.
    handles_shared_goal_height = False

    def __init__(
        self,
        region_map,
        *,
        max_touches: int = 100,
        base_height_known: bool = True,
        seed: int | None = None,
        yaw_min: float = 0.0,
        yaw_max: float = 0.0,
        yaw_bins: int = 0,
    ):
        # A known yaw (the action goal's defaults) is accepted by every method; an unknown
        # yaw range is for methods that model it (docs/ARCHITECTURE.md, "Unknown yaw"), which
        # route around this class.
        if yaw_min != 0 or yaw_max != 0 or yaw_bins not in (0, 1):
            raise ValueError(
                f"method '{self.name}' assumes a known yaw (yaw_min = yaw_max = 0, "
                f"yaw_bins 0 or 1), got [{yaw_min}, {yaw_max}] in {yaw_bins} bins"
            )
        if not isinstance(max_touches, (int, np.integer)) or max_touches < 1:
            raise ValueError(f"max_touches must be a positive integer, got {max_touches!r}")
        if not base_height_known and not self.works_without_base_height:
            raise ValueError(
                f"method '{self.name}' needs the base height "
                "(base_height_known=True); use alg2 when it is unknown"
            )
        self.map = region_map
        self.felt = region_map.felt()
        if self.felt.goal_height_shared and not self.handles_shared_goal_height:
            raise ValueError(
                f"method '{self.name}' decides the hole by its height, but on map "
                f"'{region_map.name}' other cells read the goal's height too "
                f"({self.felt.label_name(self.felt.goal_label)}); use alg1, alg2 or "
                "probabilistic, which decide it by registration"
            )
        self.max_touches = int(max_touches)
        self.base_height_known = bool(base_height_known)
        self.rng = np.random.default_rng(seed)
        self.touches = 0
        self.done = False
        self.found = False
        self.status = "searching"  # "found", "inconsistent", "max_touches", "exhausted"
        self.history: list[TouchRecord] = []
        self._pending: TouchRequest | None = None
        self._found_at = None

    # ------------------------------------------------------------ public interface
    def propose(self) -> TouchRequest:
        """The next touch (or sweep); the first is the zero displacement."""
        if self.done:
            raise RuntimeError(f"method '{self.name}' is done ({self.status}); nothing to propose")
        if self._pending is None:
            self._pending = TouchRequest.touch((0.0, 0.0)) if self.touches == 0 else self._propose()
        return self._pending

    def update(self, request: TouchRequest, outcome: TouchOutcome) -> None:
        """Take the outcome of ``request`` (the last proposal). Bad input changes nothing."""
        if self.done:
            raise RuntimeError(f"method '{self.name}' is done ({self.status})")
        if not _same_request(request, self._pending):
            raise ValueError("update() must be given the request returned by the last propose()")
        request = self._pending
        outcome = _checked(request, outcome)
        label = self.felt.classify(outcome.height) if self.base_height_known else EDGE
        self._pending = None
        self.touches += 1
        label = self._observe(request, outcome, label)
        self.history.append(TouchRecord(request, outcome, label))
        if not self.done and self.touches >= self.max_touches:
            self._finish("max_touches")

    @property
    def last_label(self) -> int | None:
        """Felt label of the last touch (:data:`EDGE` = inconsistent), None before the first."""
        return self.history[-1].label if self.history else None

    def last_region(self) -> str:
        """Name of the last touch's region ("" before the first, "inconsistent" if none)."""
        lab = self.last_label
        return "" if lab is None else self.felt.label_name(lab)

    def estimate(self) -> np.ndarray:
        """(2,) m, map frame: predicted hole position relative to the first touch."""
        if self._found_at is not None:
            return np.array(self._found_at, dtype=float)
        return self._estimate()

    def candidate_area(self) -> float:
        """m^2 of first-touch hypotheses still consistent."""
        raise NotImplementedError

    def candidate_mask(self) -> np.ndarray:
        """(H, W) bool: cells still considered for the first touch (for plots/belief topic)."""
        raise NotImplementedError

    def belief(self) -> np.ndarray:
        """(H, W) float, sums to 1: probability that the first touch landed in each cell."""
        m = self.candidate_mask().astype(float)
        s = m.sum()
        return m / s if s > 0 else m

    @property
    def base_height_resolved(self) -> bool:
        return self.base_height_known

    def yaw_estimate(self) -> tuple[float, float]:
        """(yaw, std) rad about the map normal; 0 for a method that works with the given
        orientation (methods with yaw hypotheses estimate it, docs/ARCHITECTURE.md)."""
        return 0.0, 0.0

    # ------------------------------------------------------------ helpers for subclasses
    def _propose(self) -> TouchRequest:
        raise NotImplementedError

    def _observe(self, request: TouchRequest, outcome: TouchOutcome, label: int) -> int:
        """Update the state; return the label to record for this touch."""
        raise NotImplementedError

    def _estimate(self) -> np.ndarray:
        raise NotImplementedError

    def _finish(self, status: str, found_at=None) -> None:
        self.done = True
        self.status = status
        if status == "found":
            self.found = True
            self._found_at = np.asarray(found_at, dtype=float)

    def shift_of(self, d) -> np.ndarray:
        """(2,) m map-frame [x, y] displacement -> (2,) int cell shift [drow, dcol]."""
        d = np.asarray(d, dtype=float)
        return np.rint(d[..., ::-1] / self.map.resolution).astype(np.int64)

    def displacement_of(self, shift) -> np.ndarray:
        """(2,) int cell shift [drow, dcol] -> (2,) m map-frame [x, y] displacement."""
        s = np.asarray(shift, dtype=float)
        return s[..., ::-1] * self.map.resolution

    def _hole_of_cells(self, cells, weights=None, fallback=None) -> np.ndarray:
        """(2,) m: the hole position relative to the first touch predicted by first-touch
        hypotheses ``cells`` (N, 2) [row, col], averaged with ``weights``: goal centroid
        minus the cell's centre. Reported once the hole is found: noise-free the truth is
        uniform over the survivors, so their mean has the least expected squared error,
        where the touch that entered the hole can be a goal radius from the centre.
        ``fallback`` (2,) m when there is no survivor."""
        cells = np.asarray(cells).reshape(-1, 2)
        w = None if weights is None else np.asarray(weights, float).reshape(-1)
        if len(cells) == 0 or (w is not None and not w.sum() > 0):
            return np.asarray(fallback, float)
        xy = self.map.xy_of_cells(cells)
        return self.map.goal_centroid() - np.average(xy, axis=0, weights=w)

    def _half_goal_disk(self) -> np.ndarray:
        """(K, 2) cell offsets within half the felt goal's equivalent radius: aims closer
        than that to a touch already made would repeat it (for a near-flat belief)."""
        r = 0.5 * np.sqrt(self.felt.goal_area() / np.pi) / self.map.resolution
        k = int(np.floor(r))
        ii, jj = np.mgrid[-k : k + 1, -k : k + 1]
        return np.argwhere(ii**2 + jj**2 <= max(r * r, 0.25)) - k

    def _goal_shift_from(self, cell) -> np.ndarray:
        """Cell shift from hypothesis ``cell`` to the goal target p_g (Alg. 1 step 3)."""
        return self.felt.goal_target_cell() - np.asarray(cell)


def _same_request(a, b) -> bool:
    """The pending request itself, or an equal one (e.g. rebuilt when replaying a log)."""
    if b is None or not isinstance(a, TouchRequest):
        return False
    return a is b or (
        a.kind == b.kind
        and np.shape(a.points) == np.shape(b.points)
        and np.allclose(a.points, b.points, rtol=0, atol=1e-12)
    )


def _checked(request: TouchRequest, outcome: TouchOutcome) -> TouchOutcome:
    if not isinstance(outcome, TouchOutcome):
        raise TypeError(f"outcome must be a TouchOutcome, got {type(outcome).__name__}")
    if outcome.height is not None and not np.isfinite(float(outcome.height)):
        raise ValueError(f"contact height must be finite, got {outcome.height}")
    if request.kind == SWEEP:
        if outcome.points is None or outcome.heights is None:
            raise ValueError("a sweep outcome needs sample points and heights")
        pts = np.asarray(outcome.points, dtype=float).reshape(-1, 2)
        hs = np.asarray(outcome.heights, dtype=float).reshape(-1)
        if pts.shape[0] != hs.shape[0]:
            raise ValueError(f"sweep outcome: {pts.shape[0]} points but {hs.shape[0]} heights")
        if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(hs))):
            raise ValueError("sweep outcome samples must be finite")
        outcome = TouchOutcome(outcome.height, pts, hs, bool(outcome.dropped), outcome.point)
    return outcome


class CandidateSetMethod(Method):
    """A method whose belief is a deterministic set S of first-touch cells in
    ``self.candidates`` (a :class:`~touch_localizer.methods.candidate_set.CandidateSet`,
    None before the first touch): Algorithm 1 and Algorithm 2 (paper, Sec. 3.1-3.2)."""

    candidates = None
    #: (H, W) bool: hypotheses p_e whose goal touch read the goal's (shared) height without
    #: proving the hole; not aimed from again (None while the goal's height is unique).
    _tried = None

    def _aim_cell(self) -> np.ndarray:
        """p_e for the next move p_g - p_e (Alg. 1 steps 2-3), skipping tried hypotheses."""
        if self._tried is None:
            return self.candidates.estimate_cell()
        p = self.candidates.estimate_cell(exclude=self._tried)
        if p is None:  # every survivor was tried: aim from where the best split comes
            p = self.felt.goal_target_cell() - self._splitting_shift()
        return p

    #: Random candidate touches scored when every survivor was tried.
    SPLIT_CANDIDATES = 64

    def _splitting_shift(self) -> np.ndarray:
        """A cell shift that decides the hole for every survivor if one of the candidates
        does, else the one whose largest outcome (the height class read: the goal and the
        faces at its height read alike) keeps the fewest survivors. Candidates: the goal
        seen from random survivors, and random shifts."""
        cells = self.candidates.cells()
        n, k = len(cells), self.SPLIT_CANDIDATES
        h, w = self.felt.shape
        shifts = np.concatenate(
            [
                self.felt.goal_target_cell() - cells[self.rng.integers(n, size=k)],
                self.rng.integers([-h, -w], [h, w], size=(k, 2)),
            ]
        )
        pts = cells[None, :, :] + shifts[:, None, :]  # (K, N, 2)
        in_goal = self.felt.goal_at_cells(pts)
        decide = np.flatnonzero(in_goal.all(axis=1))
        if decide.size:
            return shifts[decide[0]]
        out = self._predicted_outcomes(cells, pts)
        values = np.unique(out)
        largest = (out[:, :, None] == values[None, None, :]).sum(axis=1).max(axis=1)
        return shifts[int(np.argmin(largest))]

    def _predicted_outcomes(self, cells, pts) -> np.ndarray:
        """(K, N) int: the outcome class each hypothesis ``cells`` (N, 2) predicts for touches
        at ``pts`` (K, N, 2): the felt label (a method whose test is not the label overrides
        it, e.g. Algorithm 2's height rise)."""
        return self.felt.labels_at_cells(pts)

    def _goal_proven(self, shift) -> bool:
        """The decision-region rule (as infogain's): every surviving hypothesis puts a touch
        at cell ``shift`` in the felt goal component. Needed when the goal's height class
        holds other cells, where the height alone does not prove the hole."""
        return self.candidates.goal_mass(shift) >= 1.0

    def _mark_tried(self, cell) -> None:
        """p_e and the hypotheses within half the goal's radius of it: their aims would
        repeat the touch just made."""
        if self._tried is None:
            self._tried = np.zeros(self.felt.shape, dtype=bool)
            self._tried_disk = self._half_goal_disk()
        cells = np.asarray(cell) + self._tried_disk
        ok = self.map.in_grid(cells)
        self._tried[cells[ok, 0], cells[ok, 1]] = True

    def candidate_area(self) -> float:
        return 0.0 if self.candidates is None else self.candidates.area()

    def candidate_mask(self) -> np.ndarray:
        if self.candidates is None:
            return np.ones(self.felt.shape, dtype=bool)
        return self.candidates.mask()
