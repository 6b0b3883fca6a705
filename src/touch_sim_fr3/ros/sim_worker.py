"""One worker of `sim_bench`: a localizer node and its client in this process, a sim_node per
run, on the ROS domain the driver gave it (touch_localizer/processes/worker_pool.py; the
protocol is JSON lines on stdin/stdout: ``python -m touch_sim_fr3.ros.sim_worker``).

For run k of seed S the first touch lands on the map point
``trials.draw_first_touch(map, default_rng([S, k]))`` -- exactly `touch-bench`'s trial k --
and the sim is started with that point (``-p p0:=[x, y]``), so the touch counts compare trial
by trial with the oracle benchmark; the method's own randomness is seeded by ``[S, k, 2]``
(unless the task's params set ``seed``), the task's params go into the goal's method_params
and its displacement_scale to the sim (``-p errors.displacement_scale:=K``), its robot
profile too (``-p robot_profile:=fr3``; the fr3 model's draws seeded by ``[S, k, 3]``, so
each run has its own calibration offset, and the hole is judged where the robot must be
commanded: the true hole plus that offset, ``run_calibration``).
Nothing depends on which worker runs a task, so any number of workers gives the same runs.
The sim is restarted for each run (its object placement is fixed at start).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter

from touch_localizer.core.goal import judge_hole
from touch_localizer.core.insertion import insertion_for
from touch_localizer.core.parent_watch import exit_with_parent
from touch_localizer.core.region_map import load_map
from touch_localizer.core.share_dirs import config_dir
from touch_localizer.core.trials import draw_first_touch
from touch_localizer.processes.stop import stop_process
from touch_localizer.ros.client import LocalizeClient, make_goal
from touch_localizer.ros.insert_client import InsertClient, insert_summary
from touch_localizer.ros.localizer_node import create_localizer_node
from touch_sim_fr3.config import from_flat, load_params_file
from touch_sim_fr3.robot_profile import calibration_offset
from touch_sim_fr3.target_log import run_times

BASE = 0.05
GUESS = (0.5, 0.0, 0.07)
#: s allowed for a sim to print "sim ready" (MuJoCo model build; slow on a loaded machine).
SIM_START_TIMEOUT_S = 180.0
#: s between checks that the sim still runs while a goal is in flight.
SIM_POLL_S = 0.5
#: The nodes of one run on a worker's domain: this worker's localizer and client, its sim.
#: (touch_insert_client only once a run has asked for insertion.)
OWN_NODES = Counter(localizer_node=1, touch_localize_client=1, sim_node=1, touch_insert_client=1)


def true_hole(region_map, p0, displacement_scale: float = 1.0, calibration=None) -> np.ndarray:
    """Robot-frame lateral position the robot must be commanded to for the sim's hole: the
    object is placed so that the guess lands on map point p0 (docs/ARCHITECTURE.md "Trials"),
    and a robot that executes k x the commanded displacement from its first touch (the sim's
    errors.displacement_scale) reaches the hole when commanded 1/k of the way there, as
    touch-bench judges (bench.runner.run_trial's true_hole); a robot that believes its tip
    ``calibration`` (3,) off where it is (the fr3 profile) is commanded that much further."""
    off = np.zeros(2) if calibration is None else np.asarray(calibration, float)[:2]
    d = (region_map.goal_centroid() - np.asarray(p0, float)) / float(displacement_scale)
    return np.array(GUESS[:2]) + d + off


def fr3_seed(task: dict) -> int:
    """The seed of a run's fr3 model (calibration, repeatability, noise): [S, k, 3]."""
    return int(np.random.default_rng([int(task["seed"]), int(task["k"]), 3]).integers(2**31))


def run_calibration(task: dict) -> np.ndarray:
    """m (3,): the calibration offset of a run's sim (believed - true tip), as the sim draws
    it from config/sim.yaml's fr3 settings and the run's seed (zero for the ideal profile)."""
    if task.get("profile", "fr3") != "fr3":
        return np.zeros(3)
    cfg = from_flat(load_params_file(config_dir() / "sim.yaml"))
    return calibration_offset(dataclasses.replace(cfg.fr3, seed=fr3_seed(task)))


def judge_run(result, region_map, p0, k: int, wall: float, displacement_scale=1.0, calib=None):
    """One run's figures; success means the hole (core.goal.judge_hole)."""
    hole = np.array([result.hole_position.point.x, result.hole_position.point.y])
    truth = true_hole(region_map, p0, displacement_scale, calib)
    verdict = judge_hole(
        result.success,
        hole,
        truth,
        region_map,
        result.message,
        displacement_scale=displacement_scale,
    )
    return {
        "k": k,
        "p0": np.asarray(p0, float).tolist(),
        "success": verdict["success"],
        "reported_success": verdict["reported_success"],
        "in_goal": verdict["in_goal"],
        "touches": int(result.touches),
        "error_mm": verdict["error_mm"],
        "wall_s": wall,
        "message": verdict["message"],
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


def failed_run(task: dict, reason: str) -> dict:
    """A run that produced no localization result (the sim or a worker failed)."""
    return {"k": int(task["k"]), "success": False, "touches": 0, "message": reason}


def method_params(task: dict) -> dict:
    """The goal's method_params of a run: the task's params, and the method's own randomness
    seeded as touch-bench's trial k unless they set it (bench.runner.run_trial), so each run
    is the oracle trial k played by the sim."""
    seed, k = int(task["seed"]), int(task["k"])
    out = {"seed": int(np.random.default_rng([seed, k, 2]).integers(2**31))}
    out.update(task.get("params") or {})
    return out


def localizer_settings(task: dict) -> dict:
    """The localizer node's parameters for a run. A robot whose displacements are off (the
    sim's displacement error) starts each touch above the map's highest face: the faces the
    hypotheses put under the tip are not the ones under it, and a start among them collides
    (ros/localizer_params.py, map_aware_approach)."""
    return {"map_aware_approach": float(task.get("displacement_scale", 1.0)) == 1.0}


def foreign_nodes(names) -> list[str]:
    """The node names in a domain's graph beyond :data:`OWN_NODES`, as "name xN" (best
    effort: the discovery of a process that joined moments ago may lag)."""
    extra = Counter(names) - OWN_NODES
    return sorted(f"{name} x{n}" for name, n in extra.items())


def sim_argv(
    map_name: str, p0, displacement_scale: float = 1.0, profile: str = "fr3", seed: int = 0
) -> list[str]:
    """sim_node's command line for a run whose first touch lands on map point p0, on a robot
    that executes ``displacement_scale`` x each commanded displacement (its error knob), of
    robot profile ``profile`` (fr3: its model's draws seeded by ``seed``)."""
    return [
        str(Path(sys.executable).parent / "sim_node"),
        "--ros-args",
        "--params-file",
        str(config_dir() / "sim.yaml"),
        "-p",
        f"map_name:={map_name}",
        "-p",
        f"guess:=[{GUESS[0]}, {GUESS[1]}, {GUESS[2]}]",
        "-p",
        f"base_height:={BASE}",
        "-p",
        f"p0:=[{float(p0[0])!r}, {float(p0[1])!r}]",
        "-p",
        f"errors.displacement_scale:={float(displacement_scale)!r}",
        "-p",
        f"robot_profile:={profile}",
        "-p",
        f"fr3.seed:={int(seed)}",
    ]


def _wait_line(path: Path, text: str, proc, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if path.exists() and text in path.read_text(errors="replace"):
            return True
        time.sleep(0.1)
    return False


class SimRunner:
    """The localizer node, its executor and a client on this process's ROS domain."""

    def __init__(self, domain_id: int):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = create_localizer_node(context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        self.client = LocalizeClient(context=self.context)
        self.inserter: InsertClient | None = None  # made by the first run that inserts
        self._maps: dict = {}

    def run(self, task: dict) -> dict:
        """One run: ``task`` has map, method, seed, k, max_touches, touch_timeout, logs, and
        optionally params (the method's), displacement_scale (the sim's) and insert.

        The result carries ``latencies_ms``: the node's Contact -> next ProbeTarget latencies
        during this run (the driver pools them per method)."""
        name, method, seed, k = task["map"], task["method"], int(task["seed"]), int(task["k"])
        if name not in self._maps:
            self._maps[name] = load_map(name)
        region_map = self._maps[name]
        p0 = draw_first_touch(region_map, np.random.default_rng([seed, k]))
        log = Path(task["logs"]) / f"sim_{method}_{k}.log"
        self.node.link.latencies.clear()
        settings = localizer_settings(task)
        answers = self.node.set_parameters([Parameter(n, value=v) for n, v in settings.items()])
        refused = [a.reason for a in answers if not a.successful]
        if refused:
            return failed_run(task, f"localizer refused {settings}: {'; '.join(refused)}")
        with open(log, "w") as sim_log:
            argv = sim_argv(
                name,
                p0,
                task.get("displacement_scale", 1.0),
                task.get("profile", "fr3"),
                fr3_seed(task),
            )
            sim = subprocess.Popen(argv, stdout=sim_log, stderr=subprocess.STDOUT)
        try:
            if not _wait_line(log, "sim ready", sim, SIM_START_TIMEOUT_S):
                out = failed_run(task, f"sim did not start (exit code {sim.poll()}; see {log})")
            else:
                out = self._localize(task, region_map, p0, sim)
            foreign = foreign_nodes(n for n, _ns in self.node.get_node_names_and_namespaces())
        finally:
            stop_process(sim)
        # the run's robot time, from the targets the sim logged (touch_sim_fr3.target_log)
        out.update(run_times(log.read_text(errors="replace")) or {})
        if foreign:
            # a process that did not reserve this domain (processes/domain_ids.py) answered or
            # asked too: the run's figures cannot be trusted
            out = failed_run(
                task,
                f"ROS domain {self.context.get_domain_id()} is shared with another process "
                f"(nodes {', '.join(foreign)}): {out['message']}",
            )
        return out

    def _localize(self, task, region_map, p0, sim) -> dict:
        if not self.client.wait_for_server(timeout=10.0):
            return failed_run(task, "no localizer action server")
        k = int(task["k"])
        goal = make_goal(
            task["map"],
            task["method"],
            GUESS,
            base_height=BASE,
            max_touches=int(task["max_touches"]),
            touch_timeout=float(task["touch_timeout"]),
            method_params=method_params(task),
        )
        t0 = time.monotonic()
        if not self.client.send_goal(goal):
            return failed_run(task, "goal rejected")
        deadline = t0 + int(task["max_touches"]) * float(task["touch_timeout"])
        result = None
        while result is None and time.monotonic() < deadline:
            result = self.client.wait(timeout=SIM_POLL_S)
            if result is None and sim.poll() is not None:
                self._cancel()
                return failed_run(task, f"sim exited with code {sim.returncode} mid-run")
        if result is None:
            self._cancel()
            return failed_run(task, "no localization result before the deadline")
        wall = time.monotonic() - t0
        scale = task.get("displacement_scale", 1.0)
        out = judge_run(result, region_map, p0, k, wall, scale, run_calibration(task))
        out["latencies_ms"] = [v * 1e3 for v in self.node.link.latencies]
        if task.get("insert"):
            if self.inserter is None:
                self.inserter = InsertClient(context=self.context)
            out.update(insert_after(self.inserter, region_map, result, out))
        return out

    def _cancel(self) -> None:
        # the node serves one goal at a time: let the cancelled one end before the next run
        self.client.cancel()
        self.client.wait(timeout=10.0)

    def close(self) -> None:
        self.client.destroy()
        if self.inserter is not None:
            self.inserter.destroy()
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def main() -> int:
    exit_with_parent()  # a killed driver leaves no worker, sim or held domain behind
    # stdout carries the protocol alone: keep it, and send stray prints to stderr (the log)
    protocol = os.fdopen(os.dup(sys.stdout.fileno()), "w", buffering=1)
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    runner = SimRunner(int(os.environ["ROS_DOMAIN_ID"]))
    try:
        for line in sys.stdin:
            request = json.loads(line)
            try:
                result = runner.run(request["task"])
            except Exception as e:  # noqa: BLE001 - one broken run must not take the others
                result = failed_run(request["task"], f"{type(e).__name__}: {e}")
            protocol.write(json.dumps({"index": request["index"], "result": result}) + "\n")
    finally:
        runner.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
