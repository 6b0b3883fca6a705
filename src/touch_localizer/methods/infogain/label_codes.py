"""Compiled kernels of the unknown-yaw update: each hypothesis's code of touched labels.

``shifted_labels.summed_over_shifts`` gives hypothesis i the code whose bit k says whether
the padded label it reads at distinct shift k is one of the touched labels, and looks the
likelihood up by code. With an unknown yaw a touch codes about 3 M hypotheses at 20 shifts
(stepped_block, 36 bins); the numpy form of that (one gather and four byte passes per shift
and hypothesis) was most of a touch's update. Here one pass over the hypotheses reads each
hypothesis's labels, forms its code in registers and reads the code's sum, made the first
time the code occurs with the same float operations in the same order (numba, compiled
once per machine and cached beside this file), so the likelihood is the same bit for bit.

numba is imported when padded planes are first built (``PaddedLabels``, while a method
prepares), not with this package: the nodes and CLIs that never update a large belief do
not pay its import and compile time.
"""

from __future__ import annotations

from functools import cache

import numpy as np

#: Most distinct shifts of one touch (a table of 2^K sums: 8 MB at 20, the paper's N_d).
MAX_CODE_BITS = 20


@cache
def compiled_kernel():
    """The compiled kernel of :func:`summed_by_code` (imports numba, then compiles it or
    loads it from the cache: about 1 s on first use in a process)."""
    import numba

    @numba.njit(cache=True, nogil=True)
    def kernel(planes, distance, p, base, offsets, reach, bit_of, rest, mid, bits, adds, start):
        out = np.empty(p.size)
        value = np.empty(1 << adds.size)  # value[c] once the code c first occurs
        seen = np.zeros(1 << adds.size, np.uint8)
        for i in range(p.size):
            q = base + p[i]
            d, here = np.int64(distance[q + mid]), (planes[q + mid] & bits) != 0
            c, k = 0, 0
            while k < offsets.size and reach[k] >= d:  # the offsets d may not cover
                c |= np.int64((planes[q + offsets[k]] & bits) != 0) << bit_of[k]
                k += 1
            if here:  # the rest lie nearer than d to the middle: they read its label
                c |= rest[k]
            if not seen[c]:  # the whole-plane order of additions, once per code
                v = start
                for j in range(adds.size):
                    v += ((c >> j) & 1) * adds[j]
                value[c] = v
                seen[c] = 1
            out[i] = value[c]
        return out

    return kernel


def summed_by_code(
    planes: np.ndarray,
    distance: np.ndarray,
    p: np.ndarray,
    base: int,
    row: int,
    shifts: np.ndarray,
    bit_of: np.ndarray,
    mid: np.ndarray | None,
    bits: int,
    adds: np.ndarray,
    start: float,
) -> np.ndarray:
    """(n,) float64: for the hypotheses at flat padded indices ``base + p`` (n,) int64,
    ``start`` plus, for k in order, ``adds[k]`` where bit k of the hypothesis's code is set
    (the whole-plane likelihood's float operations in its order). Bit ``bit_of[j]`` of the
    code is set where the hypothesis's label at cell shift ``shifts[j]`` (rows of ``row``
    cells) is one of the label ``bits``.

    ``distance`` at a cell is the chessboard radius within which every cell has its label
    (PaddedLabels). So a hypothesis reads the label at the shift ``mid`` (one on the planes,
    or None) at every shift nearer to ``mid`` than the distance there, and only the others
    are read: none for most hypotheses, those farther from every label edge than the
    shifts' spread. Every shift must stay on the planes.
    """
    if len(adds) > MAX_CODE_BITS:
        raise ValueError(f"at most {MAX_CODE_BITS} distinct shifts, got {len(adds)}")
    shifts = np.asarray(shifts, np.int64).reshape(-1, 2)
    bit_of = np.asarray(bit_of, np.int64)
    if mid is None:  # no middle label to share: every shift is read (256 > any distance)
        reach, at_mid = np.full(len(shifts), 256), 0
    else:
        reach = np.abs(shifts - np.asarray(mid, np.int64)).max(axis=1)
        at_mid = int(mid[0]) * row + int(mid[1])
    order = np.argsort(-reach, kind="stable")  # farthest first: the loop stops early
    masks = np.left_shift(1, bit_of[order])
    # rest[k]: the bits of the shifts from the k-th on (farthest first)
    rest = np.concatenate([np.cumsum(masks[::-1])[::-1], [0]]).astype(np.int64)
    return compiled_kernel()(
        planes,
        distance,
        np.ascontiguousarray(p, np.int64),
        np.int64(base),
        np.ascontiguousarray(shifts[order, 0] * row + shifts[order, 1]),
        np.ascontiguousarray(reach[order], np.int64),
        np.ascontiguousarray(bit_of[order]),
        rest,
        np.int64(at_mid),
        np.uint8(bits),
        np.ascontiguousarray(adds, np.float64),
        np.float64(start),
    )
