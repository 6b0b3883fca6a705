"""scripts/demo.sh end to end with the MuJoCo sim: one run, its output folder and JSON line.

Checks what the demo promises (not the sim's accuracy, which test/sim covers): it
exits with the localization's verdict, prints a one-line JSON summary last, stops every
process it started, and leaves a recording that `rosbags` reads and `pymcap-cli doctor`
accepts, with the sim's and the localizer's topics in it.
"""

from __future__ import annotations

import json
import signal
import subprocess
from collections import Counter
from pathlib import Path

from helpers import child, tool
from one_clock import assert_one_clock

REPO = Path(__file__).resolve().parents[2]


def _procs_of(out: Path) -> list[str]:
    """Command lines of live processes that mention the demo's output folder."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if str(out) in cmd and "pytest" not in cmd:
            found.append(cmd)
    return found


def _stamp_ns(msg) -> int | None:
    """The header stamp of a decoded message (Clock: its time; TFMessage, MarkerArray: the
    first element's), None when it has none."""
    if hasattr(msg, "header"):
        return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    if hasattr(msg, "clock"):
        return msg.clock.sec * 10**9 + msg.clock.nanosec
    for name in ("transforms", "markers"):
        items = getattr(msg, name, None)
        if items:
            return _stamp_ns(items[0])
    return None


def test_demo_runs_and_cleans_up(tmp_path, ros_env):
    out = tmp_path / "demo"
    env = ros_env  # a ROS domain this test holds alone (test/conftest.py)
    demo = ["bash", str(REPO / "scripts" / "demo.sh"), "--seed", "1", "--out", str(out)]
    p = subprocess.run(
        [*demo, "--no-plot", "--insert"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    lines = p.stdout.strip().splitlines()
    assert lines, p.stderr
    line = json.loads(lines[-1])
    assert set(line) >= {"success", "touches", "error_mm", "goal_radius_mm", "wall_s", "mcap"}
    assert (p.returncode == 0) == line["success"], p.stdout + p.stderr
    # success means the hole: the reported one within the goal's radius of the sim's truth
    if line["success"]:
        assert line["error_mm"] is not None and line["error_mm"] <= line["goal_radius_mm"]
    assert line["touches"] >= 1 and line["wall_s"] > 0
    assert Path(line["mcap"]) == out / "run.mcap"
    assert not _procs_of(out), "demo.sh left processes running"
    # --insert: the sim inserted the tool at the reported hole. On this probe-tip map the
    # reported hole is where the tip entered the bore, so a found hole takes the tool in.
    assert isinstance(line["inserted"], bool) and line["insert_reason"]
    assert line["inserted"] == line["success"], line
    if line["inserted"]:
        assert line["insert_depth_mm"] >= 4.9  # core.insertion.NOMINAL_DEPTH, 0.1 mm tolerance

    from rosbags.highlevel import AnyReader

    counts, stamped = Counter(), 0
    with AnyReader([out / "run.mcap"]) as reader:  # rosbags: a reader we did not write
        for con, log_time, raw in reader.messages():
            counts[con.topic] += 1
            stamp = _stamp_ns(reader.deserialize(raw, con.msgtype))
            if stamp:  # one clock: header stamps and log times agree (sim time)
                assert_one_clock(con.topic, stamp, log_time)
                stamped += 1
    assert stamped > 0
    for topic in (
        "/touch/probe_target",
        "/touch/contact",
        "/touch/search_state",
        "/joint_states",
        "/probe/wrench",
        "/ground_truth/hole",
        "/tf",
        "/tf_static",
        "/robot_description",
    ):
        assert counts[topic] > 0, (topic, counts)
    assert counts["/touch/contact"] == line["touches"] or not line["success"]
    # the Foxglove layout (config/foxglove) shows only what this recording holds
    from touch_localizer.replay.foxglove_layout import layout_topics, load_layout

    for topic in layout_topics(load_layout()):
        assert counts[topic] > 0, (topic, counts)
    d = subprocess.run(
        [tool("pymcap-cli"), "doctor", str(out / "run.mcap")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert d.returncode == 0, d.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["goals"] and summary["goals"][-1]["error_mm"] is not None
    if line["success"]:
        assert line["error_mm"] < 3.0  # the touch that entered the 3.5 mm hole


def test_demo_rejects_bad_options(tmp_path):
    for argv in (
        ["--seed", "x"],
        ["--map", "../etc"],
        ["--map", "no_such_map"],
        ["--method", "infogian"],
        ["--bogus"],
        ["--seed"],
    ):
        p = subprocess.run(
            ["bash", str(REPO / "scripts" / "demo.sh"), *argv],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert p.returncode == 2, (argv, p.stdout, p.stderr)
        assert "demo.sh: error:" in p.stderr
        assert "demo: output in" not in p.stdout, "nothing may start before the options are checked"
    # the valid names are listed
    assert "infogain" in p_method_names(tmp_path) and "alg1" in p_method_names(tmp_path)


def p_method_names(tmp_path) -> str:
    p = subprocess.run(
        ["bash", str(REPO / "scripts" / "demo.sh"), "--method", "infogian"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    return p.stderr


def test_sigterm_after_the_third_touch_reports_the_recorded_touches(tmp_path, ros_env):
    """An interrupted demo tells the truth: its JSON line gives the touches the recording
    holds, and summary.txt is built from the recording (not from a result that never came)."""
    out = tmp_path / "demo"
    argv = [
        "bash",
        str(REPO / "scripts" / "demo.sh"),
        "--seed",
        "3",  # seven touches (the sim and the localizer are deterministic for a seed)
        "--out",
        str(out),
        "--no-plot",
    ]
    lines = []
    with child(argv, ros_env, cwd=tmp_path) as demo:
        for text in demo.stdout:  # until the third touch is reported (the localizer's feedback)
            lines.append(text)
            if text.startswith("touch   3") or text.startswith("FOUND"):
                break
        assert lines and lines[-1].startswith("touch   3"), "".join(lines)
        demo.send_signal(signal.SIGTERM)
        rest, _ = demo.communicate(timeout=60)
    output = "".join(lines) + rest
    assert demo.returncode == 143, output
    line = json.loads(output.strip().splitlines()[-1])
    assert line["success"] is False and "SIGTERM" in line["reason"], line
    assert "goal canceled" in output, output
    assert "canceled" in (out / "localizer.log").read_text()
    assert not _procs_of(out), "demo.sh left processes running"

    from touch_localizer.replay.recording import read_recording
    from touch_localizer.replay.summary import touch_rows

    rows = [r for r in touch_rows(read_recording(out / "run.mcap")) if r.goal_id]
    assert len(rows) >= 3 and line["touches"] == len(rows), (line, len(rows))
    summary = (out / "summary.txt").read_text()
    assert "Errno" not in summary and "Traceback" not in summary, summary
    assert f": {len(rows)} touches, " in summary, summary  # the goal's line
    assert all(f" {r.target_id:10d} " in summary for r in rows), summary  # one row per touch
