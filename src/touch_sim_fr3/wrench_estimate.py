"""The external wrench as an FR3 estimates it (libfranka's O_F_ext_hat_K), for the fr3 profile.

ROS-free. The FR3 has a torque sensor in every joint, on the link side of the gearbox: it
reads the torque the gear passes to the link, after the joint's friction. libfranka's
external torque is that reading less what the robot's own dynamic model expects
(tau_ext = tau_J - model, ``tau_ext_hat_filtered``, low-pass filtered), and the external
wrench is that torque mapped through the Jacobian of the stiffness frame (here the tip:
F = (J J^T)^-1 J tau_ext). So the estimate is modelled where it arises, in joint space:

- the sensed external torque is the contact's, J_c^T f_c, read from MuJoCo's constraint
  rows of the tip's contacts (the joints' friction is on the motor side of the sensor and
  does not appear; a reading built from the commanded motor torque would count its 1.1 Nm,
  about 2 N at the tip, as external force: docs/fr3-profile.md);
- the model error: the robot's dynamic model has each link's mass and first moment a little
  off (a fixed draw), so at rest it reads the gravity torque of that error as external. Its
  size is scaled so that the wrench it gives at the home pose is ``wrench_bias`` N; it
  changes with the pose through the gravity torques and the Jacobian;
- noise, and the estimate's bandwidth: a first-order low-pass at ``wrench_cutoff`` Hz (a
  momentum observer's error dynamics are first order; Franka does not publish its gain).

Per control step: one masked product over the contact rows (none without a contact), one
6 x 7 product with the controller's (J J^T)^-1 J, the filter; the model error's gravity
torques every ``BIAS_EVERY`` steps (they change with the pose only). Numbers: docs/fr3-profile.md.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from touch_sim_fr3.robot_profile import MODEL_ERROR, NOISE, Fr3Settings, low_pass_gain

#: The first contact type among MuJoCo's constraint types (frictionless, pyramidal,
#: elliptic follow it); the rows before are joint friction, limits and equalities.
_FIRST_CONTACT = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
BIAS_EVERY = 10  # control steps between refreshes of the model error's torques
NOISE_BLOCK = 4096  # noise samples drawn at once
MASS_ERROR = 0.05  # relative std of each link's mass in the model error's draw
COM_ERROR = 0.005  # m std of each link's centre of mass in that draw
TORQUE_LEVER = 0.1  # m: torque noise = force noise x this lever (the probe's length)


def contact_joint_torque(model: mujoco.MjModel, data: mujoco.MjData, out: np.ndarray) -> None:
    """The joint torques (nv,) the contacts exert on the robot, J_c^T f_c, into ``out``:
    the constraint rows of contact type only (dense constraint Jacobian)."""
    n = data.nefc
    out[:] = 0.0
    if n == 0 or data.ncon == 0:  # (no contact, no contact rows: most steps)
        return
    rows = data.efc_type[:n] >= _FIRST_CONTACT
    if rows.any():
        J = data.efc_J[: n * model.nv].reshape(n, model.nv)
        out += J[rows].T.dot(data.efc_force[:n][rows])


class ModelError:
    """The gravity torque of the robot model's error, scaled to ``wrench_bias`` at home."""

    def __init__(self, pm, settings: Fr3Settings, q_home: np.ndarray):
        self.model, self.data = pm.model, pm.model.createData()
        rng = settings.rng(MODEL_ERROR)
        err = pin.Model(pm.model)
        for j in range(1, err.njoints):
            inertia = pm.model.inertias[j]
            m = inertia.mass * (1.0 + rng.normal(0.0, MASS_ERROR))
            # the first moment (mass x centre) is what gravity sees: perturb it directly
            h = inertia.mass * inertia.lever + inertia.mass * rng.normal(0.0, COM_ERROR, 3)
            err.inertias[j] = pin.Inertia(m, h / m, inertia.inertia)
        self.err_model, self.err_data = err, err.createData()
        # gravity is linear in the masses and first moments: scaling the error scales it
        F = _wrench_map(pm, self.data, q_home) @ self._unit_torque(q_home)
        size = float(np.linalg.norm(F[:3]))
        self.scale = settings.wrench_bias / size if size > 0 else 0.0

    def _unit_torque(self, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(
            self.err_model, self.err_data, q
        ) - pin.computeGeneralizedGravity(self.model, self.data, q)

    def torque(self, q: np.ndarray) -> np.ndarray:
        """Nm (7,): what the model error makes the estimator read as external at q."""
        return self.scale * self._unit_torque(q)


def _wrench_map(pm, data, q: np.ndarray) -> np.ndarray:
    """(J J^T)^-1 J (6, 7) of the tip at q: joint torques -> the wrench at the tip."""
    J = pin.computeFrameJacobian(
        pm.model, data, q, pm.tip_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), J)


class EstimatedWrench:
    """O_F_ext_hat_K of the simulated FR3: call ``update`` after every physics step."""

    def __init__(self, settings: Fr3Settings, model, pm, dt: float, q_home: np.ndarray):
        self.model = model
        self.gain = low_pass_gain(settings.wrench_cutoff, dt)
        self.bias = ModelError(pm, settings, q_home)
        # white noise in, so that the filtered estimate's noise is wrench_noise RMS
        std = settings.wrench_noise * np.sqrt((2.0 - self.gain) / self.gain)
        self._noise_std = np.array([std] * 3 + [std * TORQUE_LEVER] * 3)
        self._rng = settings.rng(NOISE)
        self._noise = np.zeros((0, 6))
        self._k = 0
        self._tau = np.zeros(model.nv)
        self._tau_bias = self.bias.torque(q_home)
        self._steps = 0
        X = _wrench_map(pm, self.bias.data, q_home)
        # The estimate (6,) on the robot, base frame, at the tip, as Python floats: its filter
        # on six numbers costs less in Python than numpy's ~1 us a call (the same IEEE sums).
        self._f = (X @ self._tau_bias).tolist()
        self._f_array: np.ndarray | None = None
        self._exerted: np.ndarray | None = None
        self._noise_rows: list = []
        self.peak = 0.0  # N: the largest |force component| since reset_peak
        self.last_peak = 0.0  # N: the largest |force component| of the last update
        self._X_bias = self._bias_of = self._x_bias = None  # X, tau_bias and X @ tau_bias

    @property
    def force(self) -> np.ndarray:
        """(6,) the estimate: the wrench ON the robot at the tip, base frame, bias included."""
        if self._f_array is None:
            self._f_array = np.array(self._f)
        return self._f_array

    @property
    def exerted(self) -> np.ndarray:
        """(6,) -force: the wrench the tool exerts, as the robot reports it; one read-only
        array per step (the touch reads it several times a cycle)."""
        if self._exerted is None:
            self._exerted = w = np.array([-v for v in self._f])
            w.flags.writeable = False
        return self._exerted

    def reset_peak(self) -> None:
        self.peak = 0.0

    def update(self, data: mujoco.MjData, q: np.ndarray, X: np.ndarray) -> np.ndarray:
        """One step: X is the controller's (J J^T)^-1 J at (about) this q. Returns the
        estimate (6,): the wrench ON the robot at the tip, base frame, bias included."""
        self.step(data, q, X)
        return self.force

    def step(self, data: mujoco.MjData, q: np.ndarray, X: np.ndarray) -> None:
        """``update`` without building the estimate's array (``force`` builds it when read)."""
        self._steps += 1
        if self._steps % BIAS_EVERY == 0:
            self._tau_bias = self.bias.torque(q)
        if self._k >= len(self._noise_rows):
            noise = self._rng.normal(0.0, 1.0, (NOISE_BLOCK, 6)) * self._noise_std
            self._noise_rows = noise.tolist()
            self._k = 0
        if data.ncon:
            contact_joint_torque(self.model, data, self._tau)
            x = X.dot(self._tau[:7] + self._tau_bias).tolist()
        else:  # no contact, no sensed torque: the bias's wrench, the same while X and it are
            if X is not self._X_bias or self._tau_bias is not self._bias_of:
                self._X_bias, self._bias_of = X, self._tau_bias
                self._x_bias = X.dot(self._tau_bias).tolist()
            x = self._x_bias
        n = self._noise_rows[self._k]
        self._k += 1
        g = self.gain
        # f += gain (x + noise - f), the first-order low-pass, written out per component
        f0, f1, f2, f3, f4, f5 = self._f
        x0, x1, x2, x3, x4, x5 = x
        n0, n1, n2, n3, n4, n5 = n
        f0 += ((x0 + n0) - f0) * g
        f1 += ((x1 + n1) - f1) * g
        f2 += ((x2 + n2) - f2) * g
        self._f = [
            f0,
            f1,
            f2,
            f3 + ((x3 + n3) - f3) * g,
            f4 + ((x4 + n4) - f4) * g,
            f5 + ((x5 + n5) - f5) * g,
        ]
        self._f_array = self._exerted = None
        self.last_peak = peak = max(abs(f0), abs(f1), abs(f2))
        if peak > self.peak:
            self.peak = peak
