"""Insertion in the sim: the tool goes into the reported hole under lateral compliance.

ROS-free. After a successful localization the robot moves the tool above the hole (stiffly,
rising before it traverses: ``GuardedTouch.approach_path``), settles, tares the F/T sensor,
then pushes the setpoint along the insertion axis with a soft axis (``K_AXIAL``): stiff across
it until the tool nears the entry (``SOFT_ABOVE``) or meets a face, with a soft lateral
stiffness from then on (``K_LATERAL``, the paper's lateral compliance, Sec. 4) so that an
inclined contact can push the tool sideways into the bore. (Soft all the way, the arm's
joint friction let the tool's axis drift 0.2-0.35 mm across the free descent: at the capture
region's edge it then landed beside it; docs/benchmarks.md, "Localized but not inserted".)
It succeeds when the tool's end reaches ``depth`` past the entry within ``time_limit`` of
descent, with the sustained contact force (the lowest reading of the last ``FORCE_WINDOW``
s, so the ~200 N impact spike of 1-2 ms does not count) never above ``max_force``. Then the
tool is pulled straight out.

What the tool is (README.md, "Insertion"): the sim's object is the bare surface the map's
labels give (``surface.grid_from_map``). For a probe-tip map that is the real bore and the
inserted tool is the probe's sphere. For a tool-space map (``audio_pin``,
``taskboard_probe_pin``: labels give what the tool's AXIS feels,
``touch_localizer.mapping.tool_model``) the grid is the tool's configuration space: its goal
is the capture region, where the cylinder with its chamfer slides in. There the sphere tip
at the tool's axis stands in for the cylinder, so the insertion check is geometric (the axis
within the capture region, and the descent reaching depth in the sim), not a cylinder
sliding on a chamfer in MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from touch_localizer.core.insertion import InsertRequest
from touch_localizer.executor.result import TouchFault

K_AXIAL = 1000.0  # N/m along the axis: 5 mm past a blocking face presses 5 N
# N/m across it from contact on (before it the controller's own, 20000: the free descent
# stays on the commanded axis): soft enough that 1 N of wall or chamfer force moves
# the tool 0.5 mm, stiff enough that the arm's joint friction (~2 N at the tip, 90 % fed
# forward) leaves it within 0.3 mm of the axis (500 N/m: 1.2 mm, measured at the true hole)
K_LATERAL = 2000.0
# m: compliant across the axis from this far above the entry on (before the tool can meet a
# rim there): the free descent's drift against the joints' friction was 0.25 mm in 0.77 s
# (docs/benchmarks.md, "Localized but not inserted"), so about 0.02 mm over these 0.05 s
SOFT_ABOVE = 0.0005
PUSH_PAST = 0.005  # m: the setpoint goes this far past the requested depth
INSERT_SPEED = 0.01  # m/s of the setpoint along the axis
CLEARANCE = 0.005  # m: the start is this far above the object's highest face
FORCE_WINDOW = 0.01  # s: a force counts when it lasts this long (the touch's debounce)
DEPTH_TOLERANCE = 1e-4  # m: the depth counts as reached within this


@dataclass
class InsertResult:
    inserted: bool = False
    depth: float = 0.0  # m: deepest the tool's end got past the entry, along the axis
    peak_force: float = 0.0  # N: the highest sustained contact force (FORCE_WINDOW)
    reason: str = ""
    sim_time: float = 0.0  # s: the whole request (approach, insertion, retract)
    descent_time: float = 0.0  # s: from the start of the push to success or its end
    lateral: float = 0.0  # m: largest distance of the tool's axis from the goal's axis
    depths: list = field(default_factory=list)  # (t, depth) every 10 ms, for feedback
    # (t, depth, force, x, y, z) every 10 ms of the push: s since it began, m, N (the contact
    # force's magnitude), the tool end's position (robot frame, m); for plots of an insertion
    # (scripts/plot_insertion.py)
    trace: list = field(default_factory=list)


def insert(robot, req: InsertRequest, top_along_normal: float, feedback=None) -> InsertResult:
    """Insert the tool of ``robot`` (a ``TouchRobot``) for the checked request.

    ``top_along_normal``: coordinate of the object's highest face along the map normal
    (-axis), robot frame. ``feedback(depth)`` is called every 10 ms of the push.
    Never raises for a bad or failed insertion: the result says why; the arm ends at rest."""
    gt = robot.touching
    a = req.axis
    R_goal = gt.orientation(a)
    r = robot.tip_radius
    t_begin = robot.now()
    # the start: on the axis, CLEARANCE above the highest face (tip centre = end - r a)
    above = float(top_along_normal + (req.entry @ a) + CLEARANCE)
    c0 = req.entry - a * above - r * a
    c_end = req.entry + a * (req.depth + PUSH_PAST) - r * a
    bad = robot.reachable(np.array([c0, c_end]), R_goal)
    if bad is not None:
        i, why = bad
        where = ("start above the hole", "end of the insertion")[i]
        return InsertResult(reason=f"refused: {why} ({where})", sim_time=0.0)
    try:
        gt.check_in_workspace(np.array([c0, c_end]), "insertion path")
    except TouchFault as exc:
        return InsertResult(reason=f"refused: {exc}")
    res = InsertResult()
    k_lateral = robot.ctrl.gains.k_lateral  # the controller's own, restored after the push
    try:
        robot.refresh_dynamics()
        gt.approach_path(c0, a, R_goal)
        gt.idle(robot.motion.settle_time)
        gt.do_tare()
        robot.begin_compliant(a, K_AXIAL)
        # the integrator holds (it would fight the compliance); the velocity friction term
        # stays on: without it the lateral lag grows to ~1 mm in free descent
        robot.ctrl.hold_integrator()
        _push(robot, gt, req, c0, R_goal, res, feedback)
        robot.ctrl.set_lateral_stiffness(k_lateral)
        gt.retract(c0, a, R_goal)
    except TouchFault as exc:
        robot.ctrl.set_lateral_stiffness(k_lateral)
        robot.recover()
        res.inserted = False
        res.reason = f"fault: {exc}"
    res.sim_time = robot.now() - t_begin
    return res


def _push(robot, gt, req: InsertRequest, c0, R_goal, res: InsertResult, feedback) -> None:
    """Move the setpoint along the axis until the depth is reached, the force limit is hit,
    the time limit ends or the setpoint is PUSH_PAST beyond the depth (then it waits); the
    lateral stiffness drops to K_LATERAL SOFT_ABOVE above the entry, or at the first contact
    force above the entry (a higher face)."""
    a, dt, r = req.axis, gt.dt, robot.tip_radius
    n_window = max(2, int(round(FORCE_WINDOW / dt)))
    recent = np.zeros(n_window)
    onset = gt.motion.contact_onset_force
    soft = False
    s0 = float(((c0 + r * a) - req.entry) @ a)  # the tool end's depth at the start (< 0)
    s_end = req.depth + PUSH_PAST
    t0 = robot.now()
    k = 0
    while True:
        t = robot.now() - t0
        s = min(s_end, s0 + INSERT_SPEED * t)
        gt.command(c0 + a * (s - s0), R_goal)
        gt.cycle(integrate=False)
        k += 1
        end = robot.tip_pose()[0] + r * a
        off = end - req.entry
        depth = float(off @ a)
        res.lateral = max(res.lateral, float(np.linalg.norm(off - a * depth)))
        res.depth = max(res.depth, depth)
        recent[k % n_window] = float(np.linalg.norm(gt.wrench()[:3]))
        if k >= n_window:
            res.peak_force = max(res.peak_force, float(recent.min()))
        if not soft and (depth >= -SOFT_ABOVE or recent[k % n_window] > onset):
            robot.ctrl.set_lateral_stiffness(K_LATERAL)  # at the entry or on a face
            soft = True
        if k % 10 == 0:
            res.depths.append((robot.now(), depth))
            res.trace.append((robot.now() - t0, depth, float(recent[k % n_window]), *end))
            if feedback is not None:
                feedback(depth)
        res.descent_time = robot.now() - t0
        if res.peak_force > req.max_force:
            res.reason = (
                f"force limit: {res.peak_force:.1f} N for {FORCE_WINDOW * 1e3:.0f} ms "
                f"(limit {req.max_force:g} N) at depth {res.depth * 1e3:.2f} mm"
            )
            return
        if res.depth >= req.depth - DEPTH_TOLERANCE:
            res.inserted = True
            res.reason = f"inserted to {res.depth * 1e3:.2f} mm in {res.descent_time:.2f} s"
            return
        if res.descent_time >= req.time_limit:
            res.reason = (
                f"time limit: depth {res.depth * 1e3:.2f} of {req.depth * 1e3:.2f} mm after "
                f"{req.time_limit:g} s (force {res.peak_force:.1f} N): blocked, not in the bore"
            )
            return
