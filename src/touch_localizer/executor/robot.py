"""The robot interface of the guarded touch: what the state machine needs of an arm.

Four things every Cartesian-impedance robot offers (franka_ros2's
cartesian_impedance_example_controller, FZI's cartesian_controllers, the MuJoCo sim):
command a target pose of the tool, read the tool pose, read the external wrench, read the
clock; plus ``cycle`` (one control period passes). Poses are the probe tip's centre in the
robot base frame, metres; rotations (3, 3) with the tool's z along the approach.

The compliance calls let a robot whose controller the executor owns (the sim) soften the
approach axis for the descent, as the paper's robot did; a fixed-gain controller ignores them
(``FixedGains``): its equilibrium simply moves into the surface and the spring builds the
force.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class ToolRobot(Protocol):
    dt: float  # s: control period (one ``cycle``)

    def now(self) -> float:
        """Robot clock, s."""

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The newest measured tool pose (p (3,), R (3, 3)), base frame."""

    def wrench(self) -> np.ndarray:
        """The newest external wrench (6,) in the base frame, untared, as the force the tool
        exerts on its surroundings (pressing along the approach a reads f @ a > 0)."""

    # Optional: ``wrench_samples() -> (k, 6)``, the wrench samples that arrived for the last
    # cycle (a robot whose feedback is streamed: none, one or several). Without it each
    # cycle's ``wrench()`` is one fresh sample (GuardedTouch.fresh_wrench_samples).

    def commanded_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The pose currently commanded (p, R)."""

    def command(self, p, R, v=None, acc=None) -> None:
        """New target pose, with the setpoint's velocity and acceleration when it moves."""

    def cycle(self, integrate: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """One control period passes; returns the tool pose that period's control acted on
        (its feedback sample). ``integrate=False``: the setpoint is moving, a controller with
        an integrator holds it."""

    def reachable(self, centres: np.ndarray, R: np.ndarray) -> tuple[int, str] | None:
        """None if every tip centre (n, 3) is reachable with orientation R, else (index of
        the first one that is not, why)."""

    def recover(self) -> None:
        """After a fault mid-motion: bring the arm to a safe rest."""

    # ---- compliance (no-ops for a fixed-gain controller) ------------------------------------
    def refresh_dynamics(self) -> None: ...

    def set_axis_stiffness(self, axis: np.ndarray, k: float) -> None: ...

    def begin_compliant(self, axis: np.ndarray, k: float) -> None:
        """Descent: stiffness k along axis, the controller's integrator frozen along it."""

    def contact_onset(self) -> None: ...

    def end_compliant(self) -> None: ...

    def move_done(self) -> None: ...


class FixedGains:
    """Compliance calls for a robot whose controller gains the executor does not own."""

    def refresh_dynamics(self) -> None:
        pass

    def set_axis_stiffness(self, axis, k) -> None:
        pass

    def begin_compliant(self, axis, k) -> None:
        pass

    def contact_onset(self) -> None:
        pass

    def end_compliant(self) -> None:
        pass

    def move_done(self) -> None:
        pass
