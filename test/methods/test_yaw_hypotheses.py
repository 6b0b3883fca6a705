"""Unknown yaw: rotated maps, symmetry merging, and a yawed object found on a small map."""

import numpy as np
import pytest
from oracle_runs import run_to_end, yawed_trial

from touch_localizer.bench.oracle import TouchOracle
from touch_localizer.core.trials import draw_first_touch
from touch_localizer.mapping.synthetic import audio_socket, stepped_block
from touch_localizer.methods import make_method
from touch_localizer.methods.infogain.hypothesis_stack import yaw_point, yawed_map
from touch_localizer.methods.infogain.yaw_symmetry import maps_equivalent

YAW = np.radians(20.0)


@pytest.fixture(scope="module")
def block():
    return stepped_block(resolution=4e-4)


def _stack(m, yaw_min, yaw_max, bins):
    """The hypothesis stack InfoGain builds for these yaw bins (about the goal target)."""
    return make_method("infogain", m, yaw_min=yaw_min, yaw_max=yaw_max, yaw_bins=bins).stack


def test_round_socket_yaws_merge_block_yaws_do_not(block):
    sock = _stack(audio_socket(resolution=4e-4), -YAW, YAW, 9)
    assert len(sock.class_yaws) == 1 and len(sock.class_yaws[0]) == 9
    assert not sock.yaw_observable
    blk = _stack(block, -YAW, YAW, 9)
    assert len(blk.class_yaws) == 9 and blk.yaw_observable


def test_quarter_turn_is_rot90(block):
    st = _stack(block, np.pi / 2, np.pi / 2, 1)
    # about the goal pivot, a quarter turn moves cell offsets (dr, dc) -> (dc, -dr)
    g = np.rint(st.goal_rc).astype(int)
    lab = st.labels[0]
    felt = block.felt().labels
    fr = block.felt().goal_target_cell()
    for dr, dc in [(5, 0), (0, 7), (-6, 3), (10, -12)]:
        # object-frame cell fr + (dr, dc) appears at canvas g + R90 (dr, dc); in (x, y) a
        # +90 deg turn maps (x, y) -> (-y, x), i.e. (row, col) = (y, x) -> (x, -y)
        src = felt[fr[0] + dr, fr[1] + dc]
        dst = lab[g[0] + dc, g[1] - dr]
        assert src == dst or src < 0 or dst == st.edge_label


def test_equivalence_tolerates_one_cell_jitter():
    a = np.zeros((30, 30), np.int16)
    a[10:20, 10:20] = 1
    b = np.roll(a, 1, axis=0)
    assert maps_equivalent(a, b, 0)
    c = a.copy()
    c[2:6, 2:6] = 1  # a real feature that a lacks
    assert not maps_equivalent(a, c, 0)


def test_yawed_map_round_trip(block):
    th = np.radians(13.0)
    g = block.goal_centroid()
    ym = yawed_map(block, th, g)
    pts = block.xy_of_cells(np.argwhere(block.labels == 3)[::7])  # boss cells
    assert np.mean(ym.labels_at_xy(yaw_point(pts, th, g)) == 3) > 0.95


@pytest.mark.parametrize("params", [{}, {"policy": "centroid"}, {"belief": "probabilistic"}])
def test_yawed_object_found_on_small_map(block, params):
    """Objects yawed by unknown angles within +-20 deg: found, and the yaw is reported."""
    errs = []
    for k in range(5):
        oracle, th = yawed_trial(block, np.random.default_rng([5, k]), YAW)
        meth = make_method(
            "infogain",
            block,
            seed=k,
            yaw_min=-YAW,
            yaw_max=YAW,
            yaw_bins=15,
            **params,
        )
        run_to_end(meth, oracle, 80)
        assert meth.found and oracle.in_goal, (k, meth.status, np.degrees(th))
        yaw, std = meth.yaw_estimate()
        if meth.touches > 1:
            assert np.isfinite(yaw)
            errs.append(abs(yaw - th))
    assert errs and np.median(errs) < np.radians(10)


def test_symmetric_map_reports_no_yaw():
    m = audio_socket(resolution=4e-4)
    meth = make_method("infogain", m, seed=0, yaw_min=-YAW, yaw_max=YAW, yaw_bins=9)
    p0 = draw_first_touch(m, np.random.default_rng(1))
    oracle = TouchOracle(yawed_map(m, 0.2), yaw_point(p0, 0.2, m.goal_centroid()))
    assert run_to_end(meth, oracle, 100).found
    yaw, std = meth.yaw_estimate()
    assert meth.touches == 1 or np.isnan(yaw)


def _first_touch_reference(stack, label):
    """The first-touch prior by its float formula: the prior times the label's indicator
    over the whole stack, its nonzero cells, their masses (one number when equal), its sum."""
    if label is None:
        b = stack.prior
    else:
        b = stack.prior * np.isin(stack.labels, np.atleast_1d(label))
    support = np.flatnonzero(b.reshape(-1) > 0)
    mass = b.reshape(-1)[support]
    return support, (mass[0] if mass.size and np.all(mass == mass[0]) else mass), b.sum()


def test_first_touch_priors_are_the_float_formula(block):
    """The block's prior is ones and zeros (counted, no float pass); the socket's merged
    classes have fractions (summed). Either way the floats of the formula, and the padded
    indices of the support are its (bin, row, col) on the padded planes."""
    blk, sock = _stack(block, -YAW, YAW, 9), _stack(audio_socket(resolution=4e-4), -YAW, YAW, 9)
    assert blk._unit_prior() is not None and sock._unit_prior() is None
    for st in (blk, sock):
        labels = [None, (0, 1), *range(st.n_labels)]
        for label in labels:
            support, mass, total = st.first_touch_prior(label)
            want = _first_touch_reference(st, label)
            assert np.array_equal(support, want[0]) and np.array_equal(mass, want[1])
            assert np.asarray(mass).ndim == np.asarray(want[1]).ndim and total == want[2]
        y, r, c = np.unravel_index(support, st.labels.shape)
        _, Hp, Wp = st.padded_labels().padded_shape
        assert np.array_equal(st.padded_labels().index(support), (y * Hp + r) * Wp + c)
