"""A worker ends when its driver is killed (core.parent_watch): a sim worker with every process
of its own group, a pool worker alone (its driver's group may hold the user's pipeline)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from touch_localizer.core.parent_watch import DRIVER_PID_ENV

FOREVER = "import threading; threading.Event().wait()"
# The worker: maybe a process of its own (as a sim worker starts its sim), the watch, its pids
# on stdout, then it waits forever: only the watch can end it.
WORKER = f"""
import os, subprocess, sys, threading
from touch_localizer.core.parent_watch import exit_with_parent
extra = [subprocess.Popen([sys.executable, "-c", {FOREVER!r}]).pid] if sys.argv[1] == "1" else []
exit_with_parent(poll_s=0.05)
print(os.getpid(), *extra, flush=True)
threading.Event().wait()
"""
# The driver: a bystander in its own process group (as `tee` is in a shell pipeline), then
# the worker (in a session of its own, as processes.worker_pool starts it, or in the driver's
# group, as a ProcessPoolExecutor does); it waits on the worker until it is killed.
DRIVER = f"""
import os, subprocess, sys
bystander = subprocess.Popen([sys.executable, "-c", {FOREVER!r}])
env = dict(os.environ, {DRIVER_PID_ENV}=str(os.getpid()))
own = sys.argv[1] == "1"
worker = subprocess.Popen([sys.executable, "-c", {WORKER!r}, sys.argv[1]], env=env,
                          start_new_session=own)
print(bystander.pid, flush=True)
worker.wait()
"""


def _alive(pid: int) -> bool:
    """Running (a zombie, dead but not yet reaped by its new parent, is not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state != "Z"


def _gone_within(pids, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while any(_alive(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)  # polling the processes' state, not waiting for an event
    return True


def _kill(pids) -> None:
    for p in pids:
        try:
            os.kill(p, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
@pytest.mark.parametrize("own_session", [True, False], ids=["sim_worker", "pool_worker"])
def test_a_killed_drivers_worker_ends_and_nothing_else_does(own_session):
    driver = subprocess.Popen(
        [sys.executable, "-c", DRIVER, "1" if own_session else "0"],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,  # the driver's group is not pytest's
    )
    pids = []
    try:
        bystander = int(driver.stdout.readline())
        worker = [int(p) for p in driver.stdout.readline().split()]
        pids = [bystander, *worker]
        assert worker and all(_alive(p) for p in pids)
        driver.kill()  # SIGKILL: no finally of the driver's runs
        driver.wait()
        # 30 s: the watch looks every 0.05 s; without it the worker waits forever
        assert _gone_within(worker, 30.0), f"worker processes {worker} outlived their driver"
        assert _alive(bystander), "the watch killed a process outside the worker's own group"
    finally:
        driver.kill()
        _kill(pids)
