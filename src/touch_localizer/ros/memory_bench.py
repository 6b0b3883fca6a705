"""The localizer's memory over consecutive goals: ``python -m touch_localizer.ros.memory_bench``.

Starts ``localizer_node`` and the fake robot (the console scripts, as a user runs them) in a
ROS domain of its own, sends ``--goals`` Localize goals one after the other and reads the
localizer's resident set (``VmRSS`` of /proc/<pid>/status, Linux) after each result. Prints
the figures and writes them as JSON (``--json``). The target (docs/benchmarks.md,
"Localizer memory"): RSS after the last goal at most ``--max-growth-mb`` (40) above RSS after
goal 1. Exit 0 within it, 1 over it (or a goal that failed), 2 bad arguments, 3 when the
nodes do not come up.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from tqdm import tqdm

from touch_localizer.core.share_dirs import config_dir
from touch_localizer.processes.domain_ids import child_env, claim_domain_id
from touch_localizer.processes.stop import stop_process
from touch_localizer.ros.client import LocalizeClient, make_goal

GUESS, BASE = (0.45, 0.0, 0.15), 0.1  # the fake robot's object (test/e2e/test_e2e_processes.py)
START_S = 60.0  # s for the nodes to come up on a loaded machine
EXIT_OK, EXIT_OVER, EXIT_USAGE, EXIT_UNAVAILABLE = 0, 1, 2, 3


def rss_mb(pid: int) -> float:
    """Resident set of a process, MB (VmRSS)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


def parse_args(argv=None):
    p = argparse.ArgumentParser(
        prog="python -m touch_localizer.ros.memory_bench", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--goals", type=int, default=60, help="consecutive goals (default 60)")
    p.add_argument("--map", default="audio_socket")
    p.add_argument("--method", default="alg1")
    p.add_argument("--max-growth-mb", type=float, default=40.0, help="MB over goal 1's RSS (40)")
    p.add_argument("--json", default=None, metavar="FILE")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if not 2 <= args.goals <= 1000:
        p.error("--goals must be in 2 .. 1000")
    if not args.max_growth_mb > 0:
        p.error("--max-growth-mb must be > 0")
    return args


def _start(env: dict, *argv: str) -> subprocess.Popen:
    exe = Path(sys.executable).parent / argv[0]
    return subprocess.Popen(
        [str(exe), *argv[1:]], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT
    )


def run_goals(client: LocalizeClient, args, pid: int) -> list[dict]:
    """One row per goal: touches, success, the localizer's RSS after its result."""
    rows = []
    for _k in tqdm(range(args.goals), desc="goals", disable=args.quiet, file=sys.stderr):
        goal = make_goal(
            args.map, args.method, GUESS, base_height=BASE, max_touches=60, touch_timeout=30.0
        )
        t0 = time.monotonic()
        if not client.send_goal(goal):
            raise RuntimeError("goal rejected")
        result = client.wait(timeout=300.0)
        if result is None:
            raise RuntimeError("no result within 300 s")
        rows.append(
            {
                "touches": int(result.touches),
                "success": bool(result.success),
                "wall_s": round(time.monotonic() - t0, 3),
                "rss_mb": round(rss_mb(pid), 1),
            }
        )
    return rows


def summary(args, start_mb: float, rows: list[dict]) -> dict:
    first, last = rows[0]["rss_mb"], rows[-1]["rss_mb"]
    growth = last - first
    return {
        "map": args.map, "method": args.method, "goals": len(rows),
        "rss_start_mb": round(start_mb, 1), "rss_goal1_mb": first, "rss_last_mb": last,
        "rss_max_mb": max(r["rss_mb"] for r in rows), "growth_mb": round(growth, 1),
        "max_growth_mb": args.max_growth_mb, "all_found": all(r["success"] for r in rows),
        "ok": growth <= args.max_growth_mb and all(r["success"] for r in rows),
        "rows": rows,
    }  # fmt: skip


def main(argv=None) -> int:
    args = parse_args(argv)
    domain, release = claim_domain_id()
    env = dict(child_env(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # this process's client too
    config = Path(config_dir()) / "localizer.yaml"
    loc = _start(env, "localizer_node", "--ros-args", "--params-file", str(config))
    robot = _start(
        env, "fake_robot", "--guess", *map(str, GUESS), "--base-height", str(BASE), "--seed", "3"
    )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        with LocalizeClient(context=context) as client:
            if not client.wait_for_server(timeout=START_S):
                print("memory_bench: localizer_node did not come up", file=sys.stderr)
                return EXIT_UNAVAILABLE
            start_mb = rss_mb(loc.pid)
            out = summary(args, start_mb, run_goals(client, args, loc.pid))
    except RuntimeError as exc:
        print(f"memory_bench: {exc}", file=sys.stderr)
        return EXIT_OVER
    finally:
        rclpy.try_shutdown(context=context)
        for p in (robot, loc):
            stop_process(p)
        release()
    report(out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return EXIT_OK if out["ok"] else EXIT_OVER


def report(out: dict) -> None:
    rows = out["rows"]
    marks = sorted({0, 1, 4, 9, 19, 29, 39, 47, 59, len(rows) - 1} & set(range(len(rows))))
    what = f"{out['map']} {out['method']}, {out['goals']} goals"
    print(f"localizer_node RSS, {what} (MB): start {out['rss_start_mb']}")
    print("  " + ", ".join(f"goal {k + 1}: {rows[k]['rss_mb']}" for k in marks))
    print(
        f"  growth after goal 1: {out['growth_mb']} MB (target <= {out['max_growth_mb']:g}); "
        f"max {out['rss_max_mb']} MB; every goal found: {out['all_found']}"
    )


if __name__ == "__main__":
    raise SystemExit(main())
