"""Touches of whole localization runs through the touch executor, method by method: each run's
own targets (map-aware starts, move clearances, free travel) on the sim's hidden object, executed
by the executor's state machine on the low-level mode's robot in one process, lock-stepped
(touch_sim_fr3.stand_in_sync: no ROS, no load). Prints one JSON line per run: touches, status,
the robot time per touch in each phase, the decision time (propose + update, wall clock, this
machine's load) separately. docs/time-to-hole.md, "alg1 and infogain through the executor".

    python scripts/executor_methods.py --methods alg1,infogain --seeds 0,1,2,3,4 [--json F]
        [--free-travel-acceleration 2]   # the executor crossing free travel (no preset does)
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from touch_localizer.core.approach import Approach
from touch_localizer.core.frames import MapFrame
from touch_localizer.core.region_map import load_map
from touch_localizer.executor.guarded_touch import GuardedTouch
from touch_localizer.executor.motion import ApproachStiffness
from touch_localizer.executor.preset import RobotPreset
from touch_localizer.executor.sweep import execute
from touch_localizer.executor.target import TouchTarget
from touch_localizer.methods import make_method
from touch_localizer.methods.session import LocalizationRun
from touch_sim_fr3.config import controller_gains, default_config_path, from_flat, load_params_file
from touch_sim_fr3.sim import Simulation
from touch_sim_fr3.stand_in_sync import LockStep

GUESS, BASE_HEIGHT = [0.5, 0.0, 0.07], 0.05  # scripts/demo.sh's
SPEED, THRESHOLD = 0.01, 4.0  # the localizer's touch (test/sim/test_touch_pinned.py)


def _touching(args, seed):
    cfg = from_flat(load_params_file(default_config_path()))
    cfg.map_name, cfg.seed, cfg.robot_profile = args.map, seed, "fr3"
    cfg.guess, cfg.base_height = GUESS, BASE_HEIGHT
    preset = RobotPreset.from_file(args.robot)
    cfg.gains = controller_gains(preset.as_dict(), cfg.gains)
    sim = Simulation(cfg)
    sim.robot.ctrl.velocity_friction = False
    robot = LockStep(sim.robot, preset, preset.feedback_rate, cfg.setup)
    k = preset.approach_stiffness
    box = (np.asarray(preset.workspace_min), np.asarray(preset.workspace_max))
    gt = GuardedTouch(
        robot,
        preset.motion_config(),
        ApproachStiffness(k, k),
        preset.tip_radius,
        box,
        orientation=lambda a: preset.tool_rotation,
    )
    gt.motion.free_travel_acceleration = args.free_travel_acceleration
    return gt


def run(args, method: str, seed: int) -> dict:
    gt, region_map = _touching(args, seed), load_map(args.map)
    heights = np.asarray(region_map.region_heights, dtype=float)
    ap = Approach()
    frame = MapFrame(np.eye(3), np.array(GUESS), base_height=BASE_HEIGHT)
    lr = LocalizationRun(
        make_method(method, region_map, seed=seed),
        max_touches=args.max_touches,
        frame=frame,
        start_height=heights.max() + ap.clearance,
        max_travel=heights.max() - heights.min() + ap.clearance + ap.travel_margin,
        approach=ap,
        map_aware=True,
    )
    rows, decide, fault = [], [], None
    t = time.perf_counter()
    req = lr.propose()
    decide.append(time.perf_counter() - t)
    while req is not None:
        starts, travel, clearance, free = lr.targets(req)
        target = TouchTarget(
            starts[0], -frame.normal, travel, SPEED, THRESHOLD, clearance, tuple(free)
        )
        res = execute(gt, target)
        if res.status == 2:
            fault = res.reason
            break
        rows.append(res.phases)
        t = time.perf_counter()
        lr.update(req, lr.outcome_of(req, res.point if res.status == 0 else None))
        req = lr.propose()
        decide.append(time.perf_counter() - t)
    phases = {k: float(np.mean([r[k] for r in rows])) for k in ("approach", "descend", "retract")}
    return {
        "method": method,
        "seed": seed,
        "touches": len(rows),
        "status": str(lr.status),
        "fault": fault,
        "robot_s_per_touch": sum(phases.values()),
        "phases_s": phases,
        "decide_ms_mean": 1e3 * float(np.mean(decide)),
        "robot_s": [round(sum(r.values()), 4) for r in rows],  # each touch's
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="executor_methods", description=__doc__.split("\n\n")[0])
    p.add_argument("--methods", default="alg1,infogain")
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--map", default="audio_socket")
    p.add_argument("--robot", default="franka_ros2")
    p.add_argument("--max-touches", type=int, default=60)
    p.add_argument("--free-travel-acceleration", type=float, default=0.0)
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args(argv)
    out = []
    for seed in (int(s) for s in args.seeds.split(",")):
        for method in args.methods.split(","):
            out.append(run(args, method, seed))
            print(json.dumps(out[-1]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
