"""The n largest masses of a belief's support, chosen the same way on every machine.

np.argpartition's choice among equal masses depends on its implementation (numpy
dispatches it by the CPU's SIMD width), and after the second touch of the unknown-yaw
benchmark ~2 M of 3 M hypotheses tie at the maximum: the same seed gave other trials on an
AVX2 machine than on an AVX-512 one (docs/benchmarks.md, the unknown-yaw update).
"""

from __future__ import annotations

import numpy as np


def top_masses(mass: np.ndarray, n: int) -> np.ndarray:
    """Ascending indices of ``n`` of the largest masses. The n-th largest VALUE is unique
    whatever the algorithm, so: every mass above it, then the ties at it taken evenly
    spread over their indices (not the first ones: the flat order is bin, row, column, and
    the paper's move uses their centroid, StackBelief.estimate_move)."""
    size = mass.size
    if n >= size:
        return np.arange(size)
    at, values = _at_or_above_nth(mass, n)
    if values is None:  # n or more tie at the largest mass: it is the n-th largest
        above, tied = at[:0], at
    else:
        v = np.partition(values, values.size - n)[values.size - n]
        above, tied = at[values > v], at[values == v]
    need = n - above.size
    # need <= tied.size points spaced >= 1 apart: distinct after truncation
    pick = tied[np.linspace(0, tied.size - 1, need).astype(np.intp)]
    return np.sort(np.concatenate([above, pick]))


#: Every SAMPLE_STRIDE-th mass estimates the cut (see :func:`_at_or_above_nth`).
SAMPLE_STRIDE = 64


def _at_or_above_nth(mass: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray | None]:
    """(indices, masses) of a subset holding every mass >= the n-th largest, in index
    order (masses None: the subset is the n or more that tie at the largest mass). The
    subset is the masses at or above a cut that a strided sample puts at about 2n of them
    (one pass; the selection then runs on thousands instead of millions), or all of them
    when fewer than n pass the cut. Exact either way: the n-th largest of the subset is the
    n-th largest of all."""
    sample = mass[::SAMPLE_STRIDE]
    rank = min(sample.size, 2 * n // SAMPLE_STRIDE + 1)
    if mass.size > 8 * n and rank < sample.size:
        cut = np.partition(sample, sample.size - rank)[sample.size - rank]
        if cut == mass.max():  # the largest value is tied throughout: most pass the cut
            at = np.flatnonzero(mass == cut)
            if at.size >= n:
                return at, None
        else:
            at = np.flatnonzero(mass >= cut)
            if at.size >= n:
                return at, mass[at]
    return np.arange(mass.size), mass
