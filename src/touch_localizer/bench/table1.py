"""The paper's Table 1 on our maps, in the touch oracle (``touch-table1``).

Each row runs one method on one map through :func:`touch_localizer.bench.runner.run_trial`
(trial k of seed S: the same first touches as ``touch-bench``) and sets our figures next to
the paper's (``paper_table1.yaml``, which holds the citation). The audio rows use the
``audio_pin`` map and the Task Board probe row ``taskboard_probe_pin``: the paper inserts
the pin, so its goal is where the pin goes in (maps/README.md, "Tool models").

Success means the hole: a trial counts only when the method reports the hole (found) and the
reported position lies in the true goal region (the bench's success, ``core.goal.judge_hole``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from touch_localizer.bench.runner import OracleKnobs, run_trial, summarise
from touch_localizer.core.goal import hole_radius
from touch_localizer.core.region_map import load_map

PAPER_FILE = Path(__file__).with_name("paper_table1.yaml")

#: s of sim time per touch on audio_socket, measured with
#: ``touch-sim-bench --map audio_socket --touches 20 --seed 0``: 0.90 s (max 1.46 s) with the
#: sim's default fr3 robot profile at 10 mm/s (docs/fr3-profile.md); the ideal profile at
#: 20 mm/s took 0.78 s (touches start just above the face they may meet, core/clearance.py;
#: 1.13 s before that).
SIM_S_PER_TOUCH = 0.90

#: sigma_d of the probabilistic row: the paper sets "N_d and sigma_d to 20" (Sec. 4.1) on a
#: map of 0.1 mm cells, read here as 20 cells = 2 mm.
PAPER_SIGMA_D = 0.002


@dataclass(frozen=True)
class Row:
    """One row: ``method`` on ``map_name`` with ``params`` and the oracle's knobs."""

    id: str
    map_name: str
    method: str
    params: dict = field(default_factory=dict)
    displacement_scale: float = 1.0
    trials: int | None = None  # None: the --trials of the run
    experiment: str = ""  # extra rows (the paper's rows take theirs from PAPER_FILE)
    sweep: bool = False  # continuous sweep: no time from touches
    paper_row: str | None = None  # the paper's row to compare with (default: this id's)

    @property
    def paper_id(self) -> str:
        return self.paper_row or self.id


NOISY = 1.2  # the paper's noise test: executed displacement = 1.2 x the commanded one

ROWS = (
    Row("audio_random", "audio_pin", "random"),
    Row("audio_alg1", "audio_pin", "alg1"),
    Row("audio_alg2", "audio_pin", "alg2"),
    Row("audio_noisy_det", "audio_pin", "alg1", displacement_scale=NOISY),
    Row(
        "audio_noisy_prob",
        "audio_pin",
        "probabilistic",
        {"n_d": 20, "sigma_d": PAPER_SIGMA_D},
        displacement_scale=NOISY,
    ),
    Row("taskboard_probe", "taskboard_probe_pin", "alg1"),
    Row("taskboard_connector", "taskboard_connector", "spiral_registration", trials=20, sweep=True),
    # our extra rows
    Row("audio_tip_alg1", "audio_socket", "alg1", experiment="Audio, probe-tip map, Algorithm 1"),
    Row("audio_infogain", "audio_pin", "infogain", experiment="Audio pin, infogain"),
    Row(
        "audio_noisy_infogain",
        "audio_pin",
        "infogain",
        {"belief": "probabilistic"},
        displacement_scale=NOISY,
        experiment="Audio pin, noisy (1.2 x), infogain with a probabilistic belief",
    ),
    Row(
        "taskboard_probe_infogain",
        "taskboard_probe_pin",
        "infogain",
        experiment="Task Board probe, infogain",
    ),
    Row(
        "taskboard_connector_infogain",
        "taskboard_connector",
        "infogain",
        trials=20,
        experiment="Task Board connector, infogain (discrete touches)",
    ),
    Row(
        "taskboard_connector_spiral",
        "taskboard_connector",
        "spiral",
        {"sweep": True},
        trials=20,
        sweep=True,
        experiment="Task Board connector, continuous spiral without registration",
    ),
)

#: The paper-sized goal: the audio rows again on ``audio_pin_paper``, whose capture region is
#: sized from Table 1's random-search mean (maps/README.md; mapping.tool_maps.audio_pin_paper),
#: each compared with the paper's row of the same experiment. ``audio_pin`` stays the main row.
PAPER_SIZED = tuple(
    replace(
        r,
        id=r.id.replace("audio_", "audio_paper_", 1),
        map_name="audio_pin_paper",
        paper_row=r.id,
        experiment=(r.experiment or "") + (" " if r.experiment else "") + "(paper-sized goal)",
    )
    for r in ROWS
    if r.map_name == "audio_pin"
)
ROWS = ROWS + PAPER_SIZED

ROW_IDS = tuple(r.id for r in ROWS)


def load_paper(path: Path = PAPER_FILE) -> dict:
    """The paper's Table 1 data file: ``{"citation", "s_per_touch_real", "rows": {id: ...}}``."""
    doc = yaml.safe_load(Path(path).read_text())
    if not isinstance(doc, dict) or not isinstance(doc.get("rows"), dict):
        raise ValueError(f"{path}: expected a mapping with 'rows'")
    return doc


def select_rows(ids=None) -> tuple:
    """The rows named by ``ids`` (all when None); ValueError naming unknown ids."""
    if not ids:
        return ROWS
    unknown = [i for i in ids if i not in ROW_IDS]
    if unknown:
        raise ValueError(f"unknown row(s) {', '.join(unknown)}; valid: {', '.join(ROW_IDS)}")
    return tuple(r for r in ROWS if r.id in ids)


def run_row(row: Row, trials: int, seed: int, s_per_touch: float, progress=None) -> dict:
    """Our figures for ``row`` (schema of the ``ours`` entry of ``--json``)."""
    m = load_map(row.map_name)
    n = row.trials or trials
    knobs = OracleKnobs(displacement_scale=row.displacement_scale)
    results = []
    for k in range(n):
        results.append(run_trial(row.method, m, seed, k, params=row.params, knobs=knobs))
        if progress is not None:
            progress.update(1)
    s = summarise(results)
    radius = hole_radius(m)  # a size for the reader, not the test (core.goal.judge_hole)
    mean = s["touches_mean"]
    return {
        "trials": n,
        "success": s["success_rate"],
        "mean": round(mean, 3),
        "std": round(s["touches_std"], 3),
        "max": s["touches_max"],
        # touches x the sim's mean time per touch; a sweep's time is not a touch count
        "time_s": None if row.sweep else round(mean * s_per_touch, 2),
        "map": row.map_name,
        "method": row.method,
        "params": dict(row.params),
        "displacement_scale": row.displacement_scale,
        "goal_radius_mm": round(radius * 1e3, 3),
        # the last touch entered the goal (tool-space map: the tool went in), whatever was reported
        "entered_goal": float(np.mean([r.goal_distance == 0.0 for r in results])),
        "path_length_m": round(s["path_length_mean"], 4),
    }


def run_table(rows, trials: int, seed: int, s_per_touch: float, progress=None) -> dict:
    """The ``--json`` document: ``{"rows": [{"id", "experiment", "where", "paper", "ours"}]}``."""
    paper = load_paper()
    out = []
    for row in rows:
        ref = paper["rows"].get(row.paper_id, {})
        out.append(
            {
                "id": row.id,
                "experiment": experiment_of(row, ref),
                "where": "oracle",
                "paper": ref.get("paper"),
                "ours": run_row(row, trials, seed, s_per_touch, progress),
            }
        )
    return {
        "citation": paper["citation"],
        "seed": seed,
        "s_per_touch": s_per_touch,
        "time_note": "oracle rows: time_s = touches x the sim's measured mean time per touch "
        f"({s_per_touch:g} s); the paper's real robot took about "
        f"{paper['s_per_touch_real']:g} s per touch",
        "rows": out,
    }


def experiment_of(row: Row, ref: dict) -> str:
    """The row's experiment: the paper's words for its own rows (and, marked, for a row of
    the paper's experiment on another map), else the row's own."""
    if row.paper_row and "experiment" in ref:
        return f"{ref['experiment']} {row.experiment.strip()}"
    return ref.get("experiment", row.experiment)


def _fmt(v, pct=False, digits=2) -> str:
    if v is None:
        return "-"
    return f"{100 * v:.0f} %" if pct else f"{v:.{digits}f}"


def format_markdown(doc: dict) -> str:
    """The table as markdown, paper's figures next to ours."""
    lines = [
        f"Paper: {doc['citation']}",
        "",
        f"time: {doc['time_note']}.",
        "",
        "| id | experiment | where | map | trials | success paper / ours | mean paper / ours "
        "| std paper / ours | time s paper / ours |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    if any(r["where"].startswith("sim") for r in doc["rows"]):
        lines[2:2] = [
            "time in the sim rows: the robot's time to the hole, mean (p95) over the "
            "localized runs: from the first target to the touch that entered the hole, its "
            "touches and moves on the sim's clock plus the arm's waits for the decisions "
            "(end to end through sim_node and localizer_node); their success is "
            "the tool inserted at the reported hole (the paper's count). The where column "
            "names the sim's robot profile: sim fr3 (the FR3's force estimate, reflex, "
            "repeatability and calibration, docs/fr3-profile.md) or sim ideal (exact).",
            "",
        ]
    for r in doc["rows"]:
        p, o = r["paper"] or {}, r["ours"]
        if o is None:
            lines.append(
                f"| {r['id']} | {r['experiment']} | {r['where']} | - | - | "
                f"not run: {r.get('skipped', '')} | | | |"
            )
            continue
        lines.append(
            f"| {r['id']} | {r['experiment']} | {r['where']} | {o['map']} | "
            f"{p.get('trials', '-')} / {o['trials']} | "
            f"{_fmt(p.get('success'), True)} / {_fmt(o['success'], True)} | "
            f"{_fmt(p.get('mean'))} / {_fmt(o['mean'])} | "
            f"{_fmt(p.get('std'))} / {_fmt(o['std'])} | "
            f"{_fmt(p.get('time_s'), digits=1)} / {_time(o)} |"
        )
    return "\n".join(lines + _failed_runs(doc["rows"]))


def _failed_runs(rows) -> list[str]:
    """Lines after the table: each sim run that was not a success, and why."""
    out = []
    for r in rows:
        for f in (r["ours"] or {}).get("failed_runs", []):
            why = (
                f"{f['message']}; not inserted: {f['insert_reason']}"
                if "insert_reason" in f
                else f["message"]
            )
            out.append(f"- {r['id']} ({r['where']}) run {f['k']}: {why}")
    return ["", "Sim runs that were not a success:", *out] if out else []


def _time(ours: dict) -> str:
    """Our time column: the time to the hole's mean (p95) where runs measured it (the sim
    rows), else the estimate ``time_s``."""
    to_hole = ours.get("time_to_hole_s")
    if to_hole:
        return f"{to_hole['mean']:.1f} (p95 {to_hole['p95']:.1f})"
    return _fmt(ours["time_s"], digits=1)
