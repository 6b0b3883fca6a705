"""touch-sim-bench: figures printed and written as JSON; user errors exit 2 without a traceback."""

import json
import subprocess
import sys

import pytest

from touch_sim_fr3.bench_cli import main


def test_bench_writes_the_issue_fields(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert (
        main(
            [
                "--map",
                "audio_socket",
                "--touches",
                "3",
                "--seed",
                "2",
                "--json",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    data = json.loads(out.read_text())
    for key in (
        "height_error_um_mean_abs",
        "height_error_um_max_abs",
        "lateral_error_mm_max",
        "sim_s_per_touch",
        "real_time_factor",
    ):
        assert isinstance(data[key], float), key
    assert data["touches"] == 3 and data["faces_touched"] == 3  # one touch per face
    assert data["status_counts"]["CONTACT"] == 3
    assert data["height_error_um_max_abs"] < 10.0
    assert data["hole_reached_bottom"] and data["off_object_no_contact"]
    assert 0 < data["physics_share"] < 1 and 0 < data["controller_share"] < 1
    assert "real-time factor" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--map", "no_such_map", "--touches", "1"], "no_such_map"),
        (["--touches", "0"], "--touches"),
        (["--speed", "-1"], "--speed"),
    ],
)
def test_bench_user_errors_exit_2_with_message(argv, words):
    proc = subprocess.run(
        [sys.executable, "-m", "touch_sim_fr3.bench_cli", *argv, "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert words in proc.stderr and "Traceback" not in proc.stderr
