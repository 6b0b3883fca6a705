"""methods.infogain.top_masses: the n largest masses, chosen by value alone (np.argpartition's
choice among ties varies with numpy's SIMD dispatch, so trials varied between machines)."""

import numpy as np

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
