"""Map frame <-> robot frame (docs/ARCHITECTURE.md, "Units and frames"). ROS-free.

``p_robot = R @ p_map + t``: R is the map's orientation in the robot frame (columns = the map's
x, y, z axes in robot coordinates; z = the map normal pointing out of the object), t unknown.
The methods reason in the map plane relative to the first touch, so all a caller needs is R,
the first touch's contact point in the robot frame and, when known, the base height (the
coordinate of the map's height datum along the map normal, robot frame).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

#: A part facing up (map z = robot z, the probe moves along robot -z).
R_IDENTITY = np.eye(3)
#: The paper's matrix (Sec. 4.2): map x -> robot y, map y -> robot z, map z -> robot x
#: (normal = robot +x: the probe moves along robot -x to touch).
R_PAPER_TASKBOARD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

_AXES = {"x": 0, "y": 1, "z": 2}


def axis_vector(spec: str) -> np.ndarray:
    """'+x', '-z', 'y', ... -> unit (3,) vector."""
    s = spec.strip().lower()
    sign = -1.0 if s.startswith("-") else 1.0
    s = s.lstrip("+-")
    if s not in _AXES:
        raise ValueError(f"axis must be one of +x, -x, +y, -y, +z, -z, got {spec!r}")
    v = np.zeros(3)
    v[_AXES[s]] = sign
    return v


def frame_for_insertion(insertion) -> np.ndarray:
    """R (3, 3) of a map whose probe moves along ``insertion`` (a unit vector or '+x' ...).

    Map z = -insertion (out of the object); map x = the first of the frame's x, y, z axes
    not parallel to z, made orthogonal; map y = z cross x. For insertion '-z' this is the
    identity; for '-x' it is :data:`R_PAPER_TASKBOARD`; for '+x' (the Task Board probe
    holder's mesh) map x = mesh y, map y = mesh -z, map z = mesh -x.
    """
    a = axis_vector(insertion) if isinstance(insertion, str) else np.asarray(insertion, float)
    n = np.linalg.norm(a)
    if not (np.all(np.isfinite(a)) and n > 0):
        raise ValueError(f"insertion direction must be a non-zero finite vector, got {insertion}")
    z = -a / n
    for e in np.eye(3):
        if abs(e @ z) < 0.9:
            x = e - (e @ z) * z
            x /= np.linalg.norm(x)
            break
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


#: |q| may differ from 1 by this much: a quaternion typed with a few decimals is still meant as
#: a rotation, a larger error is a mistake to report, not to normalise away.
UNIT_TOLERANCE = 1e-3


def rotation_from_quaternion(q) -> np.ndarray:
    """(x, y, z, w) quaternion (geometry_msgs order) -> R (3, 3).

    The one quaternion -> rotation conversion (node goals, sim placement). ValueError, naming
    the norm, unless q is finite and within :data:`UNIT_TOLERANCE` of unit norm.
    """
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(
            f"map orientation must be a finite quaternion [x, y, z, w], got {q.tolist()}"
        )
    n = float(np.linalg.norm(q))
    if abs(n - 1.0) > UNIT_TOLERANCE:
        raise ValueError(
            f"map orientation must be a unit quaternion (norm within {UNIT_TOLERANCE:g} of 1), "
            f"got norm {n:.6g}: {q.tolist()}"
        )
    x, y, z, w = q / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_rotation(R) -> np.ndarray:
    """R (3, 3) -> (x, y, z, w) unit quaternion with w >= 0."""
    q = Rotation.from_matrix(check_rotation(R)).as_quat()  # scipy: (x, y, z, w)
    return q if q[3] >= 0 else -q


def yaw_rotation(yaw: float) -> np.ndarray:
    """(3, 3) rotation by ``yaw`` rad about the map normal (map z)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def check_rotation(R) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"R must be a finite 3 x 3 matrix, got shape {R.shape}")
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0):
        raise ValueError("R must be a proper rotation (orthonormal, det +1)")
    return R


class MapFrame:
    """Converts between the methods' map-plane displacements and robot-frame points.

    Args:
        R: (3, 3) map orientation in the robot frame.
        first_touch: (3,) m, robot frame: the first touch's contact point (lowest point of
            the tip at the trigger, touch_msgs/Contact.point).
        base_height: m, the map datum (height 0) along the map normal, robot frame; None if
            unknown (Algorithm 2), then :meth:`height_of` returns raw heights (n . p).
    """

    def __init__(self, R, first_touch, base_height: float | None = None):
        self.R = check_rotation(R)
        self.origin = np.asarray(first_touch, dtype=float).reshape(3)
        if not np.all(np.isfinite(self.origin)):
            raise ValueError(f"first touch point must be finite, got {self.origin.tolist()}")
        if base_height is not None and not np.isfinite(base_height):
            raise ValueError(f"base height must be finite, got {base_height}")
        self.base_height = None if base_height is None else float(base_height)

    @property
    def normal(self) -> np.ndarray:
        """(3,) map z in the robot frame (out of the object)."""
        return self.R[:, 2]

    @property
    def approach(self) -> np.ndarray:
        """(3,) unit direction of a touch's motion in the robot frame (= -normal)."""
        return -self.R[:, 2]

    def to_robot(self, d, height: float | None = None) -> np.ndarray:
        """(..., 2) m displacement(s) from the first touch, map frame -> (..., 3) robot points.

        The point lies in the plane through the first touch normal to the map z, or, with
        ``height`` (m, same datum as :meth:`height_of`), at that height along the normal.
        """
        d = np.asarray(d, dtype=float)
        p = self.origin + d[..., 0:1] * self.R[:, 0] + d[..., 1:2] * self.R[:, 1]
        if height is not None:
            p = p + (float(height) - self.height_of(self.origin)) * self.normal
        return p

    def displacement_of(self, p) -> np.ndarray:
        """(..., 3) robot points -> (..., 2) m map-plane displacement from the first touch."""
        q = (np.asarray(p, dtype=float) - self.origin) @ self.R
        return q[..., :2]

    def height_of(self, p):
        """(..., 3) robot points -> (...) m heights along the map normal (map datum if known)."""
        h = np.asarray(p, dtype=float) @ self.normal
        return h - self.base_height if self.base_height is not None else h

    def with_base_height(self, base_height: float) -> MapFrame:
        return MapFrame(self.R, self.origin, base_height)


def map_to_robot(p_map, rotation, translation) -> np.ndarray:
    """(..., 3) map-frame points of an object at pose (rotation, translation) -> robot frame:
    ``p_robot = rotation @ p_map + translation`` (the sim's ground-truth placement)."""
    return np.asarray(p_map, dtype=float) @ np.asarray(rotation).T + translation


def robot_to_map(p_robot, rotation, translation) -> np.ndarray:
    """The inverse of :func:`map_to_robot`: ``p_map = rotation^T (p_robot - translation)``."""
    return (np.asarray(p_robot, dtype=float) - translation) @ np.asarray(rotation)
