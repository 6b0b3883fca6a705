"""The felt map: tip dilation, classification, edge class."""

import numpy as np
import pytest
from scipy import ndimage

from touch_localizer.core.felt_map import EDGE, classify_heights, felt_heights
from touch_localizer.core.region_map import MapError, RegionMap, load_map
from touch_localizer.mapping.synthetic import random_map


def brute_force_felt(surface, res, tip, outside):
    """Direct definition: max over the tip's disk of h + sqrt(r^2 - rho^2) - r."""
    r = tip / res
    n = int(np.floor(r))
    k = np.arange(-n, n + 1)
    rho2 = (k[:, None] ** 2 + k[None, :] ** 2).astype(float)
    fp = rho2 <= r * r
    bump = (np.sqrt(np.maximum(r * r - rho2, 0)) - r) * res
    return ndimage.grey_dilation(
        surface, footprint=fp, structure=np.where(fp, bump, 0.0), mode="constant", cval=outside
    )


@pytest.mark.parametrize("seed, tip_cells", [(1, 1.5), (2, 3.2), (3, 5.0), (4, 0.4)])
def test_felt_matches_brute_force_dilation(seed, tip_cells):
    m = random_map(seed)
    s = m.surface_heights()
    out = m.region_heights[m.outside_label]
    fast = felt_heights(s, m.resolution, tip_cells * m.resolution, out)
    assert np.allclose(
        fast,
        brute_force_felt(s, m.resolution, tip_cells * m.resolution, out) if tip_cells >= 1 else s,
        atol=1e-12,
    )


def test_audio_socket_hole_shrinks_by_tip_radius():
    m = load_map("audio_socket")
    felt = m.felt()
    # the tip (r = 0.5 mm) reaches the bottom of the 3.5 mm hole within 1.75 - 0.5 mm of its axis
    area = felt.goal_area()
    assert area == pytest.approx(np.pi * 0.00125**2, rel=0.03)
    # the housing rim is felt beyond its bare edge (faces grow at their high edges)
    assert (felt.labels == 1).sum() > (m.labels == 1).sum()
    # an edge ring exists where the tip rests on the hole's rim
    assert np.any(felt.labels == EDGE)
    g = felt.goal_target_cell()
    assert felt.labels[g[0], g[1]] == m.goal_label


def test_classify():
    m = load_map("audio_socket")
    f = m.felt()
    assert f.classify(0.0081) == 1 and f.classify(-0.0002) == 0 and f.classify(0.0021) == 2
    assert f.classify(0.005) == EDGE
    assert f.classify(None) == 0  # no contact reads as the lowest region
    with pytest.raises(ValueError, match="finite"):
        f.classify(float("nan"))
    lab = classify_heights(np.array([0.0, 0.0079, 0.0076, 0.0023, 0.0024]), m.region_heights, 3e-4)
    assert lab.tolist() == [0, 1, EDGE, 2, EDGE]


def test_goal_narrower_than_tip_is_refused():
    labels = np.zeros((30, 30), np.uint8)
    labels[14:16, 14:16] = 1  # a 0.2 mm hole
    m = RegionMap(
        name="tiny",
        labels=labels,
        resolution=1e-4,
        origin=[0, 0],
        region_names=("top", "hole"),
        region_heights=(0.0, -0.003),
        goal_label=1,
        outside_label=0,
        tip_radius=5e-4,
        height_tolerance=3e-4,
    )
    with pytest.raises(MapError, match="vanishes for a tip"):
        m.felt()


def test_predict_and_shifted_labels_agree():
    m = random_map(7, tip_cells=1.5)
    f = m.felt()
    rng = np.random.default_rng(0)
    cells = np.argwhere(np.ones(f.shape, bool))
    for _ in range(10):
        s = rng.integers(-f.shape[0], f.shape[0], size=2)
        pred = f.predict(cells, s)
        assert np.array_equal(pred, f.shifted_labels(s)[cells[:, 0], cells[:, 1]])
    many = f.predict(cells[:5], np.array([[0, 0], [1, 2], [-100, 0]]))
    assert many.shape == (3, 5)
    assert np.all(many[2] == m.outside_label)
