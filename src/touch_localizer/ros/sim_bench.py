"""End-to-end localizations against the MuJoCo sim: `python -m touch_localizer.ros.sim_bench`.

For trial k of seed S the first touch lands on the map point
`trials.draw_first_touch(map, default_rng([S, k]))` -- exactly `touch-bench`'s trial k -- and
the sim is started with that point (`-p p0:=[x, y]`), so the touch counts compare trial by
trial with the oracle benchmark. The localizer node and the client run in this process (the
node's own Contact -> next ProbeTarget latency is measured); the sim is restarted for each
trial (its object placement is fixed at start). Prints figures and writes JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from tqdm import tqdm

from touch_localizer.core.goal import hole_reached
from touch_localizer.core.insertion import insertion_for
from touch_localizer.core.region_map import config_dir, load_map
from touch_localizer.core.trials import draw_first_touch
from touch_localizer.ros.client import LocalizeClient, make_goal
from touch_localizer.ros.insert_client import InsertClient, insert_summary
from touch_localizer.ros.localizer_node import create_localizer_node

BASE = 0.05
GUESS = (0.5, 0.0, 0.07)


def _wait_line(path: Path, text: str, proc, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if path.exists() and text in path.read_text(errors="replace"):
            return True
        time.sleep(0.1)
    return False


def judge_run(result, region_map, p0, k: int, wall: float) -> dict:
    """One run's figures. Success means the hole: the localizer's success AND its reported
    hole within the goal's radius of the sim's ground truth (the object placed so that the
    guess lands on map point p0, docs/ARCHITECTURE.md "Trials")."""
    felt = region_map.felt()
    hole = np.array([result.hole_position.point.x, result.hole_position.point.y])
    true_hole = np.array(GUESS[:2]) + region_map.goal_centroid() - p0
    d = hole - np.array(GUESS[:2])
    in_goal = bool(felt.labels_at_xy((p0 + d)[None, :])[0] == felt.goal_label)
    reached = hole_reached(hole, true_hole, region_map)
    error_mm = float(np.linalg.norm(hole - true_hole) * 1e3)
    message = result.message
    if result.success and not reached:
        message += f" (but the reported hole is {error_mm:.1f} mm from the true one)"
    return {
        "k": k,
        "p0": p0.tolist(),
        "success": bool(result.success) and reached,
        "reported_success": bool(result.success),
        "in_goal": in_goal,
        "touches": int(result.touches),
        "error_mm": error_mm,
        "wall_s": wall,
        "message": message,
    }


def insert_after(inserter, region_map, result, run: dict) -> dict:
    """Insertion at the reported hole of a successful run (a failed run is not inserted)."""
    if not run["success"]:
        return {"inserted": False, "insert_depth_mm": 0.0, "insert_reason": "not localized"}
    hole = result.hole_position.point
    req = insertion_for(region_map, [hole.x, hole.y, hole.z], np.eye(3), BASE)
    answer = inserter.insert(req)
    if answer is None:
        return {"inserted": False, "insert_depth_mm": 0.0, "insert_reason": "no /insert answer"}
    return insert_summary(answer)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m touch_localizer.ros.sim_bench", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--map", default="audio_socket")
    p.add_argument("--method", action="append", default=None)
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-touches", type=int, default=100)
    p.add_argument("--touch-timeout", type=float, default=60.0)
    p.add_argument("--domain-id", type=int, default=1 + os.getpid() % 101)
    p.add_argument("--logs", default=None, help="folder for the sim logs (default: a temp dir)")
    p.add_argument("--json", default=None)
    p.add_argument(
        "--insert",
        action="store_true",
        help="after each successful run, insert the tool at the reported hole (the sim's "
        "/insert); runs gain inserted, insert_depth_mm, ... and the row inserted_rate",
    )
    args = p.parse_args(argv)
    if args.trials < 1:
        p.error("--trials must be >= 1")
    methods = args.method or ["alg1", "probabilistic"]
    region_map = load_map(args.map)
    logs = Path(args.logs or tempfile.mkdtemp(prefix="touch_sim_bench_"))
    logs.mkdir(parents=True, exist_ok=True)
    env = dict(
        os.environ, ROS_DOMAIN_ID=str(args.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"
    )
    os.environ.update(ROS_DOMAIN_ID=str(args.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    sim_exe = str(Path(sys.executable).parent / "sim_node")

    ctx = Context()
    rclpy.init(context=ctx, domain_id=args.domain_id)
    node = create_localizer_node(context=ctx)
    ex = MultiThreadedExecutor(num_threads=4, context=ctx)
    ex.add_node(node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    client = LocalizeClient(context=ctx)
    inserter = InsertClient(context=ctx) if args.insert else None
    out = {"map": args.map, "trials": args.trials, "seed": args.seed, "methods": {}}
    try:
        for method in methods:
            node.link.latencies.clear()
            runs = []
            for k in tqdm(range(args.trials), desc=method, file=sys.stderr):
                p0 = draw_first_touch(region_map, np.random.default_rng([args.seed, k]))
                log = logs / f"sim_{method}_{k}.log"
                sim = subprocess.Popen(
                    [
                        sim_exe,
                        "--ros-args",
                        "--params-file",
                        str(config_dir() / "sim.yaml"),
                        "-p",
                        f"map_name:={args.map}",
                        "-p",
                        f"guess:=[{GUESS[0]}, {GUESS[1]}, {GUESS[2]}]",
                        "-p",
                        f"base_height:={BASE}",
                        "-p",
                        f"p0:=[{float(p0[0])!r}, {float(p0[1])!r}]",
                    ],
                    env=env,
                    stdout=open(log, "w"),
                    stderr=subprocess.STDOUT,
                )
                try:
                    if not _wait_line(log, "sim ready", sim, 180):
                        runs.append(
                            {"success": False, "touches": 0, "message": "sim did not start"}
                        )
                        continue
                    if not client.wait_for_server(timeout=10.0):
                        raise RuntimeError("no localizer server")
                    # the method's own randomness seeded as touch-bench's trial k, so each run
                    # is the oracle trial k played by the sim
                    mseed = int(np.random.default_rng([args.seed, k, 2]).integers(2**31))
                    goal = make_goal(
                        args.map,
                        method,
                        GUESS,
                        base_height=BASE,
                        max_touches=args.max_touches,
                        touch_timeout=args.touch_timeout,
                        method_params={"seed": mseed},
                    )
                    t0 = time.monotonic()
                    if not client.send_goal(goal):
                        raise RuntimeError("goal rejected")
                    r = client.wait(timeout=args.max_touches * args.touch_timeout)
                    wall = time.monotonic() - t0
                    runs.append(judge_run(r, region_map, p0, k, wall))
                    if args.insert:
                        runs[-1].update(insert_after(inserter, region_map, r, runs[-1]))
                finally:
                    sim.send_signal(signal.SIGINT)
                    try:
                        sim.wait(timeout=20)
                    except subprocess.TimeoutExpired:
                        sim.kill()
                        sim.wait()
            lat = np.array(node.link.latencies) * 1e3
            ok = [r for r in runs if r["success"]]
            out["methods"][method] = {
                "runs": runs,
                "success_rate": len(ok) / len(runs),
                "mean_touches": float(np.mean([r["touches"] for r in runs])),
                "mean_touches_successful": float(np.mean([r["touches"] for r in ok]))
                if ok
                else None,
                "mean_error_mm": float(np.mean([r["error_mm"] for r in ok])) if ok else None,
                "mean_wall_s": float(np.mean([r["wall_s"] for r in runs if "wall_s" in r])),
                "latency_ms_median": float(np.median(lat)) if lat.size else None,
                "latency_ms_p95": float(np.percentile(lat, 95)) if lat.size else None,
                "latency_n": int(lat.size),
                "failures": [r["message"] for r in runs if not r["success"]],
            }
            if args.insert:
                out["methods"][method]["inserted_rate"] = float(
                    np.mean([bool(r.get("inserted")) for r in runs])
                )
            m = out["methods"][method]
            print(
                f"{method}: success {m['success_rate']:.0%}, touches {m['mean_touches']:.2f}, "
                f"latency median {m['latency_ms_median']} ms p95 {m['latency_ms_p95']} ms",
                file=sys.stderr,
            )
    finally:
        client.destroy()
        if inserter is not None:
            inserter.destroy()
        ex.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    text = json.dumps(out, indent=2)
    if args.json:
        Path(args.json).write_text(text)
    print(
        json.dumps(
            {
                k: {kk: vv for kk, vv in v.items() if kk != "runs"}
                for k, v in out["methods"].items()
            },
            indent=2,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
