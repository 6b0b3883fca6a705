"""Benchmark: touches through the touch_executor against the sim's low-level mode, side by side
with the sim's built-in touch on the same points (not a test: it prints figures, writes JSON).

    python -m touch_sim_fr3.ros.executor_bench --robot franka_ros2 --touches 20 --json out.json
    python -m touch_sim_fr3.ros.executor_bench --feedback-rate 100 --speed 0.04

Starts sim_node (``interface:=<robot>``, real time) and touch_executor (the preset, with the
built-in touch's motion settings) as processes, sends touches at the points touch-sim-bench
uses (faces in turn, seeded) and compares each contact with the face's true height (height
error), the commanded start (lateral error, across the approach) and the sim time it took;
then runs the same touches with the sim's built-in touch in this process. Both on the
sim's robot profile ``--profile`` (default fr3: the executor then works against the FR3's
estimated wrench, bias included, and its reflex).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

from touch_localizer.core.region_map import load_map
from touch_localizer.executor.preset import RobotPreset
from touch_localizer.executor.target import TouchTarget
from touch_localizer.processes.domain_ids import NoFreeDomainId, claim_domain_id, mark_held
from touch_localizer.ros.probe_reply import seconds_of
from touch_msgs.msg import Contact, ProbeTarget
from touch_sim_fr3.bench_cli import APPROACH_SPEED, face_points
from touch_sim_fr3.config import SimConfig, default_config_path, from_flat, load_params_file
from touch_sim_fr3.robot_profile import PROFILES
from touch_sim_fr3.sim import Simulation

BIN = os.path.dirname(sys.executable)
# the built-in touch's motion (touch_localizer.executor.MotionConfig defaults)
BUILT_IN_MOTION = [
    "move_speed:=0.25",
    "retract_speed:=0.15",
    "settle_time:=0.1",
    "descent_lead:=0.0",
]
#: ... and config/sim.yaml's faster ones (``--sim-motions``, preset fields that default to
#: off): the short retract, the acceleration- and jerk-bounded short moves, the early settle
SIM_MOTION_KEYS = (
    "retract_lift",
    "move_acceleration",
    "move_jerk",
    "settle_tolerance",
    "settle_hold",
)


def _parser():
    p = argparse.ArgumentParser(prog="executor_bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default="franka_ros2", help="robot preset (config/robots/)")
    p.add_argument("--map", default="audio_socket")
    p.add_argument("--touches", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--speed", type=float, default=APPROACH_SPEED, help="m/s approach speed")
    p.add_argument("--profile", choices=PROFILES, default="fr3", help="the sim's robot profile")
    p.add_argument("--threshold", type=float, default=4.0, help="N")
    p.add_argument("--feedback-rate", type=float, default=1000.0, help="Hz of sim time")
    p.add_argument("--command-rate", type=float, default=0.0, help="Hz; 0 = the preset's")
    p.add_argument("--rtf", type=float, default=1.0, help="sim real-time factor")
    p.add_argument("--clearance", type=float, default=0.003, help="m above the highest face")
    p.add_argument(
        "--sim-motions",
        action="store_true",
        help="the executor also with config/sim.yaml's " + ", ".join(SIM_MOTION_KEYS) + " "
        "(the built-in touch's; a real robot's preset keeps them off)",
    )
    p.add_argument(
        "--in-process",
        action="store_true",
        help="the executor's state machine on the low-level robot in this process, in "
        "lock-step (touch_sim_fr3.stand_in_sync): no ROS, no load, no latency",
    )
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--logs", metavar="DIR", help="write sim_node.log and touch_executor.log here")
    p.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID of the sim, the executor and this process (another robot on the "
        "same domain would answer or command them too; default: a free one from the registry, "
        "touch_localizer/processes/domain_ids.py)",
    )
    return p


def _file_config() -> SimConfig:
    """config/sim.yaml's settings (the defaults in code without it)."""
    path = default_config_path()
    return from_flat(load_params_file(path)) if path else SimConfig()


def _sim_config(args) -> SimConfig:
    cfg = _file_config()
    cfg.map_name, cfg.seed, cfg.robot_profile = args.map, args.seed, args.profile
    return cfg


def _target(tid, start, a, max_travel, args) -> ProbeTarget:
    t = ProbeTarget()
    t.header.frame_id = "fr3_link0"
    t.target_id = tid
    t.mode = ProbeTarget.MODE_TOUCH
    t.start.x, t.start.y, t.start.z = (float(v) for v in start)
    t.approach.x, t.approach.y, t.approach.z = (float(v) for v in a)
    t.max_travel = float(max_travel)
    t.approach_speed = float(args.speed)
    t.force_threshold = float(args.threshold)
    return t


def sim_motion() -> list[str]:
    """config/sim.yaml's SIM_MOTION_KEYS as touch_executor parameters (``name:=value``)."""
    motion = _file_config().motion
    # with a mantissa point: YAML (ROS's -p, yaml.safe_load) reads 5e-05 as a string
    return [f"{k}:={float(getattr(motion, k)):.9e}" for k in SIM_MOTION_KEYS]


def _executor_overrides(args) -> list[str]:
    """touch_executor's parameters over the preset's (``name:=value``)."""
    return [
        f"feedback_rate:={args.feedback_rate}",
        "max_step:=0.003",
        *BUILT_IN_MOTION,
        *(sim_motion() if args.sim_motions else []),
        *([f"command_rate:={args.command_rate}"] if args.command_rate > 0 else []),
    ]


def _in_process(args, jobs) -> list[dict]:
    """The executor's rows from the lock-stepped stand-in (``--in-process``)."""
    from touch_sim_fr3.stand_in_sync import run_touches

    values = RobotPreset.from_file(args.robot).as_dict()
    for o in _executor_overrides(args):
        key, value = o.split(":=")
        values[key] = yaml.safe_load(value)
    preset = RobotPreset.from_values(values, f"{args.robot} + executor_bench's settings")
    return run_touches(
        _sim_config(args), preset, args.feedback_rate, jobs, args.speed, args.threshold
    )


def _node_commands(args) -> dict[str, list[str]]:
    """The command lines of sim_node (the preset's low-level mode, paced) and touch_executor
    (the preset, with the built-in touch's motion settings)."""
    sim = [os.path.join(BIN, "sim_node"), "--ros-args"]
    for value in (
        f"map_name:={args.map}",
        f"seed:={args.seed}",
        f"interface:={args.robot}",
        f"real_time_factor:={args.rtf}",
        f"feedback_rate:={args.feedback_rate}",
        f"robot_profile:={args.profile}",
    ):
        sim += ["-p", value]
    ex = [os.path.join(BIN, "touch_executor"), "--ros-args"]
    # the preset found by name, in a checkout as in an install
    for value in (f"preset:={args.robot}", *_executor_overrides(args)):
        ex += ["-p", value]
    return {"sim_node": sim, "touch_executor": ex}


class _TargetSender:
    """This process's side: publishes ProbeTargets, takes the Contacts by target id and the
    sim's /clock."""

    def __init__(self):
        rclpy.init()
        self.node = rclpy.create_node("executor_bench")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.contacts, self.clock = {}, 0.0
        self.node.create_subscription(
            Contact, "/touch/contact", lambda m: self.contacts.__setitem__(m.target_id, m), 10
        )
        self.node.create_subscription(Clock, "/clock", self._on_clock, 10)
        self.pub = self.node.create_publisher(ProbeTarget, "/touch/probe_target", 10)

    def _on_clock(self, m: Clock) -> None:
        self.clock = seconds_of(m.clock)

    def spin_while(self, busy, timeout: float, slice_s: float = 0.1) -> None:
        t_end = time.monotonic() + timeout
        while busy() and time.monotonic() < t_end:
            self.executor.spin_once(timeout_sec=slice_s)

    def wait_ready(self) -> None:
        """Until the executor subscribes and the sim's clock runs (at most 180 s), then 5 s
        more: the sim's feedback must reach the executor."""
        self.spin_while(lambda: self.pub.get_subscription_count() == 0 or self.clock == 0.0, 180)
        self.spin_while(lambda: True, 5.0)

    def touch(self, tid: int, start, a, travel, args) -> dict:
        """Send one target and wait (at most 120 s) for its Contact: status, point, sim_s."""
        t0 = self.clock
        self.pub.publish(_target(tid, start, a, travel, args))
        self.spin_while(lambda: tid not in self.contacts, 120, 0.05)
        c = self.contacts.get(tid)
        return {
            "status": c.status if c else Contact.FAULT,
            "reason": c.reason if c else "no answer",
            "point": [c.point.x, c.point.y, c.point.z] if c else [np.nan] * 3,
            "sim_s": self.clock - t0,
        }

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def _through_executor(args, jobs, env) -> list[dict]:
    """(start, approach, max_travel) jobs -> one dict per touch: status, point, sim_s."""
    procs = []
    for name, c in _node_commands(args).items():
        log = open(os.path.join(args.logs, f"{name}.log"), "w") if args.logs else subprocess.DEVNULL
        procs.append(subprocess.Popen(c, env=env, stdout=log, stderr=subprocess.STDOUT))
    sender = _TargetSender()
    rows = []
    try:
        sender.wait_ready()
        for k, (start, a, travel) in enumerate(jobs):
            rows.append(sender.touch(1000 + k, start, a, travel, args))
            print(
                f"  executor touch {k}: {rows[-1]['status']} {rows[-1]['reason']}",
                file=sys.stderr,
                flush=True,
            )
    finally:
        sender.close()
        for p in procs:
            p.terminate()
            p.wait(timeout=20)
    return rows


def _figures(rows, jobs, heights, n, datum) -> dict:
    ok = [(r, j, h) for r, j, h in zip(rows, jobs, heights, strict=True) if r["status"] == 0]
    P = np.eye(3) - np.outer(n, n)
    herr = [(float(np.asarray(r["point"]) @ n) - datum - h) * 1e6 for r, _, h in ok]
    lat = [float(np.linalg.norm(P @ (np.asarray(r["point"]) - j[0]))) * 1e6 for r, j, _ in ok]
    return {
        "contacts": len(ok),
        "faults": [r["reason"] for r in rows if r["status"] == 2],
        "reflexes": sum(r["status"] == 2 and r["reason"].startswith("reflex") for r in rows),
        "height_error_um_mean": float(np.mean(herr)) if ok else None,
        "height_error_um_max_abs": float(np.max(np.abs(herr))) if ok else None,
        "lateral_error_um_mean": float(np.mean(lat)) if ok else None,
        "lateral_error_um_max": float(np.max(lat)) if ok else None,
        "sim_s_per_touch": float(np.mean([r["sim_s"] for r in rows])),
        **_phase_means(rows),
    }


def _phase_means(rows) -> dict:
    """s per touch in each phase (approach, descend, retract), where the rows have them (the
    built-in touch's results, the executor's with --in-process; else in its log: --logs)."""
    phases: dict[str, list[float]] = {}
    for r in rows:
        for k, v in r.get("phases", {}).items():
            phases.setdefault(k, []).append(v)
    return {"phases_s": {k: float(np.mean(v)) for k, v in phases.items()}} if phases else {}


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.domain_id is None and not args.in_process:  # (no ROS in process)
        try:  # held until this process exits; the sim and the executor run on it as children
            args.domain_id, _release = claim_domain_id()
        except NoFreeDomainId as exc:
            parser.error(str(exc))
        mark_held(os.environ, args.domain_id)
    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        parser.error(f"--domain-id must be in 0..232, got {args.domain_id}")
    if args.logs:
        os.makedirs(args.logs, exist_ok=True)  # (it was opened unchecked: a traceback)
    cfg = _sim_config(args)
    region_map = load_map(args.map)
    sim = Simulation(cfg, region_map=region_map)
    rng = np.random.default_rng([args.seed, 1])
    pts, labs = face_points(region_map, args.touches, rng, sim.probe.tip_radius, 0.0005)
    n = sim.placement.normal
    top = float(np.max(sim.grid.heights))
    datum = float(sim.placement.translation @ n)
    heights = [float(region_map.region_heights[lab]) for lab in labs]
    jobs = [
        (
            sim.placement.to_robot(np.array([x, y, top + args.clearance])),
            -n,
            float(top + args.clearance - h + 0.005),
        )
        for (x, y), h in zip(pts, heights, strict=True)
    ]
    if args.in_process:
        through = _in_process(args, jobs)
    else:
        os.environ.update(
            ROS_DOMAIN_ID=str(args.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"
        )
        through = _through_executor(args, jobs, dict(os.environ, PYTHONUNBUFFERED="1"))
    built_in = []
    for start, a, travel in jobs:
        res = sim.execute(TouchTarget(start, a, travel, args.speed, args.threshold))
        built_in.append(
            {
                "status": res.status,
                "reason": res.reason,
                "point": res.point.tolist(),
                "sim_s": res.sim_time,
                "phases": dict(res.phases or {}),
            }
        )
    out = {
        "robot": args.robot,
        "map": args.map,
        "touches": args.touches,
        "seed": args.seed,
        "approach_speed": args.speed,
        "robot_profile": args.profile,
        "feedback_rate_hz": args.feedback_rate,
        "real_time_factor": args.rtf,
        "in_process": args.in_process,
        "executor": _figures(through, jobs, heights, n, datum),
        "built_in": _figures(built_in, jobs, heights, n, datum),
    }
    e, b = out["executor"], out["built_in"]
    out["time_ratio"] = e["sim_s_per_touch"] / b["sim_s_per_touch"]
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
