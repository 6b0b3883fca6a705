"""Archimedean spiral paths around the first touch (paper, Sec. 4.3, and the spiral baseline).

The paper writes p(k) = p0 + delta_r k [sin(2 pi gamma k), cos(2 pi gamma k)]: the radius grows
by ``pitch = delta_r / gamma`` per revolution. Here the spiral is parametrised by its pitch
and sampled at equal arc length, which is what a sweep or a sequence of touches needs.
"""

from __future__ import annotations

import numpy as np


def spiral_points(pitch: float, spacing: float, s_start: float, s_end: float) -> np.ndarray:
    """Points (K, 2) m of r = pitch * theta / (2 pi) at arc lengths s_start, s_start + spacing, ...

    up to and including s_end. Direction as the paper: [sin theta, cos theta] (starts along +y).
    """
    if not (pitch > 0 and spacing > 0):
        raise ValueError(f"pitch and spacing must be > 0, got {pitch}, {spacing}")
    b = pitch / (2 * np.pi)
    s = np.arange(s_start, s_end, spacing)
    s = np.append(s, s_end) if s.size == 0 or s[-1] < s_end else s
    theta = theta_of_arc(b, s)
    r = b * theta
    return np.stack([r * np.sin(theta), r * np.cos(theta)], axis=1)


def theta_of_arc(b: float, s: np.ndarray) -> np.ndarray:
    """Invert s(theta) = b/2 (theta sqrt(1 + theta^2) + asinh theta) by a few Newton steps."""
    s = np.asarray(s, dtype=float)
    theta = np.sqrt(2 * s / b)  # large-theta approximation as the start
    for _ in range(30):
        f = 0.5 * b * (theta * np.sqrt(1 + theta**2) + np.arcsinh(theta)) - s
        theta = np.maximum(theta - f / (b * np.sqrt(1 + theta**2)), 0.0)
    return theta


def arc_length_to_radius(pitch: float, radius: float) -> float:
    """Arc length of the spiral from its centre out to ``radius``."""
    b = pitch / (2 * np.pi)
    t = radius / b
    return 0.5 * b * (t * np.sqrt(1 + t * t) + np.arcsinh(t))
