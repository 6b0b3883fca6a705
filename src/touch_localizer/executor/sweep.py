"""The continuous sweep of the spiral method (paper, Sec. 3.4 "continuous spiral + registration").

Touch down at the start like a discrete touch, then keep the tip pressed with a set force,
compliant along the approach, while the lateral setpoint slides through the waypoints at a
constant speed. The tip's lowest point is sampled every ``sample_spacing`` of lateral motion;
the sweep ends when the tip falls ``drop_depth`` below the last sample (into the hole).
Built on the public steps of ``GuardedTouch``.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.result import CONTACT, FAULT, ForceLimit, TouchFault, TouchResult

MAX_WAYPOINTS = 20000
MAX_PATH = 0.3  # m


def _validate(gt: GuardedTouch, waypoints, press_force, sample_spacing, drop_depth, a, R_goal, c0):
    wps = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    if len(wps) == 0:
        raise TouchFault("invalid sweep: no waypoints")
    if len(wps) > MAX_WAYPOINTS:
        raise TouchFault(f"invalid sweep: {len(wps)} waypoints (limit {MAX_WAYPOINTS})")
    for name, v, hi in (
        ("press_force", press_force, gt.motion.max_force_threshold),
        ("sample_spacing", sample_spacing, 0.05),
        ("drop_depth", drop_depth, 0.05),
    ):
        if not (np.isfinite(v) and 0 < v <= hi):
            raise TouchFault(f"invalid sweep: {name} {v!r} not in (0, {hi}]")
    # Lateral path: the waypoints projected onto the plane through c0 normal to the approach.
    lat = wps - np.outer((wps - c0) @ a, a)
    path = np.vstack([c0, lat])
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    if length > MAX_PATH:
        raise TouchFault(f"invalid sweep: path {length:.3f} m long (limit {MAX_PATH} m)")
    gt.check_in_workspace(lat, "sweep waypoint")
    idx = np.unique(np.linspace(0, len(lat) - 1, min(len(lat), 8)).astype(int))
    bad = gt.robot.reachable(lat[idx], R_goal)
    if bad is not None:
        raise TouchFault(f"{bad[1]} (waypoint {idx[bad[0]]})")
    return path, length


def run_sweep(
    gt: GuardedTouch,
    start,
    approach,
    max_travel,
    speed,
    force_threshold,
    waypoints,
    press_force,
    sample_spacing,
    drop_depth,
) -> TouchResult:
    """Touch down at start, then slide pressed through the waypoints; never raises for bad
    requests (FAULT with a reason instead)."""
    robot = gt.robot
    t_begin = robot.now()
    try:
        start, a, c0, R_goal = gt.validate(start, approach, max_travel, speed, force_threshold)
        path, _ = _validate(gt, waypoints, press_force, sample_spacing, drop_depth, a, R_goal, c0)
    except TouchFault as exc:
        return TouchResult(status=FAULT, reason=str(exc), stamp=robot.now())
    try:
        down, phases = gt.touch_down(c0, a, R_goal, max_travel, speed, force_threshold)
        if down.status != CONTACT:
            t = robot.now()
            gt.retract(c0, a, R_goal)
            phases["retract"] = robot.now() - t
            down.phases = phases
            res = down
        else:
            res = _slide(
                gt,
                a,
                c0,
                R_goal,
                max_travel,
                path,
                press_force,
                sample_spacing,
                drop_depth,
                down,
                phases,
            )
    except ForceLimit as exc:
        return gt.force_limit_fault(exc, c0, a, R_goal, t_begin)
    except TouchFault as exc:
        return gt.fault(exc, t_begin)
    res.sim_time = robot.now() - t_begin
    return res


def _slide(
    gt, a, c0, R_goal, max_travel, path, press_force, sample_spacing, drop_depth, down, phases
) -> TouchResult:
    robot, m, r, dt = gt.robot, gt.motion, gt.tip_radius, gt.dt
    t = robot.now()
    # Pressing: the setpoint along the approach rides `offset` ahead of the tip, so the
    # spring pushes with K * offset; an integral loop on the measured force trims the offset
    # (joint stiction otherwise carries part of the press force). A virtual floor at
    # max_travel from the start caps the setpoint.
    k_press = gt.stiffness.touching
    offset = press_force / k_press
    offset_max = 3.0 * press_force / k_press
    k_force = m.sweep_force_gain / k_press  # m of offset per N of force error per second
    k_stiff = gt.stiffness.moving
    P = np.eye(3) - np.outer(a, a)
    seg = np.diff(path, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    total = cum[-1]
    v = m.sweep_speed
    p_tip, _ = robot.tool_pose()
    samples = [p_tip + r * a]
    # The surface level a drop is measured from: the highest of the recent samples, so that
    # a fall spread over several sample spacings still counts as one drop.
    n_recent = max(3, int(np.ceil(m.sweep_drop_window / sample_spacing)))
    last_lat = P @ p_tip
    dropped = False
    forces = []
    over = 0  # cycles in a row over the absolute force limit
    s = 0.0  # path length done (the lateral setpoint pauses while climbing)
    climbing = False
    climb_from = 0.0  # depth where a step stopped the tip (set when climbing starts)
    lift = 0.0
    n_max = int(np.ceil((total / v + m.sweep_climb_time_max) / dt))
    last_depth = float((p_tip - c0) @ a) - float(gt.tracking_error @ a)  # the descent's setpoint
    depth_rate = m.max_speed * dt
    for k in range(1, n_max + 1):
        if not climbing:
            s = min(s + v * dt, total)
        i = min(int(np.searchsorted(cum, s, side="right") - 1), len(seg) - 1)
        u = seg[i] / seg_len[i] if seg_len[i] > 0 else np.zeros(3)
        lat = path[i] + u * (s - cum[i])
        if climbing:
            # Stiff along the approach, the setpoint rising at climb speed from where the
            # step stopped the tip; the lateral setpoint waits ahead of it.
            lift += m.sweep_climb_speed * dt
            depth = climb_from - lift
        else:
            depth = min(float((p_tip - c0) @ a) + offset, max_travel)
        # the setpoint moves along the approach at most at the approach speed limit: no step
        # when the press starts (from the descent's lead, about threshold / K, to
        # press_force / K) or a climb begins or ends (a real robot's command checks refuse
        # a step of mm in one cycle, streamed_robot)
        depth = min(max(depth, last_depth - depth_rate), last_depth + depth_rate)
        last_depth = depth
        p_d = P @ lat + a * (a @ c0) + a * depth
        gt.command(p_d, R_goal, -a * m.sweep_climb_speed if climbing else u * v)
        gt.cycle(integrate=False)  # sliding against friction: no integral wind-up
        p_tip, _ = robot.tool_pose()
        low = p_tip + r * a
        f3 = gt.wrench()[:3]
        f = float(f3 @ a)
        over = gt.check_force_limit(float(f3 @ f3), over)
        lag = float(np.linalg.norm(P @ (p_tip - p_d)))
        if not climbing:
            forces.append(f)
            offset = min(max(offset + k_force * (press_force - f) * dt, 0.0), offset_max)
        level = min(float(q @ a) for q in samples[-n_recent:])
        if float(low @ a) - level > drop_depth:
            samples.append(low)
            dropped = True
            break
        if np.linalg.norm(P @ p_tip - last_lat) >= sample_spacing:
            samples.append(low)
            last_lat = P @ p_tip
        if climbing:
            if lag < m.sweep_climb_done_lag:  # over the edge: press and slide again
                climbing = False
                robot.set_axis_stiffness(a, k_press)
                offset = press_force / k_press
            elif float((p_tip - c0) @ a) < 0.0:  # a step higher than the start: give up
                samples.append(low)
                break
        elif lag > m.sweep_climb_lag:
            # Held back by a step up: lift over it (a pressed sphere cannot climb a step
            # higher than its radius) instead of dragging the arm against it.
            climbing = True
            climb_from = float((p_tip - c0) @ a)
            lift = 0.0
            robot.set_axis_stiffness(a, k_stiff)
        if s >= total and not climbing:
            break
        if k % 50 == 0:
            gt.check_tracking_touch(a)
    if climbing:
        robot.set_axis_stiffness(a, k_press)
    phases["sweep"] = robot.now() - t
    p_end = samples[-1]
    t = robot.now()
    # Retract along the approach to the start's level above where the sweep ended.
    gt.retract(P @ (p_end - r * a) + a * (a @ c0), a, R_goal)
    phases["retract"] = robot.now() - t
    return TouchResult(
        status=CONTACT,
        point=p_end,
        force=float(np.mean(forces)) if forces else 0.0,
        travel=down.travel,
        stamp=down.stamp,
        samples=np.array(samples),
        dropped=dropped,
        phases=phases,
        lateral_error=down.lateral_error,
    )
