"""The probabilistic argmax move over a stack belief's support (paper, Algorithm 1 step 3,
with P in place of the consistent set): p_e = argmax P, the move (p_g - p_e) / s.

With an uncertain displacement length a miss barely lowers P(p_e), so plain argmax can
repeat a touch; as the core's probabilistic method does, hypotheses whose move lies within
the tried radius of an aim already tried are skipped. The candidates are the 4096 largest
masses (``top_masses``); when every one of them was aimed at, the rest of the support is
searched (the argmax over the untried hypotheses), and only when every hypothesis was aimed
at is a tried aim repeated. Repeating one as soon as the 4096 were exhausted sent 6 of 500
unknown-yaw benchmark trials round a few dozen aims until the 3000-touch limit
(docs/benchmarks.md).
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.grid_index import bins_of_flat, cells_of_flat
from touch_localizer.methods.infogain.top_masses import top_masses

#: The largest masses considered first.
CANDIDATES = 4096
#: Moves tested against the tried aims at a time (bounds the (n, K) distance array).
CHUNK_ELEMENTS = 1 << 22


def argmax_move(belief, tried: np.ndarray | None, tried_radius: float) -> np.ndarray:
    """(2,) cells: the move of the largest-mass hypothesis of ``belief`` (a probabilistic
    StackBelief) not aimed at yet; among near-ties (within 1e-9) the one nearest their
    centroid. tried: (K, 2) moves already made (an aim tried again counts once)."""
    aims = None
    if tried is not None and len(tried) and tried_radius > 0:
        aims = np.unique(np.asarray(tried, float).reshape(-1, 2), axis=0)
    top = top_masses(belief.mass, min(belief.support.size, CANDIDATES))
    ok = _untried(belief, top, aims, tried_radius)
    if not ok.any() and top.size < belief.support.size:  # all aimed at: the untried rest
        top = np.arange(belief.support.size)
        ok = _untried(belief, top, aims, tried_radius)
    if not ok.any():  # every hypothesis was aimed at: the best again
        ok[:] = True
    m = belief.mass[top]
    best = m[ok].max()
    rc, moves = _moves(belief, top[ok & (m >= best * (1 - 1e-9))])
    c = rc.mean(axis=0)
    return moves[np.argmin(((rc - c) ** 2).sum(axis=1))]


def _moves(belief, idx) -> tuple[np.ndarray, np.ndarray]:
    """(cells (n, 2), moves (n, 2)) of the support entries ``idx``."""
    stack = belief.stack
    flat = belief.support[idx]
    shape = stack.labels.shape
    rc = cells_of_flat(flat, shape).astype(float)
    return rc, (stack.goal_rc - rc) / stack.bin_scale[bins_of_flat(flat, shape)][:, None]


def _untried(belief, idx, aims, radius) -> np.ndarray:
    """(n,) bool: the support entries ``idx`` whose move lies farther than ``radius`` from
    every aim (in chunks: the whole support can be millions of moves)."""
    ok = np.ones(len(idx), bool)
    if aims is None:
        return ok
    step = max(1, CHUNK_ELEMENTS // len(aims))
    for lo in range(0, len(idx), step):
        _, moves = _moves(belief, idx[lo : lo + step])
        d2 = ((moves[:, None, :] - aims[None]) ** 2).sum(-1)
        ok[lo : lo + step] = d2.min(axis=1) > radius**2
    return ok
