"""The belief over (yaw class, first-touch cell) hypotheses, and its per-touch update.

Deterministic (Algorithm 1 / 2, noise-free): the belief is uniform over the consistent set
S(k) and each touch keeps S(k+1) = {q in S(k): outcome(q, q + d) = t} (paper, Alg. 1 step 4;
Alg. 2 for the unknown base height, where the outcome is the height-difference class).

Probabilistic (paper, "probabilistic registration"): the displacement length is uncertain,
d_n = s_n d with scale weights w_n (length ~ N(|d|, sigma_rel |d|), N_d bins); the update is
the marginalisation P'(q) = P(q) * max(floor, sum_n w_n [outcome(q, q + s_n d) = t]),
normalised, the floor keeping one wrong reading from wiping out the truth. Cells whose mass
falls below ``prune`` x the largest are dropped (after about log(prune) / log(floor)
contradicting touches), which bounds the cost of the updates.

Arrays: belief (Y, H, W) float64 on the canvas of a :class:`HypothesisStack`; displacements
in cells (row, col) of that canvas. The likelihood is gathered at the support, or built by
shifting whole planes (``plane_likelihood``) when the support is a large part of the stack.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.felt_map import rises_agree
from touch_localizer.core.grid_index import unflatten
from touch_localizer.methods.hypotheses import HypothesisModel
from touch_localizer.methods.infogain.argmax_move import argmax_move
from touch_localizer.methods.infogain.hypothesis_stack import HypothesisStack
from touch_localizer.methods.infogain.label_codes import MAX_CODE_BITS, normalised_above
from touch_localizer.methods.infogain.outcomes import OutcomeTable
from touch_localizer.methods.infogain.plane_likelihood import (
    dense_likelihood,
    label_answers,
    support_likelihood,
)
from touch_localizer.methods.infogain.scoring import touched_labels
from touch_localizer.methods.infogain.shifted_labels import summed_over_shifts, touched_flags
from touch_localizer.methods.length_bins import length_bins


def displacement_scales(n_d: int, sigma_rel: float) -> tuple[np.ndarray, np.ndarray]:
    """(scales, weights): N_d relative displacement lengths and their Gaussian weights
    (:func:`~touch_localizer.methods.length_bins.length_bins` about 1).

    sigma_rel is the standard deviation of the length as a fraction of |d|; n_d = 1 or
    sigma_rel = 0 gives the deterministic model (one scale, 1).
    """
    if int(n_d) < 1:
        raise ValueError(f"n_d must be >= 1, got {n_d}")
    if not np.isfinite(sigma_rel) or sigma_rel < 0:
        raise ValueError(f"sigma_rel must be >= 0, got {sigma_rel}")
    return length_bins(1.0, sigma_rel, int(n_d))


class StackBelief(HypothesisModel):
    """Belief over the hypotheses of a stack; see the module docstring."""

    def __init__(
        self,
        stack: HypothesisStack,
        table: OutcomeTable,
        probabilistic: bool = False,
        n_d: int = 20,
        sigma_rel: float = 0.1,
        floor: float = 1e-3,
        prune: float = 1e-9,
    ):
        if probabilistic and not 0.0 < floor < 1.0:
            raise ValueError(f"floor must be in (0, 1), got {floor}")
        self.stack = stack
        self.table = table
        self.probabilistic = bool(probabilistic)
        self.scales, self.scale_weights = (
            displacement_scales(n_d, sigma_rel) if probabilistic else (np.ones(1), np.ones(1))
        )
        self.floor = float(floor)
        self.prune = float(prune)
        self.support = self.mass = None  # set by start()
        self._belief = None  # the dense belief, built when asked for (see belief)
        self.first_class = None
        self._pidx = self._pidx_of = None  # padded indices of the support (shifted_labels)
        self._owned = None  # a support only this belief holds, with its _pidx (_normalise)

    @property
    def belief(self) -> np.ndarray | None:
        """(Y, H, W) float64 belief (None before :meth:`start`): ``mass`` at ``support``, 0
        elsewhere. Built when asked for and kept until the next update: the updates and the
        argmax move work on the support alone, and with millions of hypotheses rewriting the
        dense array costs as much as a likelihood. Do not modify."""
        if self._belief is None and self.support is not None:
            self._belief = np.zeros(self.stack.labels.shape)
            self._belief.reshape(-1)[self.support] = self.mass
        return self._belief

    # ------------------------------------------------------------------ updates
    def start(self, first_label: int | None) -> None:
        """Initialise from the first touch: its label (known base), or None (unknown base:
        every face is possible, Algorithm 2's one set per region)."""
        support, mass, total = self.stack.first_touch_prior(first_label)
        if total <= 0:
            raise ValueError(
                f"no hypothesis is consistent with a first touch on label {first_label}"
            )
        # the prior's nonzero cells per first label are cached with the stack: only they
        # are written (the same floats as normalising the whole masked prior in place)
        self.support = support
        self.mass = np.asarray(mass / total, float)
        if self.mass.ndim == 0:
            self.mass = np.full(support.size, self.mass)
        self._belief = None
        self._marginal = None
        self._pidx = self.stack.first_touch_index(first_label)
        self._pidx_of = None if self._pidx is None else support
        self._owned = None  # support and padded indices are the stack's cached ones
        self.first_class = first_label

    def likelihood(
        self,
        flat: np.ndarray,
        disp_cells: np.ndarray,
        outcome: int,
        goal_faces: np.ndarray | None = None,
    ) -> np.ndarray:
        """(N,) P(outcome | hypotheses flat) for a touch at disp_cells (2,), mixed over scales.

        goal_faces: (n_labels,) bool, unknown base height only: the first-touch faces for
        which a touch in the goal would have read the observed height difference (such
        hypotheses explain the reading too).
        """
        disp = np.asarray(disp_cells, float)[None, :] * self.scales[:, None]  # (S, 2)
        touched = touched_labels(
            self.stack.labels, self.stack.outside_label, flat, disp, self.stack.bin_scale
        )  # (S, N)
        face = self.stack.labels.reshape(-1)[flat]
        cls = self.table.outcome_of[face[None, :], touched]
        ok = cls == outcome
        if goal_faces is not None:
            ok |= (touched == self.stack.goal_label) & goal_faces[face][None, :]
        return self.scale_weights @ ok

    def dense_likelihood(
        self, disp_cells: np.ndarray, outcome: int, goal_faces: np.ndarray | None = None
    ) -> np.ndarray:
        """(Y, H, W) likelihood of every hypothesis by shifting whole planes
        (``plane_likelihood.dense_likelihood``); same values as :meth:`likelihood`."""
        return dense_likelihood(
            self.stack,
            self.table.outcome_of,
            self.scales,
            self.scale_weights,
            disp_cells,
            outcome,
            goal_faces,
        )

    def support_likelihood(self, disp_cells: np.ndarray, outcome: int) -> np.ndarray | None:
        """(N,) the values of :meth:`dense_likelihood` at the support, bit for bit, without
        building the (Y, H, W) float array (``plane_likelihood.support_likelihood``); None
        where that shortcut does not apply."""
        return support_likelihood(
            self.stack,
            self.table.outcome_of,
            self.scales,
            self.scale_weights,
            self.support,
            disp_cells,
            outcome,
        )

    def _gather_index(self) -> tuple | None:
        """(padded planes, padded indices of the support, (Y + 1,) bin bounds in it), or
        None when the stack has no padded planes."""
        padded = self.stack.padded_labels()
        if padded is None:
            return None
        if self._pidx_of is not self.support:
            self._pidx, self._pidx_of = padded.index(self.support), self.support
        Y, H, W = self.stack.labels.shape
        return padded, self._pidx, np.searchsorted(self.support, np.arange(Y + 1) * (H * W))

    def gathered_likelihood(
        self, disp_cells: np.ndarray, outcome: int, mass: np.ndarray | None = None, out=None
    ) -> np.ndarray | tuple | None:
        """(N,) the values of :meth:`dense_likelihood` at the support, bit for bit, coded run
        by run along the padded planes' rows (``shifted_labels.summed_over_shifts``); None
        when the outcome depends on the first face, the stack has no padded planes or
        there are more than MAX_CODE_BITS scales. With ``mass`` (N,): (the unnormalised
        posterior ``mass * max(likelihood, floor)`` (the floor only for the probabilistic
        belief), its largest value), made in the same pass, in ``out`` if given (it may be
        ``mass``)."""
        oc = self.table.outcome_of
        codes = np.all(oc == oc[:1]) and len(self.scales) <= MAX_CODE_BITS
        at = self._gather_index() if codes else None
        if at is None:
            return None
        lut, off, step = label_answers(oc, self.stack, outcome)
        d, ws = np.asarray(disp_cells, float), self.scale_weights
        floor = self.floor if self.probabilistic and mass is not None else -np.inf
        values, top = summed_over_shifts(
            *at, d, self.scales, ws, self.stack.bin_scale, lut != bool(off), off * ws.sum(),
            step, mass, floor, out,
        )  # fmt: skip
        return values if mass is None else (values, top)

    def gathered_mixture(self, disp_cells: np.ndarray, outcome: int) -> np.ndarray | None:
        """(N,) the values of :meth:`likelihood` at the support (no goal faces), the touched
        labels gathered from the padded planes; None where :meth:`gathered_likelihood` is."""
        oc = self.table.outcome_of
        at = self._gather_index() if np.all(oc == oc[:1]) else None
        if at is None:
            return None
        d = np.asarray(disp_cells, float)
        lut = oc[0] == outcome
        ok = touched_flags(*at, d, self.scales, self.stack.bin_scale, lut, self.stack.outside_label)
        return self.scale_weights @ ok

    def height_likelihood(
        self, flat: np.ndarray, disp_cells: np.ndarray, dz: float, tolerance: float
    ) -> np.ndarray:
        """(N,) unknown base height, exact test on felt heights (as the core's alg2): a
        hypothesis q explains a reading dz above the first touch when
        |felt(q + s d) - felt(q) - dz| <= tolerance, mixed over scales."""
        st = self.stack
        disp = np.asarray(disp_cells, float)[None, :] * self.scales[:, None]
        touched = touched_labels(st.heights, st.outside_height, flat, disp, st.bin_scale)  # (S, N)
        here = st.heights.reshape(-1)[flat]
        return self.scale_weights @ rises_agree(touched - here[None, :], dz, tolerance)

    def update(
        self,
        disp_cells: np.ndarray,
        outcome: int | None,
        goal_faces: np.ndarray | None = None,
        dz: float | None = None,
        tolerance: float = 0.0,
    ) -> None:
        """Fold in one touch: displacement (2,) cells, observed outcome class (None:
        no usable reading, which only the probabilistic belief survives: it is ignored
        there, and refused by the deterministic one); goal_faces: see :meth:`likelihood`;
        dz (unknown base height, with the stack's felt heights): the reading's height above
        the first touch, tested exactly by :meth:`height_likelihood` instead of by class."""
        if outcome is None:
            if self.probabilistic:
                return
            raise ValueError("a reading that matches no region cannot update a deterministic set")
        new = self._posterior(disp_cells, outcome, goal_faces, dz, tolerance)
        if new is None:
            lik = self._likelihood_of(disp_cells, outcome, goal_faces, dz, tolerance)
            # in place: with millions of hypotheses each temporary costs a pass over RAM
            if self.probabilistic:
                np.maximum(lik, self.floor, out=lik)
            new = np.multiply(self.mass, lik, out=lik), None
        self._normalise(*new)

    def _posterior(self, disp_cells, outcome, goal_faces, dz, tolerance) -> tuple | None:
        """(mass times the floored likelihood, its largest value) made in the likelihood's
        pass (a large support with padded planes), or None."""
        if goal_faces is not None or (dz is not None and self.stack.heights is not None):
            return None
        if self.support.size * 40 <= self.stack.labels.size:
            return None
        # the probabilistic belief's posterior over its masses (a 24 MB array less to
        # allocate): its floor keeps the sum positive, so the update cannot fail after it
        out = self.mass if self.probabilistic else None
        return self.gathered_likelihood(disp_cells, outcome, mass=self.mass, out=out)

    def _likelihood_of(self, disp_cells, outcome, goal_faces, dz, tolerance) -> np.ndarray:
        """(N,) the likelihood of the touch at the support (see :meth:`update`), a new array."""
        support = self.support
        same_rows = goal_faces is None and np.all(
            self.table.outcome_of == self.table.outcome_of[:1]
        )
        if dz is not None and self.stack.heights is not None:
            return self.height_likelihood(support, disp_cells, dz, tolerance)
        if support.size * 40 > self.stack.labels.size:
            # a large support: the whole-plane values (a gather costs ~20 x a slice op per cell)
            lik = self.gathered_likelihood(disp_cells, outcome) if same_rows else None
            if lik is None and same_rows:
                lik = self.support_likelihood(disp_cells, outcome)
            if lik is None:
                lik = self.dense_likelihood(disp_cells, outcome, goal_faces).reshape(-1)[support]
            return lik
        lik = self.gathered_mixture(disp_cells, outcome) if same_rows else None
        if lik is None:
            lik = self.likelihood(support, disp_cells, outcome, goal_faces)
        return lik

    def _normalise(self, new: np.ndarray, top: float | None) -> None:
        """The belief from ``new`` (N,), mass times likelihood at the support (changed in
        place), and its largest value (None: not known yet): normalised, the hypotheses
        below ``prune`` x the largest mass dropped (the probabilistic belief) or those
        without mass (the deterministic one), normalised again. With padded planes in one
        compiled pass (``label_codes.normalised_above``), the floats of numpy's passes."""
        total = new.sum()
        if total <= 0:
            raise ValueError(
                "the touch eliminated every hypothesis: the map does not match the object"
            )
        # the largest of new / total is top / total (a correctly rounded division keeps the
        # order): the threshold of pruning the normalised masses, without a pass for it
        top = new.max() if top is None else top
        cut = self.prune * (top / total) if self.probabilistic else 0.0
        support, follows = self.support, self._pidx_of is self.support
        if self._pidx is None:  # no padded planes (nor their compiled kernels): numpy
            new /= total
            keep = new > cut
            if not keep.all():
                kept = np.flatnonzero(keep)  # one scan of the mask, then gathers
                self.support, new = support[kept], new[kept]
        else:
            pidx = self._pidx if follows else None
            # compacted in place once the support is the belief's own (not the first touch's,
            # cached with the stack, nor one set from outside)
            own = follows and self._owned is support
            kept, new, self.support, pidx = normalised_above(new, total, cut, support, pidx, own)
            self._owned = self.support if kept < support.size else self._owned
            if follows:  # the padded indices follow the support
                self._pidx, self._pidx_of = pidx, self.support
        new /= new.sum()
        self.mass = new
        self._belief = None
        self._marginal = None

    # ------------------------------------------------------------------ summaries
    def marginal(self) -> np.ndarray:
        """(H, W) belief about the first-touch cell (so the hole), summed over yaw classes.
        Cached until the next update; do not modify."""
        if self._marginal is None:
            self._marginal = (
                self.belief[0].copy() if len(self.belief) == 1 else self.belief.sum(axis=0)
            )
        return self._marginal

    def goal_mass(self, shift) -> float:
        """Mass of the hypotheses whose touch at ``shift`` (2,) cells lands in the goal."""
        st = self.stack
        goal = (st.labels == st.goal_label).astype(np.uint8)
        hit = touched_labels(goal, 0, self.support, np.asarray(shift, float), st.bin_scale)
        return float(self.mass @ (hit > 0))

    def support_size(self) -> int:
        return int(self.support.size)

    def estimate_cell(self) -> np.ndarray:
        """(2,) (row, col): the paper's p_e. Deterministic: the member cell nearest the
        centroid of the set (Alg. 1 step 2); probabilistic: argmax P."""
        marg = self.marginal()
        W = marg.shape[1]
        if self.probabilistic:
            k = int(np.argmax(marg))
            return np.array(unflatten(k, marg.shape), float)
        rows, cols = marg.sum(axis=1), marg.sum(axis=0)
        tot = rows.sum()
        cr, cc = rows @ np.arange(marg.shape[0]) / tot, cols @ np.arange(W) / tot
        # nearest member: search a window that grows until it holds one (usually at once)
        H = marg.shape[0]
        rad = 2
        while True:
            r0, r1 = max(0, int(cr) - rad), min(H, int(cr) + rad + 2)
            c0, c1 = max(0, int(cc) - rad), min(W, int(cc) + rad + 2)
            rr, ccs = np.nonzero(marg[r0:r1, c0:c1] > 0)
            if rr.size or (r0 == 0 and c0 == 0 and r1 == H and c1 == W):
                break
            rad *= 2
        d2 = (rr + r0 - cr) ** 2 + (ccs + c0 - cc) ** 2
        k = int(np.argmin(d2))
        # a member nearer than the window's edge is the nearest of all
        if np.sqrt(d2[k]) > rad and not (r0 == 0 and c0 == 0 and r1 == H and c1 == W):
            rr, ccs = np.nonzero(marg > 0)
            r0 = c0 = 0
            d2 = (rr - cr) ** 2 + (ccs - cc) ** 2
            k = int(np.argmin(d2))
        return np.array([rr[k] + r0, ccs[k] + c0], float)

    def estimate_move(
        self, tried: np.ndarray | None = None, tried_radius: float = 0.0
    ) -> np.ndarray:
        """(2,) cells (row, col): the commanded displacement that reaches the hole under the
        estimate, (p_g - p_e) / s (s the displacement scale of the estimate's bin(s); 1
        without scale hypotheses). The paper's move (Algorithm 1 step 3).

        Probabilistic: p_e = argmax P, skipping hypotheses whose move lies within
        ``tried_radius`` cells of a move in ``tried`` (K, 2)
        (``methods.infogain.argmax_move``).
        """
        if not self.probabilistic:
            g = self.stack.goal_rc
            return (g - self.estimate_cell()) / self.stack.scale_estimate(self.belief)
        return argmax_move(self, tried, tried_radius)

    def candidate_area(self) -> float:
        """m^2 of cells that still hold the hole (deterministic: the set; probabilistic: the
        smallest set of cells holding 99 % of the mass)."""
        marg = self.marginal().reshape(-1)
        if not self.probabilistic:
            n = np.count_nonzero(marg)
        else:
            v = np.sort(marg[marg > 0])[::-1]
            n = int(np.searchsorted(np.cumsum(v), 0.99 * v.sum()) + 1)
        return float(n * self.stack.resolution**2)
