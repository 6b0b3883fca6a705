"""A worker process that ends when the process that started it is gone (ROS-free).

A driver that runs its trials in worker processes (touch-bench's pool, sim_bench's workers)
cleans them up when it ends normally or on Ctrl-C. Killed (SIGKILL, or SIGTERM, whose default
action skips every ``finally``: a CI timeout, ``timeout``, a user's script), it cannot: its
workers would run on to the end of their batch or run, a sim worker with its sim and localizer
and its ROS domain held. Each worker watches its parent instead: once the process that started
it has gone (the worker is adopted by init or a subreaper), it kills itself, or its whole
process group when it leads one of its own (``processes.worker_pool`` starts each sim worker
in its own session, and that group holds the sim it started).
"""

from __future__ import annotations

import os
import signal
import threading

#: Environment variable a driver sets to its pid for the workers it starts: a worker that
#: compares its parent with it sees a driver that died before the worker could look.
DRIVER_PID_ENV = "TOUCH_DRIVER_PID"
#: s between two looks at the parent: how long a worker outlives its driver at most.
POLL_S = 0.5


def driver_pid() -> int | None:
    """The driver's pid from :data:`DRIVER_PID_ENV`, or None if unset or not a pid."""
    value = os.environ.get(DRIVER_PID_ENV, "")
    return int(value) if value.isdigit() and int(value) > 1 else None


def exit_with_parent(parent: int | None = None, poll_s: float = POLL_S) -> threading.Thread:
    """Start a daemon thread that ends this process once its parent is no longer ``parent``
    (default: :func:`driver_pid`, else the parent now): SIGKILL to this process's group if it
    leads it, else to this process alone (a pool worker shares its driver's group, which may
    hold the user's shell pipeline). Returns the thread."""
    expected = parent or driver_pid() or os.getppid()
    own_group = os.getpgrp() == os.getpid()
    stop = threading.Event()

    def watch() -> None:
        while os.getppid() == expected:
            stop.wait(poll_s)  # a timed wait on an event nothing sets: the poll's period
        if own_group:
            os.killpg(os.getpgrp(), signal.SIGKILL)
        os.kill(os.getpid(), signal.SIGKILL)

    thread = threading.Thread(target=watch, name="exit-with-parent", daemon=True)
    thread.start()
    return thread
