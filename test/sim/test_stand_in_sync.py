"""executor_bench --in-process: the executor's state machine on the low-level mode's robot in
one process (touch_sim_fr3.stand_in_sync), with its phases in the JSON."""

import json

from touch_sim_fr3.ros.executor_bench import main


def test_in_process_touches_through_the_executor_with_phases(tmp_path):
    out = tmp_path / "inproc.json"
    assert main(["--touches", "2", "--seed", "1", "--in-process", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    ex = d["executor"]
    assert d["in_process"] and ex["contacts"] == 2 and not ex["faults"]
    assert set(ex["phases_s"]) == {"approach", "descend", "retract"}
    assert abs(ex["height_error_um_mean"]) < 200  # a touch of the face, not a fault's point
    # robot time, comparable with the built-in touch on the same points
    assert 0.5 < d["time_ratio"] < 2.0
