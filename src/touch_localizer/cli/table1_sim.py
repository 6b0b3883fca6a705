"""``touch-table1 --sim``: the Table 1 rows end to end through sim_node and localizer_node.

Each row runs ``python -m touch_sim_fr3.ros.sim_bench`` (the existing end-to-end tool: one
sim per trial, trial k of seed S is the oracle's trial k) in a subprocess and reads its JSON.
``time_to_hole_s`` (``mean``, ``p95`` over the localized runs) is each run's robot time from
the first target to the hole as sim_bench reports it (touch_sim_fr3.target_log: the touches
and moves on the sim's clock, ``robot_s``, plus the arm's waits for the decisions,
``idle_s``); ``time_s`` is its mean. Each successful localization is followed by an
insertion at the reported hole (``sim_bench --insert``); a row's ``success`` is the fraction
inserted, as the paper counts (Table 1: the pin went in), ``localized`` the fraction whose
reported hole lay in the goal region at the sim's true placement (``core.goal.judge_hole``).
A row's method parameters go to the localizer (``sim_bench --param``, in each goal's
method_params) and its displacement error to the sim (``sim_bench --displacement-scale``, the
sim's errors.displacement_scale), so every
row runs; a row whose sim_bench fails, or whose every run the robot refused as an invalid
target (the connector's spiral without registration asks one sweep of 1.6 m; the executor
takes at most executor.target.MAX_PATH = 0.3 m), is reported as not run, with the reason.
Each row runs on the sim's robot profiles asked for (``sim_bench --profile``; default
``fr3``), one entry per profile, its where column "sim fr3" or "sim ideal".
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from touch_localizer.bench.parallel import check_execution
from touch_localizer.bench.table1 import Row, experiment_of
from touch_localizer.core.goal import hole_radius
from touch_localizer.core.region_map import load_map

#: What a run's message holds when the robot refused a target as invalid (the executor's
#: TouchFault "invalid target: ..." / "invalid sweep: ...", through ros.convert's RobotFault).
REFUSED = "robot fault: invalid"

#: The sim's robot profiles (touch_sim_fr3.robot_profile.PROFILES; this ROS-free CLI does not
#: import the sim, and sim_bench checks the name again).
SIM_PROFILES = ("ideal", "fr3")


def sim_row(row: Row, bench: dict, radius: float) -> dict:
    """The ``ours`` entry of a sim row from sim_bench's JSON."""
    figures = bench["methods"][row.method]
    runs = figures["runs"]
    if runs and all(r.get("touches", 0) == 0 for r in runs):
        # nothing was touched: the sim or the goal failed, not the search
        raise RuntimeError(f"row {row.id}: no run touched: {runs[0].get('message', '')}")
    if runs and all(REFUSED in r.get("message", "") for r in runs):
        # the robot refused the method's request itself (executor's checks, e.g. a sweep
        # longer than executor.target.MAX_PATH): the row cannot run, it did not search
        raise RuntimeError(f"row {row.id}: the robot refused every run: {runs[0]['message']}")
    # success is the insertion after a localization whose hole was right (sim_bench's
    # success: core.goal.judge_hole); reported_success is the localizer's own verdict
    localized = [bool(r.get("success")) for r in runs]
    ok = [bool(r.get("inserted")) and hit for r, hit in zip(runs, localized, strict=True)]
    reported = [bool(r.get("reported_success", r.get("success"))) for r in runs]
    touches = np.array([r["touches"] for r in runs], dtype=float)
    to_hole = figures.get("time_to_hole_s")
    return {
        "trials": len(runs),
        "success": float(np.mean(ok)),
        "localized": float(np.mean(localized)),
        "mean": round(float(touches.mean()), 3),
        "std": round(float(touches.std()), 3),
        "max": int(touches.max()),
        "time_s": round(to_hole["mean"], 2) if to_hole else None,
        "time_to_hole_s": to_hole,
        "robot_s": figures.get("robot_s"),
        "idle_s": figures.get("idle_s"),
        "phases_s": figures.get("phases_s"),
        "map": row.map_name,
        "method": row.method,
        "goal_radius_mm": round(radius * 1e3, 3),
        "reported_success": float(np.mean(reported)),
        "wall_s": round(float(np.mean([r.get("wall_s", np.nan) for r in runs])), 2),
        # as sim_bench ran it (its JSON): what the localizer and the sim were given
        "params": bench.get("params", {}).get(row.method, {}),
        "displacement_scale": bench.get("displacement_scale", 1.0),
        # why each unsuccessful run was one (sim_bench's logs go with its folder)
        "failed_runs": [failure_of(r) for r, good in zip(runs, ok, strict=True) if not good],
    }


def failure_of(run: dict) -> dict:
    """A run that was not a success: its k, the localizer's message and, for a run that was
    localized, why the tool did not go in."""
    out = {"k": run.get("k"), "message": run.get("message", "")}
    if run.get("success"):
        out["insert_reason"] = run.get("insert_reason", "")
    return out


def param_args(row: Row) -> list[str]:
    """``--param METHOD.KEY=VALUE`` for each of the row's method parameters (VALUE as YAML,
    which sim_bench reads back: JSON would give 1e-09, a string to YAML 1.1)."""
    out = []
    for key, value in row.params.items():
        text = yaml.safe_dump(value, default_flow_style=True).removesuffix("...\n").strip()
        out += ["--param", f"{row.method}.{key}={text}"]
    return out


@dataclass(frozen=True)
class SimExecution:
    """Where a sim row's runs go: sim_bench's ``--workers``, ``--backend`` and ``--address``."""

    workers: int = 1
    backend: str = "process"
    address: str | None = None

    def __post_init__(self):
        check_execution(self.workers, self.backend, self.address)

    def argv(self) -> list:
        out = ["--workers", str(self.workers), "--backend", self.backend]
        return out + (["--address", self.address] if self.address else [])


def sim_bench_argv(
    row: Row,
    trials,
    seed,
    max_touches,
    execution: SimExecution,
    logs: Path,
    out: Path,
    profile: str = "fr3",
) -> list:
    """The sim_bench command line of ``row``: its map, method, parameters and displacement,
    on the sim's robot ``profile``."""
    return [
        sys.executable,
        "-m",
        "touch_sim_fr3.ros.sim_bench",
        "--map",
        row.map_name,
        "--method",
        row.method,
        "--trials",
        str(trials),
        "--seed",
        str(seed),
        "--max-touches",
        str(max_touches),
        "--logs",
        str(logs),
        "--json",
        str(out),
        *execution.argv(),
        "--displacement-scale",
        repr(float(row.displacement_scale)),
        "--profile",
        profile,
        *param_args(row),
        "--insert",
    ]


def run_sim_row(row: Row, trials, seed, max_touches, execution, workdir: Path, profile="fr3"):
    """Run sim_bench for ``row`` on the sim's robot ``profile``; returns the ``ours`` entry
    (raises RuntimeError on failure)."""
    logs = workdir / f"{row.id}_{profile}"
    out = workdir / f"{row.id}_{profile}.json"
    cmd = sim_bench_argv(row, trials, seed, max_touches, execution, logs, out, profile)
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0 or not out.is_file():
        tail = proc.stderr.strip().splitlines()[-3:]
        raise RuntimeError(f"sim_bench failed for row {row.id}: {' / '.join(tail)}")
    bench = json.loads(out.read_text())
    return sim_row(row, bench, hole_radius(load_map(row.map_name)))


def sim_rows(
    rows,
    trials: int,
    seed: int,
    paper: dict,
    max_touches: int,
    execution: SimExecution = SimExecution(),
    progress=None,
    profiles=("fr3",),
):
    """The ``where: "sim <profile>"`` rows of the ``--json`` document, each row once per robot
    profile (a row that failed says why)."""
    out = []
    with tempfile.TemporaryDirectory(prefix="touch_table1_sim_") as tmp:
        for row, profile in ((r, p) for r in rows for p in profiles):
            ref = paper["rows"].get(row.paper_id, {})
            entry = {
                "id": row.id,
                "experiment": experiment_of(row, ref),
                "where": f"sim {profile}",
                "robot_profile": profile,
                "paper": ref.get("paper"),
            }
            try:
                entry["ours"] = run_sim_row(
                    row, trials, seed, max_touches, execution, Path(tmp), profile
                )
            except RuntimeError as e:
                entry["ours"] = None
                entry["skipped"] = str(e)
            out.append(entry)
            if progress is not None:
                progress.update(1)
    return out
