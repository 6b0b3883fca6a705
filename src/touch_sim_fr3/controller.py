"""Cartesian impedance control of the probe tip on the controller's own Pinocchio model.

The law (libfranka / franka_ros2 Cartesian impedance example, plus the terms measured in
src/touch_sim_fr3/README.md, "Things learnt on the way", to reach 0.1 mm against the FR3's
joint friction):

    tau = J^T [ -K e - D (J dq - v_d) - K_i int(e) ]
          + N (k_n (q_n - q) - 2 sqrt(k_n) dq)          nullspace posture
          + c_f f_c tanh(tau_c / eps)                     static-friction feed-forward
          + C(q, dq) dq + g(q)                            (libfranka adds g itself; the sim not)

e = tip pose error (position; log3 for rotation, world axes), D = 2 zeta sqrt(K Lambda) per
axis with the task-space inertia Lambda, N = I - J^T (J J^T + lambda I)^-1 J. The integrator
is clamped and can be frozen along one axis (the approach axis in contact). The output obeys
the FR3's torque limits and its 1 Nm/ms torque-rate limit.

The law runs once per simulated millisecond, so its cost is mostly numpy's per-call overhead
(about 1 us a call on these small arrays), not arithmetic: ``torque`` stacks its terms into
two products, F = f_c - [K D K_i] [e; J dq; int(e)] and
[tau_c, tau_c / eps + dq / eps_v] = [F; q_n - q; dq]^T [J | J / eps; k_n N^T | ...], and keeps
its arrays between calls. The gains are read once, at construction (the lateral stiffness
again by ``set_lateral_stiffness``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from touch_sim_fr3.robot_model import TORQUE_LIMITS, TORQUE_RATE_LIMIT, PinocchioModel

_NEG_TORQUE_LIMITS = -TORQUE_LIMITS
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _spd_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A^-1 B for a symmetric positive definite A: LAPACK's Cholesky solve (dposv) directly,
    ~1/3 of np.linalg.solve's time on 6 x 6 (its Python checks); LU if A is not SPD."""
    _c, x, info = dposv(A, B)
    return x if info == 0 else np.linalg.solve(A, B)


@dataclass
class ImpedanceGains:
    k_lateral: float = 20000.0  # N/m: across the approach (holds the tip on impact, < 40 um)
    k_normal_stiff: float = 6000.0  # N/m: along the approach axis while moving
    k_normal_touch: float = 400.0  # N/m: along the approach axis while descending/pressing
    k_rot: float = 300.0  # Nm/rad
    damping_ratio: float = 1.0
    k_i_per_s: float = 5.0  # integral gain as a multiple of K per second (k_i = 5 K /s)
    i_force_max: float = 6.0  # N: clamp of the integral force per axis
    i_torque_max: float = 1.0  # Nm: clamp of the integral torque per axis
    k_null: float = 20.0  # Nm/rad nullspace posture stiffness
    null_lambda: float = 1e-8  # damping of (J J^T + lambda I)^-1 (1e-4 leaks, sim-facts)
    null_every: int = 5  # control cycles between refreshes of the nullspace projector
    friction_ff: float = 0.9  # fraction of the joint friction fed forward
    friction_eps: float = 0.2  # Nm: tanh width (stays under the 1 Nm/ms rate limit)
    friction_vel_eps: float = 0.002  # rad/s: tanh width of the desired-motion friction term
    friction_vel_source: str = "measured"  # "measured" dq, "desired" J^+ v_d, or "none"


class CartesianImpedance:
    """Tip-frame impedance controller; call ``torque(q, dq)`` once per 1 ms control cycle."""

    def __init__(
        self, pmodel: PinocchioModel, gains: ImpedanceGains, friction: np.ndarray, dt: float = 0.001
    ):
        self.pm = pmodel
        self.model, self.data, self.fid = pmodel.model, pmodel.data, pmodel.tip_frame
        # the tip's placement in data.oMf: a reference into Pinocchio's vector (a proxy that
        # reads the element each time), which the Jacobian call updates; made once, as each
        # data.oMf and each [fid] make a new proxy (~1/3 of reading the placement)
        self._oMf_tip = self.data.oMf[self.fid]
        self.gains = gains
        self.dt = dt
        self.friction = np.asarray(friction, dtype=float)
        self._friction_ff = gains.friction_ff * self.friction
        self.q_null = np.zeros(7)
        self.p_d = np.zeros(3)
        self.R_d = np.eye(3)
        self._av = np.zeros(6)  # [a_d; v_d] of the setpoint (linear, world)
        self._av_a, self._av_v = self._av[:3], self._av[3:]
        self._av_zero = True
        self._zero3 = np.zeros(3)
        self.f_c = np.zeros(6)  # Lambda a_d + D v_d
        self.moving = False
        # The measured-velocity friction term chatters against a stiff contact: the touch
        # turns it off at contact onset (then only the torque-direction term remains).
        self._velocity_friction = True
        self.axis = np.array([0.0, 0.0, -1.0])
        self.K = np.zeros((6, 6))
        self.D = np.zeros((6, 6))
        self.Ki = np.zeros((6, 6))
        self.i_mask = np.eye(6)
        self._i_held = False  # i_mask is zero: the integrator holds what it has
        self.i_limit = np.zeros(6)
        self._products()
        self._LD = np.zeros((6, 6))  # [Lambda[:, :3] D[:, :3]]: f_c = LD [a_d; v_d]
        self.tau_prev: np.ndarray | None = None
        self.lam = np.diag([10.0, 10.0, 10.0, 0.1, 0.1, 0.1])
        self._lam_version = 0  # counts the changes of lam (the design's cache key with the axis)
        self._axis_key = None
        self.p = np.zeros(3)
        self.R = np.eye(3)
        self.k_normal = gains.k_normal_stiff
        self._eye7 = np.eye(7)
        self._X = None
        self._N = None
        self._null_count = 0
        self._d_null = 2.0 * np.sqrt(gains.k_null)
        self._lam_eye = gains.null_lambda * np.eye(6)
        self._inv_eps = 1.0 / gains.friction_eps
        self._inv_vel_eps = 1.0 / gains.friction_vel_eps
        self._desired_vel = gains.friction_vel_source == "desired"
        self._measured_vel = gains.friction_vel_source == "measured"
        # the constants of the law as arrays of their operands' shapes (a Python float in a
        # ufunc call is converted first, ~1/3 of the call's time), the same products
        self._dt6 = np.full(6, dt)
        self._inv_eps67 = np.full((6, 7), self._inv_eps)
        self._inv_eps147 = np.full((14, 7), self._inv_eps)
        self._k_null77 = np.full((7, 7), gains.k_null)
        self._d_null77 = np.full((7, 7), -self._d_null)
        self._vel_rows = self._eye7 * self._inv_vel_eps  # the dq rows' dq / eps_v
        self._rate = np.full(7, TORQUE_RATE_LIMIT)
        self._lo, self._hi = np.zeros(7), np.zeros(7)  # the rate limit's bounds

    def _products(self) -> None:
        """The stacked products' arrays, kept between calls, and views of their parts (each
        slice of an array in ``torque`` would make a new view)."""
        # z = [e; J dq; int(e)] and G = [K D K_i]: F = f_c - G z (e and the integral are views)
        self._z = z = np.zeros(18)
        self.e, self.integral = z[:6], z[12:]
        self._z_pos, self._z_rot, self._z_vel = z[:3], z[3:6], z[6:12]
        self._G = np.zeros((6, 18))
        # w = [F; q_n - q; dq] and W (20, 14): w @ W = [tau_c, the friction's tanh argument]
        self._w = w = np.zeros(20)
        self._w_force, self._w_q, self._w_dq = w[:6], w[6:13], w[13:]
        self._W = W = np.zeros((20, 14))
        self._W_J, self._W_J_eps = W[:6, :7], W[:6, 7:]  # J and J / eps
        self._J_eps = np.zeros((6, 7))
        self._W_null, self._W_null_eps = W[6:, :7], W[6:, 7:]  # the nullspace rows
        self._null_block = B = np.zeros((14, 7))
        self._null_q, self._null_dq = B[:7], B[7:]
        self._W_dirty = True  # the nullspace rows of W need a rebuild

    # ---- model queries -------------------------------------------------------------------
    def tip_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip centre position and orientation from the controller's forward kinematics."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[self.fid]
        return oMf.translation.copy(), oMf.rotation.copy()

    def update_inertia(self, q: np.ndarray) -> None:
        """Task-space inertia Lambda = (J M^-1 J^T)^-1 at q (for the damping design)."""
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        self.lam = np.linalg.inv(J @ np.linalg.solve(M, J.T) + 1e-9 * np.eye(6))
        self._lam_version += 1
        self._design()

    @property
    def wrench_map(self) -> np.ndarray:
        """(J J^T + lambda I)^-1 J (6, 7) at the last ``torque`` call: joint torques -> the
        wrench at the tip (the estimate of touch_sim_fr3.wrench_estimate uses it)."""
        return self._X

    @property
    def v_d(self) -> np.ndarray:
        """(6,) the setpoint's velocity (linear, world; the angular part is 0)."""
        return np.concatenate((self._av[3:], self._zero3))

    @property
    def velocity_friction(self) -> bool:
        return self._velocity_friction

    @velocity_friction.setter
    def velocity_friction(self, on: bool) -> None:
        if bool(on) != self._velocity_friction:
            self._velocity_friction = bool(on)
            self._W_dirty = True  # its dq rows carry the term

    # ---- setpoints and gains -------------------------------------------------------------
    def set_axis_stiffness(self, axis: np.ndarray, k_normal: float) -> None:
        """Stiffness k_normal along ``axis`` (unit, world), k_lateral across it."""
        self.axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        self.k_normal = float(k_normal)
        self._design()

    def set_lateral_stiffness(self, k_lateral: float) -> None:
        """Stiffness across the axis (N/m) from now on: the gains' k_lateral, with the
        lateral damping designed again for it (the insertion softens it at contact)."""
        self.gains = replace(self.gains, k_lateral=float(k_lateral))
        self._axis_key = None  # the lateral parts are designed with the axis (_design_axis)
        self._design()

    def freeze_integrator_along_axis(self, frozen: bool) -> None:
        a = self.axis
        P = np.eye(6)
        if frozen:
            P[:3, :3] -= np.outer(a, a)
            # Drop what the integrator holds along the axis: that axis is force-controlled now.
            self.integral[:3] -= a * (a @ self.integral[:3])
        self.i_mask = P
        self._i_held = False

    def hold_integrator(self) -> None:
        """Freeze the integrator on every axis, keeping what it holds (the tip is in contact:
        integrating a wall's push-back would wind it up and press the tip into the wall)."""
        self.i_mask = np.zeros((6, 6))
        self._i_held = True

    def reset_integrator(self) -> None:
        self.integral[:] = 0.0

    def _design(self) -> None:
        """K, D (and the feed-forward f_c with D) for the current axis, k_normal and Lambda.
        A stiffness ramp (the retract stiffens the axis every cycle) changes only k_normal:
        the parts that depend on the axis and Lambda alone are kept (``_design_axis``)."""
        key = (self._lam_version, tuple(self.axis.tolist()))
        if key != self._axis_key:
            self._design_axis()
            self._axis_key = key
        g, Pa = self.gains, self._Pa
        K = self._K0.copy()
        K[:3, :3] = self._K_lat + self.k_normal * Pa
        # Damping per principal direction: 2 zeta sqrt(k m), m = direction's task inertia.
        D = self._D0.copy()
        D[:3, :3] = 2 * g.damping_ratio * (self._D_lat + np.sqrt(self.k_normal * self._m_a) * Pa)
        self.K, self.D = K, D
        self._G[:, :6], self._G[:, 6:12] = K, D
        self._LD[:, 3:] = D[:, :3]
        self.f_c = self._LD.dot(self._av)  # the damping changed: refresh the feed-forward

    def _design_axis(self) -> None:
        """What the design takes from the axis and Lambda: the projectors, the lateral and
        rotational stiffness and damping, the integrator's gains and clamps."""
        g = self.gains
        a = self.axis
        self._Pa = Pa = np.outer(a, a)
        Pl = np.eye(3) - Pa
        self._K_lat = g.k_lateral * Pl
        self._K0 = np.zeros((6, 6))
        self._K0[3:, 3:] = g.k_rot * np.eye(3)
        lam_p = self.lam[:3, :3]
        self._m_a = float(a @ lam_p @ a)
        m_l = float(np.trace(Pl @ lam_p) / 2)
        self._D_lat = np.sqrt(g.k_lateral * m_l) * Pl
        m_r = float(np.trace(self.lam[3:, 3:]) / 3)
        self._D0 = np.zeros((6, 6))
        self._D0[3:, 3:] = 2 * g.damping_ratio * np.sqrt(g.k_rot * m_r) * np.eye(3)
        Ki = np.zeros((6, 6))
        Ki[:3, :3] = g.k_i_per_s * g.k_lateral * Pl + g.k_i_per_s * g.k_normal_stiff * Pa
        Ki[3:, 3:] = g.k_i_per_s * g.k_rot * np.eye(3)
        self.Ki = Ki
        # Clamp the integral state so that |Ki int| stays under the force/torque clamps.
        kd = np.diag(Ki).copy()
        kd[kd <= 0] = 1.0
        self.i_limit = np.concatenate([np.full(3, g.i_force_max), np.full(3, g.i_torque_max)]) / kd
        self._neg_i_limit = -self.i_limit
        self._clamp_integral()  # (a held integrator is not clamped in ``torque``)
        self._G[:, 12:] = Ki
        self._LD[:, :3] = self.lam[:, :3]

    def _clamp_integral(self) -> None:
        """|K_i int| within the clamps, in place (np.clip costs ~4 us a call on 6-vectors)."""
        ie = self.integral
        np.minimum(np.maximum(ie, self._neg_i_limit, out=ie), self.i_limit, out=ie)

    def set_target(
        self,
        p_d: np.ndarray,
        R_d: np.ndarray,
        v_d: np.ndarray | None = None,
        a_d: np.ndarray | None = None,
    ) -> None:
        """Tip setpoint: position, orientation, linear velocity and acceleration (world)."""
        self.p_d = p_d
        self.R_d = R_d
        self.moving = v_d is not None
        if v_d is None and a_d is None:
            if self._av_zero:
                return  # at rest, as before: f_c stays 0
            self._av[...] = 0.0
            self._av_zero = True
        else:
            # [a_d; v_d] (in place); v_d's angular part is 0. One product for the
            # feed-forward: the setpoint moves every cycle of a move.
            zero3 = self._zero3
            self._av_a[...] = zero3 if a_d is None else a_d
            self._av_v[...] = zero3 if v_d is None else v_d
            self._av_zero = False
        # Inertial feed-forward Lambda a_d (without it a 1 m/s^2 move lags by mm) + D v_d.
        self.f_c = self._LD.dot(self._av)

    def start(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Initialise the torque-rate limiter at the current gravity/bias torque."""
        self.tau_prev = pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    # ---- the law ---------------------------------------------------------------------------
    def torque(self, q: np.ndarray, dq: np.ndarray, integrate: bool = True) -> np.ndarray:
        """Joint torques (7,) Nm for joint positions q and velocities dq; integrate=False
        holds the integrator (while a setpoint moves)."""
        model, data, g = self.model, self.data, self.gains
        J = pin.computeFrameJacobian(model, data, q, self.fid, _LWA)  # (sets oMf[fid])
        H = self._oMf_tip.homogeneous  # one copy out of Pinocchio: p and R are views
        self.p = p = H[:3, 3]
        self.R = R = H[:3, :3]
        z = self._z  # [e; J dq; int(e)]
        np.subtract(p, self.p_d, out=self._z_pos)
        self._z_rot[...] = pin.log3(R.dot(self.R_d.T))
        np.dot(J, dq, out=self._z_vel)
        if integrate and not self._i_held:
            self.integral += np.multiply(self.i_mask.dot(self.e), self._dt6)
            self._clamp_integral()
        w, W = self._w, self._W
        # F = f_c - K e - D J dq - K_i int(e), f_c = Lambda a_d + D v_d (set with the target)
        np.subtract(self.f_c, self._G.dot(z), out=self._w_force)
        # Nullspace projector N = I - J^T (J J^T + lambda I)^-1 J (sim-facts: lambda ~ 1e-8).
        # The 6x6 solve is the costliest line of the law; J changes little in a few ms, so
        # the projector is refreshed every `null_every` cycles.
        self._null_count -= 1
        if self._null_count <= 0 or self._X is None:
            self._X = _spd_solve(J.dot(J.T) + self._lam_eye, J)
            self._N = self._eye7 - J.T.dot(self._X)
            self._null_count = g.null_every
            self._W_dirty = True
        if self._W_dirty:
            self._nullspace_rows()
        self._W_J[...] = J
        self._W_J_eps[...] = np.multiply(J, self._inv_eps67, out=self._J_eps)
        np.subtract(self.q_null, q, out=self._w_q)
        self._w_dq[...] = dq
        # tau_c = J^T F + N (k_n (q_n - q) - 2 sqrt(k_n) dq); the friction feed-forward's
        # argument tau_c / eps (+ dq / eps_v): in the direction of the commanded torque, plus
        # (default "measured") of the joint's motion, else a compliant axis lags by f_c / K
        # (mm at 400 N/m); the touch turns the motion term off in contact, where it chatters.
        # ("desired", J^+ v_d, keeps pushing sideways once the tip is stopped: not used.)
        out = w.dot(W)
        tau, arg = out[:7], out[7:]
        if self._desired_vel and self.moving:
            arg += (self._X.T @ self.v_d) * self._inv_vel_eps
        np.tanh(arg, out=arg)
        arg *= self._friction_ff
        tau += arg
        tau += pin.nonLinearEffects(model, data, q, dq)
        prev = self.tau_prev
        if prev is not None:  # within TORQUE_RATE_LIMIT of the last torque
            np.maximum(tau, np.subtract(prev, self._rate, out=self._lo), out=tau)
            np.minimum(tau, np.add(prev, self._rate, out=self._hi), out=tau)
        np.minimum(np.maximum(tau, _NEG_TORQUE_LIMITS, out=tau), TORQUE_LIMITS, out=tau)
        self.tau_prev = tau
        return tau

    def _nullspace_rows(self) -> None:
        """W's rows of q_n - q and dq: k_n N^T and -2 sqrt(k_n) N^T, for tau_c and (/ eps)
        for the friction's argument, which also gets dq / eps_v with the velocity term."""
        # (built in a contiguous array, then copied: strided outputs cost ~3 x)
        B, NT = self._null_block, self._N.T
        np.multiply(NT, self._k_null77, out=self._null_q)
        np.multiply(NT, self._d_null77, out=self._null_dq)
        self._W_null[...] = B
        np.multiply(B, self._inv_eps147, out=B)
        if self._measured_vel and self._velocity_friction:
            self._null_dq += self._vel_rows
        self._W_null_eps[...] = B
        self._W_dirty = False
