"""scripts/test.sh and scripts/env.sh behave as documented: failures and an empty selection
give a non-zero exit, they work from any directory, env.sh is safe to source twice."""

import os
import shutil
import subprocess

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEST_SH = os.path.join(REPO, "scripts", "test.sh")
ENV_SH = os.path.join(REPO, "scripts", "env.sh")


def run(cmd, cwd, timeout=300):
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def test_test_sh_fails_on_a_failing_test_from_another_directory(tmp_path):
    (tmp_path / "test_fails.py").write_text("def test_fails():\n    assert 1 + 1 == 3\n")
    (tmp_path / "test_passes.py").write_text("def test_passes():\n    assert True\n")
    out = run(
        [TEST_SH, "-q", "-p", "no:cacheprovider", "test_fails.py", "test_passes.py"], cwd=tmp_path
    )
    assert out.returncode == 1, out.stdout + out.stderr
    assert "1 failed, 1 passed" in out.stdout


def test_test_sh_passes_with_relative_paths_from_another_directory(tmp_path):
    (tmp_path / "test_passes.py").write_text("def test_passes():\n    assert True\n")
    out = run([TEST_SH, "-q", "-p", "no:cacheprovider", "test_passes.py"], cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "1 passed" in out.stdout


def test_test_sh_treats_no_collected_tests_as_failure(tmp_path):
    (tmp_path / "test_one.py").write_text("def test_one():\n    assert True\n")
    out = run(
        [TEST_SH, "-q", "-p", "no:cacheprovider", "test_one.py", "-k", "no_such_test"], cwd=tmp_path
    )
    assert out.returncode == 5
    assert "collected no tests" in out.stderr


def test_test_sh_ends_a_hung_test_with_a_failure_and_its_stack(tmp_path):
    """A hang would use up CI's time: test.sh bounds every test (TOUCH_TEST_TIMEOUT)."""
    (tmp_path / "test_hangs.py").write_text(
        "import threading\n\ndef test_hangs():\n    threading.Event().wait()\n"
    )
    env = {**os.environ, "TOUCH_TEST_TIMEOUT": "5"}
    out = subprocess.run(
        [TEST_SH, "-q", "-p", "no:cacheprovider", "test_hangs.py"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode != 0
    report = out.stdout + out.stderr
    assert "Timeout" in report and "test_hangs" in report, report


def test_env_sh_twice_adds_each_path_once():
    script = (
        f'source "{ENV_SH}" && source "{ENV_SH}" && '
        'printf "%s\\n" "$PATH" "$AMENT_PREFIX_PATH" "$ROS_AUTOMATIC_DISCOVERY_RANGE"'
    )
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("AMENT_PREFIX_PATH", "ROS_AUTOMATIC_DISCOVERY_RANGE")
    }
    out = subprocess.run(
        ["bash", "-c", script], cwd="/", env=env, capture_output=True, text=True, timeout=30
    )
    assert out.returncode == 0, out.stderr
    path, ament, discovery = out.stdout.splitlines()
    venv = os.path.join(REPO, ".venv")
    assert path.split(":").count(os.path.join(venv, "bin")) == 1
    assert path.split(":")[0] == os.path.join(venv, "bin")
    assert ament.split(":") == [venv]
    assert discovery == "LOCALHOST"


def test_env_sh_without_a_venv_says_to_run_setup(tmp_path):
    (tmp_path / "scripts").mkdir()
    shutil.copy(ENV_SH, tmp_path / "scripts" / "env.sh")
    out = subprocess.run(
        ["bash", "-c", f'source "{tmp_path}/scripts/env.sh"; echo "rc=$?"'],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert "rc=1" in out.stdout
    assert "scripts/setup.sh" in out.stderr
