"""Labels that hypotheses touch at a displacement, gathered at the support only.

A touch at displacement d reads, for hypothesis (bin y, cell q), the label of bin y at
q + rint(s d) for every displacement scale s (paper, Sec. 3.3; ``StackBelief``). The whole-
plane way to get that shifts each of the Y label planes once per distinct shift; with an
unknown yaw (36 bins x 20 length scales) that streams about 170 M cells per touch although
the support is a few hundred thousand to a few million hypotheses. Here the label planes
are stored once per stack with a border of the outside label as wide as the plane (a shift
that stays on the padded plane needs no range test: off the canvas it reads the outside
label, as the whole-plane shift's untouched border does), one bit per label in a uint8 (a
touch's answer for every label is then one bit mask), beside a plane of each cell's run
length along its row (how many cells rightwards keep its label). A touch then reads, per
run of neighbouring hypotheses along a row, the labels at its start and only where a shift
crosses a label change (``label_codes``: one compiled pass, the same floats bit for bit).
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.grid_index import flat_in_larger
from touch_localizer.methods.infogain import label_codes

#: Largest padded stack kept (bytes): 9 x the stack's cells, one byte each (twice: labels
#: and run lengths). The unknown-yaw stacks of the paper's methods (36 bins of 488 x 482
#: cells on stepped_block: 76 MB) fit; a 360-bin stack (yaw x scale hypotheses) does not
#: and keeps the other likelihood paths.
MAX_PADDED_BYTES = 256 * 2**20


class PaddedLabels:
    """(Y, 3H, 3W) uint8 planes of label bits (1 << label): bin y's labels in the middle,
    the outside label around them; ``runs``, each cell's run length along its row.
    ``index`` maps stack flat indices to indices into ``shifted(di, dj)``, a view whose
    element i is the padded cell (di, dj) away from the canvas cell that index i stands for
    (|di| < H, |dj| < W)."""

    def __init__(self, labels: np.ndarray, outside_label: int):
        Y, H, W = labels.shape
        self.shape = (Y, H, W)
        self.padded_shape = (Y, 3 * H, 3 * W)
        planes = np.full(self.padded_shape, 1 << outside_label, dtype=np.uint8)
        planes[:, H : 2 * H, W : 2 * W] = np.left_shift(1, labels).astype(np.uint8)
        self.flat = planes.reshape(-1)
        self.origin = H * 3 * W + W  # padded flat index of canvas cell (0, 0) of bin 0
        # each cell's run length along its padded row (label_codes.run_lengths)
        self.runs = label_codes.run_lengths(self.flat, 3 * W)
        # a kernel's first call loads its machine code (about 1 s in all): here, while the
        # method prepares, not in a touch
        one, none = np.zeros(1, np.int64), np.zeros((1, 2))
        for mass in (None, np.ones(1)):
            args = (self.flat, self.runs, one, self.origin, 3 * W, none, one, 1, np.ones(1))
            label_codes.summed_by_code(*args, 0.0, mass)
        label_codes.normalised_above(np.ones(2), 1.0, 0.75, np.arange(2), np.arange(2))

    @staticmethod
    def fits(shape: tuple, n_labels: int) -> bool:
        """Whether a stack of ``shape`` with ``n_labels`` labels gets padded planes."""
        return n_labels <= 8 and 9 * int(np.prod(shape)) <= MAX_PADDED_BYTES

    def index(self, flat: np.ndarray) -> np.ndarray:
        """(N,) stack flat indices -> (N,) int64 indices into the shifted views."""
        return flat_in_larger(flat, self.shape, self.padded_shape)

    def shifted(self, di: int, dj: int) -> np.ndarray | None:
        """The planes seen from the shift (di, dj) (see the class); None when the shift
        leaves every plane (then every hypothesis reads the outside label)."""
        _, H, W = self.shape
        if abs(di) >= H or abs(dj) >= W:
            return None
        return self.flat[self.origin + int(di) * self.padded_shape[2] + int(dj) :]

    @staticmethod
    def mask(labels: np.ndarray) -> np.uint8:
        """The bit mask of the labels where ``labels`` (n_labels,) bool is true."""
        return np.uint8(sum(1 << int(k) for k in np.flatnonzero(labels)))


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
    mass: np.ndarray | None = None,
    floor: float = -np.inf,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """((N,) values, their largest): the whole-plane likelihood at the support, with its
    float operations in its order (so bit for bit): per bin, ``start`` plus, for each
    distinct shift in ``np.unique`` order, its merged weight times ``step`` where the
    touched label flips (``flips``: (labels,) bool, the label's answer differs from the
    off-canvas one), else times 0 (adding 0.0 leaves the never -0.0 sum as it is). With
    ``mass`` (N,): ``mass * max(likelihood, floor)``, the belief update's product, in the
    same pass. The values go to ``out`` (N,) when given (it may be ``mass``).

    The value is a function of which shifts flip: each hypothesis gets a code of one bit per
    shift, and the sums are made once per code that occurs (a few hundred), then looked up
    (``label_codes``).

    pidx: (N,) padded indices of the support (sorted by stack index); bounds: (Y + 1,)
    where each bin's hypotheses start in it.
    """
    bits = padded.mask(flips)
    out, top = np.empty(pidx.size) if out is None else out, -np.inf
    for a, b in _runs(bin_scale):
        lo, hi = int(bounds[a]), int(bounds[b])
        if lo == hi:
            continue
        uniq, inv = np.unique(scale_shifts(d, scales, bin_scale[a]), axis=0, return_inverse=True)
        wts = np.bincount(inv.reshape(-1), weights=weights, minlength=len(uniq))
        m = None if mass is None else mass[lo:hi]
        at = (padded, pidx[lo:hi], uniq, wts * step, bits, start, m, floor, out[lo:hi])
        top = max(top, _summed_by_code(*at)[1])
    return out, top


def _summed_by_code(padded, p, shifts, adds, bits, start, mass, floor, out=None) -> tuple:
    """((n,) start + sum over shifts k (in order) of adds[k] where hypothesis p's label at
    shift k is in ``bits``, times ``mass`` above ``floor`` if given; their largest): see
    :func:`summed_over_shifts`. Each code's sum is made once, and along a run of
    neighbouring hypotheses a label is read again only where its run length ends
    (``label_codes.summed_by_code``, one compiled pass)."""
    # a shift off every plane reads the outside label, which never flips: its bit stays 0
    valid = [k for k, (di, dj) in enumerate(shifts) if padded.shifted(di, dj) is not None]
    return label_codes.summed_by_code(
        padded.flat,
        padded.runs,
        p,
        padded.origin,
        padded.padded_shape[2],
        shifts[valid],
        np.array(valid, np.int64),
        int(bits),
        adds,
        start,
        mass,
        floor,
        out,
    )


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
        lab = np.empty(p.size, np.uint8)
        bits = padded.mask(lut)
        for s, (di, dj) in enumerate(scale_shifts(d, scales, bin_scale[a])):
            view = padded.shifted(di, dj)
            if view is None:
                ok[s, lo:hi] = lut[outside_label]
                continue
            np.take(view, p, out=lab, mode="clip")  # valid indices: skip the check
            np.bitwise_and(lab, bits, out=lab)
            np.not_equal(lab, 0, out=ok[s, lo:hi])
    return ok
