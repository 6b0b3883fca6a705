"""Inverse kinematics for reachability checks and the starting posture (Pinocchio CLIK)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from touch_localizer.executor.motion import tool_rotation  # noqa: F401 - re-exported

# FR3 "ready" posture (libfranka examples): elbow up, flange pointing down.
READY_Q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
SHOULDER = np.array([0.0, 0.0, 0.333])
REACH = 0.855  # m: FR3 maximum reach from the shoulder (datasheet), to the flange
JOINT_MARGIN = 0.05  # rad: keep this far from the joint limits


def solve_ik(
    pm,
    p_target: np.ndarray,
    R_target: np.ndarray,
    q0: np.ndarray,
    iters: int = 200,
    tol: float = 1e-6,
) -> tuple[np.ndarray, bool, str]:
    """Damped least-squares IK of the tip frame; returns (q, ok, reason).

    ok requires convergence and every joint at least JOINT_MARGIN inside its limits.
    """
    model, data, fid = pm.model, pm.data, pm.tip_frame
    lo = model.lowerPositionLimit + JOINT_MARGIN
    hi = model.upperPositionLimit - JOINT_MARGIN
    q = np.clip(np.array(q0, dtype=float), lo, hi)
    target = pin.SE3(R_target, np.asarray(p_target, dtype=float))
    err = np.inf
    for _ in range(iters):
        pin.framesForwardKinematics(model, data, q)
        cur = data.oMf[fid]
        e = np.concatenate(
            [cur.translation - target.translation, pin.log3(cur.rotation @ target.rotation.T)]
        )
        err = float(np.linalg.norm(e[:3]) + 0.1 * np.linalg.norm(e[3:]))
        if err < tol:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        dq = -J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e)
        step = np.max(np.abs(dq))
        if step > 0.2:
            dq *= 0.2 / step
        q = np.clip(q + dq, lo, hi)
    if err >= 1e-4:
        return q, False, f"no joint solution within the joint limits (residual {err * 1e3:.2f} mm)"
    return q, True, ""


def check_reachable(
    pm, p_tip: np.ndarray, R_tool: np.ndarray, q0: np.ndarray, probe_length: float
) -> tuple[bool, str, np.ndarray]:
    """Is the tip pose reachable (workspace sphere, then IK within the joint limits)?"""
    p_tip = np.asarray(p_tip, dtype=float)
    flange = p_tip - probe_length * R_tool[:, 2]
    dist = float(np.linalg.norm(flange - SHOULDER))
    if dist > REACH:
        return (
            False,
            (
                f"unreachable: flange {dist:.3f} m from the shoulder, beyond the FR3's "
                f"{REACH} m reach"
            ),
            q0,
        )
    q, ok, why = solve_ik(pm, p_tip, R_tool, q0)
    if not ok:
        return False, f"unreachable: {why}", q0
    return True, "", q
