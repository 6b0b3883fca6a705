"""methods.infogain.label_codes: the compiled unknown-yaw likelihood gives the floats of the
per-shift formula bit for bit, whichever shifts leave the planes, along runs of
neighbouring hypotheses and where a run length reaches its cap."""

import numpy as np
import pytest

from touch_localizer.methods.infogain.label_codes import MAX_RUN, normalised_above, run_lengths
from touch_localizer.methods.infogain.shifted_labels import PaddedLabels, _summed_by_code


def _reference(padded, p, shifts, adds, bits, start):
    """start + adds[k] for each shift k (in order) whose label is in bits, one array pass
    per shift: the formula the kernel must reproduce."""
    out = np.full(p.size, start)
    for (di, dj), add in zip(shifts, adds, strict=True):
        view = padded.shifted(di, dj)
        hit = np.zeros(p.size, bool) if view is None else (view[p] & bits) != 0
        out += hit * add
    return out


def _planes(rng, Y, H, W, blocks):
    """(Y, H, W) labels 0..3 in rectangular blocks (edges to be near and far from)."""
    labels = np.zeros((Y, H, W), np.int64)
    for y in range(Y):
        for _ in range(blocks):
            r, c = rng.integers(0, H), rng.integers(0, W)
            labels[y, r : r + rng.integers(1, H // 2), c : c + rng.integers(1, W // 2)] = (
                rng.integers(0, 4)
            )
    return labels


def _line_of_shifts(rng, centre, K, spread):
    """K shifts along a line about ``centre`` (the displacement times K length scales)."""
    scales = np.linspace(1 - spread, 1 + spread, K)
    return np.unique(np.rint(np.asarray(centre)[None, :] * scales[:, None]).astype(int), axis=0)


@pytest.mark.parametrize("case", range(12))
def test_the_kernel_gives_the_per_shift_floats(case):
    rng = np.random.default_rng([11, case])
    Y, H, W = 3, int(rng.integers(20, 70)), int(rng.integers(20, 70))
    padded = PaddedLabels(_planes(rng, Y, H, W, blocks=6), outside_label=4)
    flat = np.sort(rng.choice(Y * H * W, size=int(rng.integers(1, Y * H * W)), replace=False))
    p = padded.index(flat)
    # small and large displacements; some lines partly and some wholly off the planes
    centre = rng.normal(0, [5, 30, 1.5 * H][case % 3], 2)
    shifts = _line_of_shifts(rng, centre, K=int(rng.integers(1, 21)), spread=0.3)
    adds = rng.normal(0, 1, len(shifts))
    bits = int(rng.integers(1, 32))
    start = float(rng.choice([0.0, -0.0, 0.25]))
    got, top = _summed_by_code(padded, p, shifts, adds, bits, start, None, -np.inf)
    want = _reference(padded, p, shifts, adds, bits, start)
    assert np.array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    assert top == want.max()
    # the belief update's product in the same pass: the floats of np.maximum, np.multiply
    mass, floor = rng.random(p.size), float(np.median(want))
    got, top = _summed_by_code(padded, p, shifts, adds, bits, start, mass, floor)
    want = mass * np.maximum(want, floor)
    assert np.array_equal(got, want) and top == want.max()
    # in place of the masses
    got, top = _summed_by_code(padded, p, shifts, adds, bits, start, mass, floor, mass)
    assert got is mass and np.array_equal(mass, want) and top == want.max()


def test_run_lengths_at_their_cap_and_long_runs():
    """A 600-cell uniform field: run lengths reach the 255 cap, and runs of hypotheses
    longer than it read their labels again where the cap ends."""
    rng = np.random.default_rng(5)
    labels = np.zeros((1, 600, 600), np.int64)
    labels[0, 290:310, 100:500] = 2
    padded = PaddedLabels(labels, outside_label=3)
    assert padded.runs.max() == MAX_RUN
    flat = np.sort(rng.choice(labels.size, 50_000, replace=False))
    whole_rows = np.arange(280 * 600, 320 * 600)  # runs of 600 hypotheses
    for cells in (flat, whole_rows):
        p = padded.index(cells)
        shifts = _line_of_shifts(rng, np.array([300.0, 10.0]), K=20, spread=0.9)
        adds = rng.random(len(shifts))
        for bits in (1 << 0, 1 << 2, (1 << 2) | (1 << 3)):
            got = _summed_by_code(padded, p, shifts, adds, bits, 0.0, None, -np.inf)[0]
            assert np.array_equal(got, _reference(padded, p, shifts, adds, bits, 0.0)), bits


def test_run_lengths_count_cells_rightwards_within_a_row():
    rows = np.array([[1, 1, 2, 2, 2], [3, 1, 1, 1, 1]], np.uint8)
    assert run_lengths(rows.reshape(-1), 5).tolist() == [2, 1, 3, 2, 1, 1, 4, 3, 2, 1]


@pytest.mark.parametrize("cut", [-1.0, 0.0, 0.5, 2.0])
def test_normalised_above_is_numpys_divide_and_mask(cut):
    rng = np.random.default_rng([3, int(10 * cut) + 10])
    new = rng.random(10_000) * rng.integers(0, 2, 10_000)  # zeros among them
    support = np.sort(rng.choice(10**6, new.size, replace=False))
    pidx = support * 3 + 1
    total = new.sum()
    want = new / total
    keep = want > cut / new.size
    n, mass, sup, idx = normalised_above(new.copy(), total, cut / new.size, support, pidx)
    assert n == keep.sum() and np.array_equal(mass, want[keep])
    assert np.array_equal(sup, support[keep]) and np.array_equal(idx, pidx[keep])
    if keep.all():  # nothing dropped: the arrays given
        assert sup is support and idx is pidx
    assert normalised_above(new.copy(), total, cut / new.size, support, None)[3] is None
    # compacted in place when the caller owns the indices
    own_s, own_p = support.copy(), pidx.copy()
    n, mass, sup, idx = normalised_above(new.copy(), total, cut / new.size, own_s, own_p, True)
    assert np.array_equal(mass, want[keep]) and np.array_equal(sup, support[keep])
    assert np.array_equal(idx, pidx[keep]) and np.shares_memory(sup, own_s)
