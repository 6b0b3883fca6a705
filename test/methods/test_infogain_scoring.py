"""Expected information and the FFT outcome screen agree with brute-force loops."""

import numpy as np

import touch_localizer.methods.infogain.candidates as tc
import touch_localizer.methods.infogain.scoring as ei
from touch_localizer.methods.infogain.outcomes import outcome_table


def _toy(seed=0, H=24, W=20):
    rng = np.random.default_rng(seed)
    lab = np.zeros((H, W), np.int16)
    lab[4:18, 3:15] = 1
    lab[8:12, 6:10] = 2  # goal
    lab[rng.random((H, W)) < 0.05] = 3
    return lab


def _brute_label(lab, r, c, outside=0):
    H, W = lab.shape
    return lab[r, c] if 0 <= r < H and 0 <= c < W else outside


def test_outcome_probabilities_and_entropy_match_loops():
    lab = _toy()
    H, W = lab.shape
    stack = lab[None]
    belief = np.zeros((1, H, W))
    cells = np.argwhere(lab == 1)
    belief[0][lab == 1] = 1.0 / len(cells)
    support = np.flatnonzero(belief.reshape(-1))
    sample = ei.sample_hypotheses(
        support, belief.reshape(-1)[support], belief[0], stack, 10**6, np.random.default_rng(0)
    )
    table = outcome_table(np.array([0.0, 0.003, -0.002, 0.006]), 2, 3e-4)
    cands = np.array([[0, 0], [3, -2], [-5, 4], [10, 10], [2, 1]], float)
    L = ei.outcome_likelihoods(
        stack, 0, table.outcome_of, table.n_outcomes, sample, cands, np.ones(1), np.ones(1)
    )
    goal = np.zeros(table.n_outcomes, bool)
    goal[2] = True
    sc = ei.score_candidates(L, sample, goal, np.log(16.0), np.log(2.0))
    for m, (dr, dc) in enumerate(cands.astype(int)):
        counts = {}
        for r, c in cells:
            k = _brute_label(lab, r + dr, c + dc)
            counts[k] = counts.get(k, 0) + 1
        n = len(cells)
        for k in range(table.n_outcomes):
            assert abs(sc.p_outcome[m, k] - counts.get(k, 0) / n) < 1e-12
        # the expected remaining entropy: sum over non-goal outcomes of p_k log |S_k|
        h = sum(c / n * np.log(c) for k, c in counts.items() if k != 2)
        assert abs(sc.entropy_after[m] - h) < 1e-9
        assert abs(sc.p_goal[m] - counts.get(2, 0) / n) < 1e-12


def test_screen_matches_direct_correlation():
    lab = _toy(1)
    H, W = lab.shape
    table = outcome_table(np.array([0.0, 0.003, -0.002, 0.006]), 2, 3e-4)
    R = table.outcome_of.shape[0]
    screen = tc.OutcomeScreen(
        lab[None],
        0,
        R,
        table.outcome_of,
        table.n_outcomes,
        table.goal_outcome,
        screen_cells=max(H, W),
    )  # factor 1: exact
    assert screen.factor == 1
    belief = np.zeros(H * W)
    idx = np.flatnonzero((lab == 1).reshape(-1))
    belief[idx] = 1.0 / idx.size
    p = screen.outcome_maps(idx, belief[idx])
    lag_r, lag_c = screen.valid_lags()
    for dr, dc in [(0, 0), (3, -2), (-5, 4), (10, 10), (-(H - 1), W - 1), (7, -15)]:
        i, j = dr % screen.P, dc % screen.Q
        assert lag_r[i, j] == dr and lag_c[i, j] == dc
        for k in range(table.n_outcomes):
            direct = np.mean(
                [_brute_label(lab, r + dr, c + dc) == k for r, c in np.argwhere(lab == 1)]
            )
            assert abs(p[k, i, j] - direct) < 1e-5, (dr, dc, k)


def test_sampling_keeps_weights_normalised_and_proportional():
    rng = np.random.default_rng(0)
    n = 5000
    support = np.arange(n)
    mass = rng.random(n) ** 4
    mass /= mass.sum()
    lab = np.zeros((1, 1, n), np.int16)
    s = ei.sample_hypotheses(support, mass, mass.reshape(1, n), lab, 1000, rng)
    assert s.flat.size == 1000 and abs(s.weight.sum() - 1) < 1e-12
    # systematic resampling: the sampled mean of a function matches its belief mean
    f = np.sin(support / 300.0)
    assert abs((s.weight * f[s.flat]).sum() - (mass * f).sum()) < 0.02


def test_dense_and_sparse_likelihoods_agree():
    from touch_localizer.methods.infogain.hypothesis_stack import HypothesisStack
    from touch_localizer.methods.infogain.stack_belief import StackBelief

    lab = _toy(2)
    H, W = lab.shape
    labels = np.stack([lab, np.roll(lab, 2, axis=1)]).astype(np.int16)
    st = HypothesisStack(
        labels,
        np.ones((2, H, W)),
        np.zeros(2),
        [np.zeros(1), np.ones(1)],
        np.zeros(2),
        1e-4,
        np.zeros(2),
        np.array([10.0, 8.0]),
        0,
        2,
        5,
        bin_scale=np.array([0.9, 1.2]),
    )
    table = outcome_table(np.array([0.0, 0.003, -0.002, 0.006]), 2, 3e-4)
    b = StackBelief(st, table, probabilistic=True, n_d=3, sigma_rel=0.05)
    b.start(1)
    flat = np.arange(labels.size)
    for d in ([3.0, -2.0], [0.0, 7.0], [-11.0, 4.0]):
        for k in range(table.n_outcomes):
            dense = b.dense_likelihood(np.array(d), k).reshape(-1)
            assert np.allclose(dense, b.likelihood(flat, np.array(d), k))
            # the general path (per-face classes, goal landings that read as a face)
            gf = np.array([True, False, False, True, False][: st.n_labels])
            dense = b.dense_likelihood(np.array(d), k, gf).reshape(-1)
            assert np.allclose(dense, b.likelihood(flat, np.array(d), k, gf))
