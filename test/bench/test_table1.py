"""touch-table1: schema of its JSON, the paper's data file, success counted by the hole."""

import json

import pytest

import touch_localizer.bench.table1 as table1
import touch_localizer.cli.table1 as table1_cli
from touch_localizer.bench.runner import TrialResult, run_trial

PAPER_IDS = [
    "audio_random",
    "audio_alg1",
    "audio_alg2",
    "audio_noisy_det",
    "audio_noisy_prob",
    "taskboard_probe",
    "taskboard_connector",
]
FIGURES = {"trials", "success", "mean", "std", "time_s"}


def test_paper_data_file_holds_every_paper_row():
    doc = table1.load_paper()
    assert "Sensors 25(15):4567" in doc["citation"]
    assert sorted(doc["rows"]) == sorted(PAPER_IDS)
    for row in doc["rows"].values():
        assert set(row["paper"]) == FIGURES and row["experiment"]
    assert set(PAPER_IDS) < set(table1.ROW_IDS)


def test_cli_json_schema(tmp_path, capsys):
    out = tmp_path / "t1.json"
    rows = "audio_alg1,taskboard_probe,audio_infogain"
    rc = table1_cli.main(
        ["--trials", "3", "--seed", "2", "--rows", rows, "--json", str(out), "--no-progress"]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "| audio_alg1 |" in text and "touches x the sim's measured mean time" in text
    doc = json.loads(out.read_text())
    assert [r["id"] for r in doc["rows"]] == rows.split(",")
    for r in doc["rows"]:
        assert set(r) >= {"id", "experiment", "where", "paper", "ours"}
        assert r["where"] == "oracle"
        assert FIGURES <= set(r["ours"]) and r["ours"]["trials"] == 3
        assert r["ours"]["time_s"] == pytest.approx(r["ours"]["mean"] * doc["s_per_touch"], 0.01)
    assert doc["rows"][0]["paper"]["mean"] == 5.83
    assert doc["rows"][2]["paper"] is None  # our extra row
    # the figures are the runner's: trial k of the seed, as touch-bench
    row = table1.select_rows(["audio_alg1"])[0]
    m = table1.load_map(row.map_name)
    touches = [run_trial("alg1", m, 2, k).touches for k in range(3)]
    assert doc["rows"][0]["ours"]["mean"] == pytest.approx(sum(touches) / 3, abs=1e-3)


def test_success_is_the_judged_hole_not_the_touch_that_entered(monkeypatch):
    """A row's success is run_trial's verdict on the reported hole (core.goal.judge_hole, the
    goal region at the true placement); ``entered_goal`` only says the last touch went in."""
    row = table1.select_rows(["audio_alg1"])[0]
    verdicts = iter([True, False, False, True])

    def fake_trial(name, region_map, seed, index, **kw):
        ok = next(verdicts)
        return TrialResult(
            touches=4,
            success=ok,
            status="found",
            path_length=0.0,
            hole_error=0.001,
            goal_distance=0.0,  # every last touch entered the goal
            update_s=[1e-4],
            propose_s=[1e-4],
        )

    monkeypatch.setattr(table1, "run_trial", fake_trial)
    ours = table1.run_row(row, 4, 0, 1.0)
    assert ours["success"] == pytest.approx(0.5)
    assert ours["entered_goal"] == 1.0


def test_noise_free_rows_succeed_wherever_the_last_touch_entered_the_goal():
    """The reported hole is the touch that entered (as the Localize action reports it), so a
    noise-free row's success is its entered_goal: 100 % where every trial went in."""
    for row in table1.select_rows(["audio_alg1", "audio_random", "taskboard_probe"]):
        ours = table1.run_row(row, 12, 3, 1.0)
        assert ours["success"] == ours["entered_goal"], (row.id, ours)
    assert table1.run_row(table1.select_rows(["audio_alg1"])[0], 12, 3, 1.0)["success"] == 1.0


def test_cli_errors(capsys):
    assert table1_cli.main(["--rows", "audio_alg9", "--no-progress"]) == 2
    assert "unknown row(s) audio_alg9" in capsys.readouterr().err
    assert table1_cli.main(["--trials", "0", "--no-progress"]) == 2
    assert "--trials must be >= 1" in capsys.readouterr().err


def test_sim_rows_count_the_insertion_and_report_the_time_to_hole():
    from touch_localizer.cli import table1_sim

    row = table1.select_rows(["audio_alg1"])[0]
    bench = {
        "methods": {
            "alg1": {
                "runs": [
                    {
                        "k": 0,
                        "success": True,
                        "inserted": True,
                        "touches": 2,
                        "error_mm": 0.5,
                        "wall_s": 1.0,
                    },
                    # the localizer's success, but the hole is 3 mm off: sim_bench's success
                    # (the hole) is False and so is ours, whatever the insertion did
                    {
                        "k": 1,
                        "success": False,
                        "reported_success": True,
                        "inserted": True,
                        "touches": 4,
                        "error_mm": 3.0,
                        "wall_s": 2.0,
                    },
                    # the hole found, the tool did not go in: not a success (the paper counts
                    # insertions)
                    {
                        "k": 2,
                        "success": True,
                        "inserted": False,
                        "insert_reason": "time limit: blocked, not in the bore",
                        "touches": 3,
                        "error_mm": 0.2,
                        "wall_s": 2.0,
                        "message": "hole found after 3 touches",
                    },
                ],
                # sim_bench's summary of the localized runs' robot time (target_log)
                "time_to_hole_s": {"mean": 2.75, "p95": 3.1},
                "robot_s": {"mean": 2.7, "p95": 3.0},
                "idle_s": {"mean": 0.05, "p95": 0.1},
                "phases_s": {"approach": 1.0, "descend": 1.2, "retract": 0.5},
            }
        }
    }
    ours = table1_sim.sim_row(row, bench, radius=0.0018)
    assert ours["success"] == pytest.approx(1 / 3) and ours["localized"] == pytest.approx(2 / 3)
    assert ours["reported_success"] == 1.0
    assert ours["mean"] == 3.0 and ours["time_s"] == pytest.approx(2.75)
    assert ours["time_to_hole_s"] == {"mean": 2.75, "p95": 3.1}
    assert ours["robot_s"]["mean"] == 2.7 and ours["idle_s"]["p95"] == 0.1
    # each unsuccessful run says why: the localizer's message, and the insertion's reason
    # for a run that found the hole
    assert [f["k"] for f in ours["failed_runs"]] == [1, 2]
    assert "insert_reason" not in ours["failed_runs"][0]
    assert ours["failed_runs"][1]["insert_reason"] == "time limit: blocked, not in the bore"
    doc = {"citation": "c", "time_note": "n", "rows": [_sim_entry(row, ours)]}
    text = table1.format_markdown(doc)
    assert "| 11.1 / 2.8 (p95 3.1) |" in text
    assert (
        "- audio_alg1 (sim fr3) run 2: hole found after 3 touches; not inserted: time limit: "
        "blocked, not in the bore" in text
    )
    bench["methods"]["alg1"]["runs"] = [
        {"k": 0, "success": False, "touches": 0, "message": "invalid goal: max_touches"}
    ]
    with pytest.raises(RuntimeError, match="no run touched: invalid goal"):
        table1_sim.sim_row(row, bench, radius=0.0018)
    # the robot refused the method's one sweep in every run: the row did not search
    refused = "target 9: robot fault: invalid sweep: path 1.565 m long (limit 0.3 m)"
    bench["methods"]["alg1"]["runs"] = [
        {"k": k, "success": False, "touches": 1, "message": refused} for k in range(2)
    ]
    with pytest.raises(RuntimeError, match="the robot refused every run: target 9: robot fault"):
        table1_sim.sim_row(row, bench, radius=0.0018)
    # one refused run among searches is a failed run, not a row that cannot run
    bench["methods"]["alg1"]["runs"][1] = {"k": 1, "success": False, "touches": 30, "message": "x"}
    assert table1_sim.sim_row(row, bench, radius=0.0018)["success"] == 0.0


def _sim_entry(row, ours):
    paper = table1.load_paper()["rows"][row.paper_id]
    return {
        "id": row.id,
        "experiment": "e",
        "where": "sim fr3",
        "paper": paper["paper"],
        "ours": ours,
    }
