"""Map <-> robot frame conversion (identity and the Task Board's axis permutation)."""

import numpy as np
import pytest

from touch_localizer.core.frames import (
    R_PAPER_TASKBOARD,
    MapFrame,
    axis_vector,
    check_rotation,
    frame_for_insertion,
    map_to_robot,
    quaternion_from_rotation,
    robot_to_map,
    rotation_from_quaternion,
    yaw_rotation,
)


def test_insertion_frames():
    assert np.allclose(frame_for_insertion("-z"), np.eye(3))
    assert np.allclose(frame_for_insertion("-x"), R_PAPER_TASKBOARD)
    R = frame_for_insertion("+x")
    assert np.allclose(R[:, 2], [-1, 0, 0])  # normal points back along -x
    for spec in ("+x", "-x", "+y", "-y", "+z", "-z"):
        R = frame_for_insertion(spec)
        check_rotation(R)
        assert np.allclose(R[:, 2], -axis_vector(spec))
    with pytest.raises(ValueError, match="axis must be"):
        frame_for_insertion("w")


def test_near_unit_quaternion_is_accepted_and_a_non_unit_one_refused_with_its_norm():
    # within 1e-3 of unit: a quaternion typed with a few decimals
    R = rotation_from_quaternion([0.0, 0.0, 0.7071, 0.7071])
    assert np.allclose(R, frame_for_insertion("-z") @ yaw_rotation(np.pi / 2), atol=1e-9)
    check_rotation(R)
    with pytest.raises(ValueError, match="norm 2"):
        rotation_from_quaternion([0, 0, 0, 2.0])
    with pytest.raises(ValueError, match=r"norm 1\.002"):
        rotation_from_quaternion([0, 0, 0, 1.002])


def test_pose_conversions_invert_each_other():
    R = frame_for_insertion("+x") @ yaw_rotation(0.3)
    t = np.array([0.5, -0.1, 0.05])
    p = np.array([[0.01, 0.02, 0.003], [-0.004, 0.0, 0.0]])
    q = map_to_robot(p, R, t)
    assert np.allclose(q, p @ R.T + t)
    assert np.allclose(robot_to_map(q, R, t), p)


def test_quaternion_round_trip():
    for R in (np.eye(3), R_PAPER_TASKBOARD, frame_for_insertion("+x"), frame_for_insertion("+y")):
        q = quaternion_from_rotation(R)
        assert np.isclose(np.linalg.norm(q), 1) and q[3] >= 0
        assert np.allclose(rotation_from_quaternion(q), R)
    with pytest.raises(ValueError, match="quaternion"):
        rotation_from_quaternion([0, 0, 0, 0])
    with pytest.raises(ValueError, match="quaternion"):
        rotation_from_quaternion([np.nan, 0, 0, 1])
    with pytest.raises(ValueError, match="proper rotation"):
        check_rotation(np.diag([1.0, 1.0, -1.0]))


@pytest.mark.parametrize("R", [np.eye(3), R_PAPER_TASKBOARD, frame_for_insertion("+x")])
def test_map_frame_round_trip_and_heights(R):
    first = np.array([0.4, -0.1, 0.25])
    base = float(first @ R[:, 2]) - 0.008  # the first touch is 8 mm above the datum
    f = MapFrame(R, first, base_height=base)
    d = np.array([[0.0, 0.0], [0.01, -0.02], [-0.003, 0.004]])
    p = f.to_robot(d)
    assert np.allclose(p[0], first)
    assert np.allclose(f.displacement_of(p), d)
    assert np.allclose(f.height_of(p), 0.008)  # same height as the first touch
    # moving along the approach lowers the map height by the distance moved
    q = p[1] + 0.005 * f.approach
    assert f.height_of(q) == pytest.approx(0.003)
    assert np.allclose(f.to_robot(d[1], height=0.002), p[1] - 0.006 * R[:, 2])
    raw = MapFrame(R, first)
    assert raw.height_of(first) == pytest.approx(first @ R[:, 2])
    assert raw.with_base_height(base).height_of(first) == pytest.approx(0.008)


def test_task_board_displacement_goes_along_robot_axes():
    f = MapFrame(R_PAPER_TASKBOARD, np.zeros(3), base_height=0.0)
    # paper: map x -> robot y, map y -> robot z, normal (map z) -> robot x
    assert np.allclose(f.to_robot([0.01, 0.0]), [0, 0.01, 0])
    assert np.allclose(f.to_robot([0.0, 0.01]), [0, 0, 0.01])
    assert np.allclose(f.approach, [-1, 0, 0])


def test_bad_inputs():
    with pytest.raises(ValueError, match="first touch"):
        MapFrame(np.eye(3), [0, np.nan, 0])
    with pytest.raises(ValueError, match="base height"):
        MapFrame(np.eye(3), [0, 0, 0], base_height=float("inf"))
    with pytest.raises(ValueError, match="3 x 3"):
        MapFrame(np.eye(2), [0, 0, 0])
