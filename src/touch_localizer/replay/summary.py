"""Per-touch analysis of a recording: targets matched to contacts and search states.

ROS-free: works on `replay_io.Recording` (decoded with rosbags from the file's own schemas).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

CONTACT_STATUS = {0: "contact", 1: "no_contact", 2: "fault"}


@dataclass
class TouchRow:
    goal_id: str
    touch: int  # 1-based within its goal
    target_id: int
    mode: str
    t_target: float  # s since the recording's first message
    t_contact: float
    duration_s: float  # target issued -> contact received
    start: list  # m, robot frame
    approach: list
    status: str
    contact: list  # m, robot frame
    force: float
    region: str = ""
    candidate_area_mm2: float = float("nan")
    estimate: list = field(default_factory=list)
    latency_ms: float = float("nan")  # this contact -> next target of the goal (recorder clock)


@dataclass
class GoalSummary:
    goal_id: str
    method: str
    touches: int
    duration_s: float
    final_region: str
    estimate: list
    found: bool
    error_mm: float | None = None  # lateral, vs /ground_truth/hole
    hole_used: str = ""  # "result" (from --result) or "last touch" / "estimate"


def log_clock(rec) -> str:
    """Which clock the recording's stamps and log times are on: the sim's when it has /clock
    (the recorder logs at header stamps, docs/ARCHITECTURE.md "ROS topics")."""
    return "sim time" if rec.on("/clock") else "wall clock"


def _xyz(p) -> list:
    return [float(p.x), float(p.y), float(p.z)]


def touch_rows(rec) -> list[TouchRow]:
    """Every answered target, in order, with the search state that followed its contact."""
    t0 = rec.messages[0].log_time if rec.messages else 0
    wanted = {"/touch/probe_target", "/touch/contact", "/touch/search_state"}
    targets: dict[int, tuple[float, object]] = {}
    rows: list[TouchRow] = []
    waiting_state: list[TouchRow] = []
    for m in rec.messages:
        if m.topic not in wanted:
            continue
        msg = rec.decode(m)
        t = (m.log_time - t0) * 1e-9
        if m.topic == "/touch/probe_target":
            targets[msg.target_id] = (t, msg)
            # latency: the previous row (same goal pending) gets this target as its successor
            if rows and np.isnan(rows[-1].latency_ms) and rows[-1].t_contact <= t:
                rows[-1].latency_ms = (t - rows[-1].t_contact) * 1e3
        elif m.topic == "/touch/contact":
            if msg.target_id not in targets or any(r.target_id == msg.target_id for r in rows[-5:]):
                continue  # unknown or duplicate, as the localizer ignores them
            tt, tgt = targets[msg.target_id]
            row = TouchRow(
                goal_id="",
                touch=0,
                target_id=int(msg.target_id),
                mode="sweep" if tgt.mode == 1 else "touch",
                t_target=tt,
                t_contact=t,
                duration_s=t - tt,
                start=_xyz(tgt.start),
                approach=_xyz(tgt.approach),
                status=CONTACT_STATUS.get(int(msg.status), str(msg.status)),
                contact=_xyz(msg.point),
                force=float(msg.force),
            )
            rows.append(row)
            waiting_state.append(row)
        else:  # search state: belongs to the oldest answered touch still without one
            if waiting_state:
                row = waiting_state.pop(0)
                row.goal_id = msg.goal_id
                row.touch = int(msg.touches)
                row.region = msg.last_region
                row.candidate_area_mm2 = float(msg.candidate_area) * 1e6
                row.estimate = _xyz(msg.estimate)
    # a row whose next target came from another goal has no latency
    for a, b in zip(rows, rows[1:], strict=False):
        if a.goal_id != b.goal_id or b.touch == 1:
            a.latency_ms = float("nan")
    return rows


def _ground_truth(rec):
    gts = rec.on("/ground_truth/hole")
    return [(m.log_time, rec.decode(m)) for m in gts]


def lateral_error_mm(hole, truth, approach) -> float:
    """Distance in the map plane (perpendicular to the approach direction), mm."""
    d = np.asarray(hole, dtype=float) - np.asarray(truth, dtype=float)
    n = np.asarray(approach, dtype=float)
    n = n / (np.linalg.norm(n) or 1.0)
    return float(np.linalg.norm(d - (d @ n) * n) * 1e3)


def goal_summaries(
    rec, rows: list[TouchRow], goal_regions: set[str] | None = None, result: dict | None = None
) -> list[GoalSummary]:
    """One summary per goal; error against the last ground truth received before its end."""
    gts = _ground_truth(rec)
    t0 = rec.messages[0].log_time if rec.messages else 0
    states = {}
    for m in rec.on("/touch/search_state"):
        st = rec.decode(m)
        states[st.goal_id] = st
    out = []
    goals: list[str] = []
    for r in rows:
        if r.goal_id and r.goal_id not in goals:
            goals.append(r.goal_id)
    for gid in goals:
        gr = [r for r in rows if r.goal_id == gid]
        last = gr[-1]
        st = states.get(gid)
        found = bool(goal_regions and last.region in goal_regions)
        if result is not None and gid == goals[-1]:
            found = bool(result.get("success", found))
        s = GoalSummary(
            goal_id=gid,
            method=st.method if st else "",
            touches=len(gr),
            duration_s=last.t_contact - gr[0].t_target,
            final_region=last.region,
            estimate=last.estimate,
            found=found,
        )
        end_ns = t0 + int(last.t_contact * 1e9)
        truth = [g for t, g in gts if t <= end_ns] or [g for t, g in gts]
        if truth:
            if result is not None and gid == goals[-1]:
                hole, s.hole_used = result["hole_position"], "result"
            elif found:
                hole, s.hole_used = last.contact, "last touch"
            else:
                hole, s.hole_used = last.estimate, "estimate"
            s.error_mm = lateral_error_mm(hole, _xyz(truth[-1].point), last.approach)
        out.append(s)
    return out


def summary_dict(rec, rows, goals) -> dict:
    lat = np.array([r.latency_ms for r in rows if np.isfinite(r.latency_ms)])
    return {
        "file": str(rec.path),
        "complete": rec.complete,
        "cut_reason": rec.cut_reason,
        "counts": rec.counts(),
        "touches": [asdict(r) for r in rows],
        "goals": [asdict(g) for g in goals],
        "latency_ms_median": float(np.median(lat)) if lat.size else None,
        "latency_ms_p95": float(np.percentile(lat, 95)) if lat.size else None,
    }
