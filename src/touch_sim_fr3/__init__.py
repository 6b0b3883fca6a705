"""MuJoCo simulation of a Franka Research 3 with a touch probe, and its ROS node."""

import os as _os

# MuJoCo picks its OpenGL backend when it is first imported. Headless (no DISPLAY) the
# pictures need EGL (or osmesa, set MUJOCO_GL yourself); without a usable GL the renderer
# reports it and the sim runs on without pictures. Nothing else depends on this.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"
