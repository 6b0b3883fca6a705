"""methods.infogain.top_masses: the n largest masses, chosen by value alone (np.argpartition's
choice among ties varies with numpy's SIMD dispatch, so trials varied between machines)."""

import numpy as np
import pytest

from touch_localizer.methods.infogain.top_masses import top_masses


def test_distinct_masses_give_the_n_largest_in_index_order():
    m = np.random.default_rng(3).random(1000)
    assert np.array_equal(top_masses(m, 10), np.sort(np.argsort(-m)[:10]))


def test_ties_at_the_cut_are_spread_evenly_over_their_indices():
    m = np.ones(100)
    m[[5, 50]] = 2.0  # above the cut: always in
    got = top_masses(m, 6)
    assert set(got) >= {5, 50}
    tied = np.flatnonzero(m == 1.0)
    assert np.array_equal(got, np.sort(np.r_[5, 50, tied[[0, 32, 64, 97]]]))  # 0..97 in 3 steps


def test_the_choice_depends_on_the_values_only():
    """A permutation of the masses permutes the choice: no dependence on how a selection
    algorithm happens to visit equal values."""
    rng = np.random.default_rng(1)
    m = np.round(rng.random(5000), 1)  # many ties at every value
    got = top_masses(m, 700)
    assert got.size == 700 and np.unique(got).size == 700
    assert m[got].min() >= np.sort(m)[-700]
    rev = top_masses(m[::-1].copy(), 700)
    assert np.array_equal(np.sort(m[got]), np.sort(m[::-1][rev]))


def test_all_when_n_is_the_size():
    assert np.array_equal(top_masses(np.zeros(7), 7), np.arange(7))


def _by_whole_partition(mass, n):
    """The selection on the whole array (what the sampled cut must reproduce)."""
    v = np.partition(mass, mass.size - n)[mass.size - n]
    above, tied = np.flatnonzero(mass > v), np.flatnonzero(mass == v)
    pick = tied[np.linspace(0, tied.size - 1, n - above.size).astype(np.intp)]
    return np.sort(np.concatenate([above, pick]))


KINDS = ["distinct", "rounded", "tied_at_the_max", "tied_in_the_sample_only", "sparse"]


@pytest.mark.parametrize("kind", KINDS)
def test_the_sampled_cut_selects_as_the_whole_array_does(kind):
    """Large supports take a cut from every 64th mass: the same choice whether the cut
    keeps enough (distinct values), ties at the largest mass (after the unknown-yaw
    benchmark's second touch) or must fall back to the whole array."""
    rng = np.random.default_rng(KINDS.index(kind))
    for _ in range(20):
        size, n = int(rng.integers(50_000, 300_000)), int(rng.integers(1, 5000))
        if kind == "distinct":
            m = rng.random(size)
        elif kind == "rounded":
            m = np.round(rng.random(size), int(rng.integers(1, 4)))
        elif kind == "tied_at_the_max":
            m = np.where(rng.random(size) < rng.uniform(0.01, 0.9), 1.0, rng.random(size))
        elif kind == "tied_in_the_sample_only":  # the cut is the max, yet fewer than n hold it
            m = rng.random(size) * 0.5
            m[: 64 * (2 * n // 64 + 2) : 64] = 1.0
        else:  # few nonzero masses: the sample's cut is 0 and fewer than n lie above it
            m = np.zeros(size)
            m[rng.integers(0, size, int(rng.integers(1, 2 * n)))] = rng.random()
        assert np.array_equal(top_masses(m, n), _by_whole_partition(m, n)), (size, n)
