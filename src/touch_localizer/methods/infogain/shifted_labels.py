"""Labels that hypotheses touch at a displacement, gathered at the support only.

A touch at displacement d reads, for hypothesis (bin y, cell q), the label of bin y at
q + rint(s d) for every displacement scale s (paper, Sec. 3.3; ``StackBelief``). The whole-
plane way to get that shifts each of the Y label planes once per distinct shift; with an
unknown yaw (36 bins x 20 length scales) that streams about 170 M cells per touch although
the support is a few hundred thousand to a few million hypotheses. Here the label planes
are stored once per stack as uint8 with a border of the outside label as wide as the plane
(a shift that stays on the padded plane needs no range test: off the canvas it reads the
outside label, as the whole-plane shift's untouched border does), so one touch costs one
gather per hypothesis and distinct shift.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.grid_index import unflatten

#: Largest padded stack kept (bytes): 9 x the stack's cells, one byte each. The unknown-yaw
#: stacks of the paper's methods (36 bins of 488 x 482 cells on stepped_block: 76 MB) fit;
#: a 360-bin stack (yaw x scale hypotheses) does not and keeps the other likelihood paths.
MAX_PADDED_BYTES = 256 * 2**20


class PaddedLabels:
    """(Y, 3H, 3W) uint8 label planes: bin y's labels in the middle, the outside label
    around them. ``index`` maps stack flat indices to padded ones; the padded flat index of
    q + (di, dj) is ``index(q) + offset(di, dj)`` for |di| < H and |dj| < W."""

    def __init__(self, labels: np.ndarray, outside_label: int):
        Y, H, W = labels.shape
        self.shape = (Y, H, W)
        self.padded_shape = (Y, 3 * H, 3 * W)
        planes = np.full(self.padded_shape, outside_label, dtype=np.uint8)
        planes[:, H : 2 * H, W : 2 * W] = labels
        self.flat = planes.reshape(-1)

    @staticmethod
    def fits(shape: tuple, n_labels: int) -> bool:
        """Whether a stack of ``shape`` with ``n_labels`` labels gets padded planes."""
        return n_labels <= 256 and 9 * int(np.prod(shape)) <= MAX_PADDED_BYTES

    def index(self, flat: np.ndarray) -> np.ndarray:
        """(N,) stack flat indices -> (N,) int64 flat indices into the padded planes."""
        Y, H, W = self.shape
        y, r, c = unflatten(np.asarray(flat, np.int64), self.shape)
        _, Hp, Wp = self.padded_shape
        return (y * Hp + (r + H)) * Wp + (c + W)

    def offset(self, di: int, dj: int) -> int | None:
        """Padded flat offset of the shift (di, dj); None when it leaves every plane (then
        every hypothesis reads the outside label)."""
        _, H, W = self.shape
        if abs(di) >= H or abs(dj) >= W:
            return None
        return int(di) * self.padded_shape[2] + int(dj)


def scale_shifts(d: np.ndarray, scales: np.ndarray, bin_scale: float) -> np.ndarray:
    """(S, 2) int cell shifts of displacement d (2,) cells at each length scale, for a bin of
    displacement scale ``bin_scale`` (the whole-plane likelihood's rounding, kept exactly)."""
    return np.rint(d[None, :] * scales[:, None] * bin_scale).astype(int)


def _runs(bin_scale: np.ndarray) -> list:
    """[(first bin, end bin)] of consecutive bins sharing one displacement scale (their
    shifts are the same): one run for a yaw-only stack."""
    cut = np.flatnonzero(np.diff(np.asarray(bin_scale, float))) + 1
    edges = np.concatenate([[0], cut, [len(bin_scale)]]).astype(int)
    return list(zip(edges[:-1], edges[1:], strict=True))


def summed_over_shifts(
    padded: PaddedLabels,
    pidx: np.ndarray,
    bounds: np.ndarray,
    d: np.ndarray,
    scales: np.ndarray,
    weights: np.ndarray,
    bin_scale: np.ndarray,
    flips: np.ndarray,
    start: float,
    step: float,
) -> np.ndarray:
    """(N,) the whole-plane likelihood at the support, with its float operations in its order
    (so bit for bit): per bin, ``start`` plus, for each distinct shift in ``np.unique``
    order, its merged weight times ``step`` where the touched label flips (``flips``:
    (labels,) bool, the label's answer differs from the off-canvas one); an unflipped label
    adds 0.0 there, which leaves the (never -0.0) sum as it is.

    pidx: (N,) padded indices of the support (sorted by stack index); bounds: (Y + 1,)
    where each bin's hypotheses start in it.
    """
    out = np.full(pidx.size, start)
    for a, b in _runs(bin_scale):
        lo, hi = int(bounds[a]), int(bounds[b])
        if lo == hi:
            continue
        uniq, inv = np.unique(scale_shifts(d, scales, bin_scale[a]), axis=0, return_inverse=True)
        wts = np.bincount(inv.reshape(-1), weights=weights, minlength=len(uniq))
        p, acc = pidx[lo:hi], out[lo:hi]
        idx, lab = np.empty_like(p), np.empty(p.size, np.uint8)
        for (di, dj), w in zip(uniq, wts, strict=True):  # distinct shifts (<= scales)
            o = padded.offset(di, dj)
            if o is None:
                continue
            np.add(p, o, out=idx)
            np.take(padded.flat, idx, out=lab)
            np.add(acc, w * step, out=acc, where=flips[lab])
    return out


def touched_flags(
    padded: PaddedLabels,
    pidx: np.ndarray,
    bounds: np.ndarray,
    d: np.ndarray,
    scales: np.ndarray,
    bin_scale: np.ndarray,
    lut: np.ndarray,
    outside_label: int,
) -> np.ndarray:
    """(S, N) bool: ``lut`` of the label each hypothesis touches at each length scale (the
    values of ``lut[touched_labels(...)]``, from the padded planes)."""
    ok = np.empty((len(scales), pidx.size), bool)
    for a, b in _runs(bin_scale):
        lo, hi = int(bounds[a]), int(bounds[b])
        if lo == hi:
            continue
        p = pidx[lo:hi]
        idx = np.empty_like(p)
        for s, (di, dj) in enumerate(scale_shifts(d, scales, bin_scale[a])):
            o = padded.offset(di, dj)
            if o is None:
                ok[s, lo:hi] = lut[outside_label]
                continue
            np.add(p, o, out=idx)
            ok[s, lo:hi] = lut[padded.flat[idx]]
    return ok
