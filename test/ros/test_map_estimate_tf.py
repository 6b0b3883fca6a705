"""The estimated map frame the localizer publishes puts the map where its hole estimate says:
from an exact hole estimate it recovers the true map pose, for any orientation and yaw."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from touch_localizer.core.frames import R_IDENTITY, R_PAPER_TASKBOARD
from touch_localizer.ros.map_estimate_tf import estimated_map_pose


@pytest.mark.parametrize("R", [R_IDENTITY, R_PAPER_TASKBOARD])
@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0])
def test_exact_hole_estimate_gives_the_true_map_pose(R, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    R_true = R @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    t_true = np.array([0.5, 0.1, 0.05])
    goal, top = np.array([0.001, -0.002]), 0.008
    hole = t_true + R_true @ np.array([goal[0], goal[1], top])  # the opening, robot frame
    t, q = estimated_map_pose(hole, R, yaw, goal, top)
    assert np.allclose(t, t_true, atol=1e-12)
    assert np.allclose(Rotation.from_quat(q).as_matrix(), R_true, atol=1e-12)


def test_bad_orientation_is_refused():
    with pytest.raises(ValueError, match="rotation"):
        estimated_map_pose(np.zeros(3), np.diag([1.0, 1.0, -1.0]), 0.0, np.zeros(2), 0.0)
