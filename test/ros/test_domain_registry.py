"""The ROS domain registry (touch_localizer/processes/domain_ids.py) between the tests, the
console scripts and demo.sh: a process of ours never runs on a domain a test holds, and a
test is never given one of theirs.

Each test here uses a registry of its own (TMPDIR, and so the lock folder, in tmp_path): the
ids it sees are not taken by whatever else runs on the machine, so every assertion is exact.
None of these processes starts ROS communication.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from helpers import end_leaks, localize_argv, on_domain

from touch_localizer.processes.domain_ids import (
    DOMAIN_MIN,
    HELD_ENV,
    claim_domain_id,
    lock_dir,
)

REPO = Path(__file__).resolve().parents[2]
# A process of ours that registers (what entrypoint.init_rclpy does first), prints what it got
# and keeps the lock until its stdin closes.
HOLDER = (
    "import sys\n"
    "from touch_localizer.processes.domain_ids import register_process_domain as r\n"
    "domain, chosen = r()\n"
    "print(domain, chosen, flush=True)\n"
    "sys.stdin.read()\n"
)


@pytest.fixture
def registry(tmp_path, monkeypatch):
    """A registry of this test's own; the environment its children see it in."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", HELD_ENV)}
    env["TMPDIR"] = str(tmp_path)
    return env


def _holder(env: dict) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER], env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    return proc, proc.stdout.readline().strip()


def _free(domain: int) -> bool:
    """Whether a test could reserve ``domain`` now (nobody holds its lock)."""
    fd = os.open(os.path.join(lock_dir(), f"{domain}.lock"), os.O_CREAT | os.O_RDWR, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
    finally:
        os.close(fd)


def test_processes_without_ros_domain_id_share_one_domain_no_test_is_given(registry):
    a, got_a = _holder(registry)
    b, got_b = _holder(registry)
    try:
        # Both chose (and exported) the first id nobody holds privately: they meet each other.
        assert got_a == got_b == f"{DOMAIN_MIN} True"
        assert not _free(DOMAIN_MIN)
        domain, release = claim_domain_id()
        release()
        assert domain != DOMAIN_MIN
    finally:
        for proc in (a, b):
            proc.communicate("")  # stdin closed: the holder exits
    assert _free(DOMAIN_MIN), "the lock outlived the processes that held it"


def test_a_set_ros_domain_id_is_registered_shared(registry):
    env = dict(registry, ROS_DOMAIN_ID="57")
    a, got_a = _holder(env)
    b, got_b = _holder(env)  # a second node of the same user joins the first
    try:
        assert got_a == got_b == "57 False"
        assert not _free(57)
    finally:
        for proc in (a, b):
            proc.communicate("")
    assert _free(57)


def test_a_console_script_refuses_a_domain_a_test_holds(registry):
    domain, release = claim_domain_id()
    try:
        env = dict(registry, ROS_DOMAIN_ID=str(domain))
        p = subprocess.run(localize_argv(), env=env, capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, p.stdout + p.stderr
        assert p.stderr.strip().splitlines() == [
            f"touch-localize: error: ROS_DOMAIN_ID {domain} is reserved by another process "
            f"(a test or bench run; lock {lock_dir()}/{domain}.lock): unset ROS_DOMAIN_ID or "
            "pick another"
        ]
        # The test's own children run on it: the test lists it as held for them.
        held, got = _holder(dict(env, **{HELD_ENV: f"3,{domain}"}))
        held.communicate("")
        assert got == f"{domain} False"
    finally:
        release()


def test_demo_sh_refuses_a_domain_a_test_holds(registry, tmp_path):
    domain, release = claim_domain_id()
    try:
        env = dict(registry, ROS_DOMAIN_ID=str(domain))
        demo = ["bash", str(REPO / "scripts" / "demo.sh"), "--out", str(tmp_path / "out")]
        p = subprocess.run(demo, env=env, capture_output=True, text=True, timeout=300)
        assert p.returncode == 2, p.stdout + p.stderr
        assert f"demo.sh: error: ROS_DOMAIN_ID {domain} is reserved by another process" in p.stderr
        assert not (tmp_path / "out").exists(), "demo.sh started before its domain was refused"
    finally:
        release()


def test_a_process_a_test_leaves_on_its_domain_is_found_and_ended(ros_domain_id):
    """test/conftest.py's leak check: a test's child still running on the test's domain is
    found (and killed, failing the test) before the domain goes to the next holder; a process
    that only has the same ROS_DOMAIN_ID (a user's shell) is not."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain_id)}  # the test's held list
    outsider = {k: v for k, v in env.items() if k != HELD_ENV}
    sleeper = [sys.executable, "-c", "import sys; sys.stdin.read()"]
    ours = subprocess.Popen(sleeper, env=env, stdin=subprocess.PIPE)
    theirs = subprocess.Popen(sleeper, env=outsider, stdin=subprocess.PIPE)
    try:
        assert [pid for pid, _cmd in on_domain(ros_domain_id)] == [ours.pid]
        assert end_leaks(ros_domain_id, grace=0.0) == [" ".join(sleeper)]
        assert ours.wait(timeout=10) == -9  # killed
        assert theirs.poll() is None  # left alone
    finally:
        for p in (ours, theirs):
            p.kill()
            p.wait()
