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
    v = np.partition(mass, size - n)[size - n]
    above = np.flatnonzero(mass > v)
    tied = np.flatnonzero(mass == v)
    need = n - above.size
    # need <= tied.size points spaced >= 1 apart: distinct after truncation
    pick = tied[np.linspace(0, tied.size - 1, need).astype(np.intp)]
    return np.sort(np.concatenate([above, pick]))
