"""Compiled kernels of the unknown-yaw update: each hypothesis's code of touched labels.

``shifted_labels.summed_over_shifts`` gives hypothesis i the code whose bit k says whether
the padded label it reads at distinct shift k is one of the touched labels, and looks the
likelihood up by code. With an unknown yaw a touch codes about 3 M hypotheses at 20 shifts
(stepped_block, 36 bins); the numpy form of that (one gather and four byte passes per shift
and hypothesis) was most of a touch's update. Here one pass reads the labels and reads each
code's sum, made the first time the code occurs with the same float operations in the same
order (numba, compiled once per machine and cached beside this file), so the likelihood is
the same bit for bit.

The support is sorted, and its hypotheses lie in runs of neighbouring cells along a canvas
row (3 M hypotheses in 27 k runs on stepped_block after the first touch): along a run,
hypothesis t + 1 reads at every shift the cell right of the one hypothesis t read, so its
code differs only where one of those reads crosses a label change. A plane of each cell's
run length (how many cells from it rightwards keep its label) says where: a run's codes
cost one read per shift at its start and one per label change its shifts cross (0.2-0.5 M
per touch there), not a read per hypothesis and shift.

The same pass can multiply the belief's masses by the floored likelihood (the update's
product), and one more (``normalised_above``) divides by their sum and drops the pruned
hypotheses: the floats of numpy's passes, with one read and write of 3 M floats each
instead of five.

numba is imported when padded planes are first built (``PaddedLabels``, while a method
prepares), not with this package: the nodes and CLIs that never update a large belief do
not pay its import and compile time.
"""

from __future__ import annotations

from functools import cache

import numpy as np

#: Most distinct shifts of one touch (a table of 2^K sums: 8 MB at 20, the paper's N_d).
MAX_CODE_BITS = 20
#: Longest run length a cell stores (one byte): a longer run is read again after this many.
MAX_RUN = 255


@cache
def _numba():
    """numba, imported on first use (about 1 s)."""
    import numba

    return numba


@cache
def codes_kernel():
    """The compiled kernel of :func:`summed_by_code` (compiled, or loaded from the cache
    beside this file; its first call loads its machine code, see ``PaddedLabels``).
    No helper functions: a closure over another compiled function is compiled again in
    every process (its cache entry never matches)."""

    @_numba().njit(cache=True, nogil=True)
    def codes(planes, runs, p, base, offsets, bit_of, bits, adds, start, longest, mass, floor, out):
        top = -np.inf
        value = np.empty(1 << adds.size)  # value[c] once the code c first occurs
        seen = np.zeros(1 << adds.size, np.uint8)
        due = np.zeros(longest + 1, np.int64)  # due[t]: the shifts whose label may change at t
        i = 0
        while i < p.size:
            n = 1  # the run: consecutive padded indices (one canvas row of one bin)
            while i + n < p.size and p[i + n] == p[i] + n:
                n += 1
            q = base + p[i]
            c = 0
            for k in range(offsets.size):
                x = q + offsets[k]
                c |= np.int64((planes[x] & bits) != 0) << bit_of[k]
                if runs[x] < n:
                    due[runs[x]] |= np.int64(1) << k
            t, cur, changed = 0, start, True
            while True:
                if changed:
                    if not seen[c]:  # the whole-plane order of additions, once per code
                        v = start
                        for j in range(adds.size):
                            v += ((c >> j) & 1) * adds[j]
                        value[c], seen[c] = v, 1
                    cur = max(value[c], floor)
                v = mass[i + t] * cur if mass.size else cur
                out[i + t] = v
                top = max(top, v)
                t += 1
                if t == n:
                    break
                ks = due[t]
                changed = ks != 0
                if changed:
                    due[t] = 0
                k = 0
                while ks:  # each shift due here: read its label, note where it may change
                    while not (ks >> k) & 1:
                        k += 1
                    ks &= ks - 1
                    x = q + offsets[k] + t
                    b = np.int64(1) << bit_of[k]
                    c = c | b if (planes[x] & bits) != 0 else c & ~b
                    if t + runs[x] < n:
                        due[t + runs[x]] |= np.int64(1) << k
            i += n
        return out, top

    return codes


@cache
def runs_kernel():
    """The compiled kernel of :func:`run_lengths`."""

    @_numba().njit(cache=True, nogil=True)
    def run_lengths(planes, width):
        out = np.empty(planes.size, np.uint8)
        for r in range(planes.size // width):
            a = r * width
            run = 1
            out[a + width - 1] = 1
            for x in range(a + width - 2, a - 1, -1):
                run = min(run + 1, MAX_RUN) if planes[x] == planes[x + 1] else 1
                out[x] = run
        return out

    return run_lengths


@cache
def kept_kernels():
    """The compiled kernels of :func:`normalised_above`: (divide and count, compact)."""

    @_numba().njit(cache=True, nogil=True)
    def divided(new, total, cut):
        n = 0
        for i in range(new.size):
            v = new[i] / total
            new[i] = v
            n += v > cut
        return n

    @_numba().njit(cache=True, nogil=True)
    def compact(new, cut, support, pidx, sup, idx):
        k = 0  # k <= i: in place is safe
        for i in range(new.size):
            if new[i] > cut:
                new[k], sup[k] = new[i], support[i]
                if pidx.size:
                    idx[k] = pidx[i]
                k += 1

    return divided, compact


def normalised_above(
    new: np.ndarray,
    total: float,
    cut: float,
    support: np.ndarray,
    pidx: np.ndarray | None,
    own: bool = False,
) -> tuple:
    """(kept, masses, support, pidx): ``new`` (N,) float64 divided by ``total`` in place
    (the floats of ``new /= total``), and when some fall to ``cut`` or below, the masses
    above it with their ``support`` (N,) int64 entries and ``pidx`` (N,) int64 (or None)
    entries, in order (the floats and indices of ``new[new > cut]``): the masses compacted
    in ``new``, the indices in new arrays, or in ``support`` and ``pidx`` themselves when
    ``own`` (nobody else holds them); else the arrays given. One pass, two with pruning,
    instead of numpy's five and its three new arrays."""
    divided, compact = kept_kernels()
    n = int(divided(new, np.float64(total), np.float64(cut)))
    if n == new.size:
        return n, new, support, pidx
    sup = support if own else np.empty(n, np.int64)
    idx = None if pidx is None else pidx if own else np.empty(n, np.int64)
    none = np.zeros(0, np.int64)
    compact(
        new,
        np.float64(cut),
        support,
        none if pidx is None else pidx,
        sup,
        none if idx is None else idx,
    )
    return n, new[:n], sup[:n], None if idx is None else idx[:n]


def run_lengths(planes: np.ndarray, width: int) -> np.ndarray:
    """(N,) uint8: for each cell of ``planes`` (N,) (rows of ``width`` cells, flat), how many
    cells from it rightwards along its row have its value (at least 1, at most MAX_RUN)."""
    return runs_kernel()(np.ascontiguousarray(planes), np.int64(width))


def summed_by_code(
    planes: np.ndarray,
    runs: np.ndarray,
    p: np.ndarray,
    base: int,
    row: int,
    shifts: np.ndarray,
    bit_of: np.ndarray,
    bits: int,
    adds: np.ndarray,
    start: float,
    mass: np.ndarray | None = None,
    floor: float = -np.inf,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """((n,) float64 values, their largest): for the hypotheses at flat padded indices
    ``base + p`` (n,) int64, sorted, ``start`` plus, for k in order, ``adds[k]`` where bit
    k of the hypothesis's code is set (the whole-plane likelihood's float operations in its
    order). Bit ``bit_of[j]`` of the code is set where the hypothesis's label at cell shift
    ``shifts[j]`` (rows of ``row`` cells) is one of the label ``bits``. With ``mass`` (n,):
    ``mass * max(value, floor)`` instead (the belief update's floor and product, the floats
    of ``np.maximum`` then ``np.multiply``), in the same pass. ``out`` (n,) float64: where
    the values go (it may be ``mass``, each element read before it is written), else a new
    array.

    ``runs`` (:func:`run_lengths` of ``planes``, rows of ``row`` cells): along a run of
    consecutive indices of ``p`` the label at a shift is read again only where its run
    length says it may change. Every shift must stay on the planes, and a run with its
    shifts must stay within a row (true of the padded planes, ``PaddedLabels``).
    """
    if len(adds) > MAX_CODE_BITS:
        raise ValueError(f"at most {MAX_CODE_BITS} distinct shifts, got {len(adds)}")
    shifts = np.asarray(shifts, np.int64).reshape(-1, 2)
    out, top = codes_kernel()(
        planes,
        runs,
        np.ascontiguousarray(p, np.int64),
        np.int64(base),
        np.ascontiguousarray(shifts[:, 0] * row + shifts[:, 1]),
        np.ascontiguousarray(bit_of, np.int64),
        np.uint8(bits),
        np.ascontiguousarray(adds, np.float64),
        np.float64(start),
        np.int64(row),
        np.ones(0) if mass is None else np.ascontiguousarray(mass, np.float64),
        np.float64(floor),
        np.empty(len(p)) if out is None else out,
    )
    return out, float(top)
