"""The Task Board connector row as the paper does it (Sec. 4.3), end to end through the sim.

scripts/demo.sh runs spiral_registration on taskboard_connector: the probe slides pressed
along the spiral (each chunk one MODE_SWEEP target answered with its samples), the belief is
updated sample by sample, the probe leaves the spiral for the estimate, then the sim inserts
the connector at the reported hole. Checked from the recording (targets and contacts paired
by target_id) and against the sim's ground truth, not the localizer's verdict.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from touch_localizer.core.goal import hole_radius
from touch_localizer.core.region_map import load_map

REPO = Path(__file__).resolve().parents[2]
MODE_SWEEP = 1  # touch_msgs/ProbeTarget.MODE_SWEEP
SAMPLE_SPACING = 0.0005  # m: spiral_registration's default sample_spacing


def _recorded(mcap: Path):
    """{target_id: (mode, waypoints)}, {target_id: samples (N, 3)} and the true hole."""
    from rosbags.highlevel import AnyReader

    targets, samples, truth = {}, {}, None
    with AnyReader([mcap]) as reader:
        for con, _t, raw in reader.messages():
            if con.topic not in ("/touch/probe_target", "/touch/contact", "/ground_truth/hole"):
                continue
            m = reader.deserialize(raw, con.msgtype)
            if con.topic == "/touch/probe_target":
                targets[m.target_id] = (m.mode, len(m.waypoints))
            elif con.topic == "/touch/contact":  # the first answer per id counts
                samples.setdefault(m.target_id, np.array([[p.x, p.y, p.z] for p in m.samples]))
            else:
                truth = np.array([m.point.x, m.point.y, m.point.z])
    return targets, samples, truth


@pytest.mark.slow
def test_connector_spiral_slides_registers_and_inserts(tmp_path):
    out = tmp_path / "demo"
    env = dict(os.environ, ROS_DOMAIN_ID=str(1 + (os.getpid() * 29 + 5) % 101))
    demo = [
        "bash",
        str(REPO / "scripts" / "demo.sh"),
        *("--map", "taskboard_connector", "--method", "spiral_registration", "--seed", "0"),
        *("--out", str(out), "--no-plot", "--insert"),
    ]
    p = subprocess.run(demo, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    line = json.loads(p.stdout.strip().splitlines()[-1])
    targets, samples, truth = _recorded(out / "run.mcap")
    sweeps = [i for i, (mode, _n) in targets.items() if mode == MODE_SWEEP and i in samples]
    assert sweeps, targets
    # a sweep is one pressed slide sampled along its path, not a few discrete touches
    longest = max(sweeps, key=lambda i: len(samples[i]))
    s = samples[longest]
    assert len(s) >= 20, {i: len(samples[i]) for i in sweeps}
    steps = np.linalg.norm(np.diff(s[:, :2], axis=0), axis=1)
    assert 0.5 * SAMPLE_SPACING < float(np.median(steps)) < 2 * SAMPLE_SPACING
    assert float(steps.sum()) > 0.01  # m of sliding in that one target
    # success means the hole: the reported hole within the goal's radius of the sim's truth
    result = json.loads((out / "result.json").read_text())
    assert truth is not None and result["success"], result
    err = float(np.linalg.norm(np.array(result["hole_position"][:2]) - truth[:2]))
    assert err <= hole_radius(load_map("taskboard_connector")), err
    assert line["success"] and line["inserted"], line
    assert line["insert_depth_mm"] >= 4.9
