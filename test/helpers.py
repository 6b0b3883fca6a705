"""Helpers the test modules share: ``from helpers import tool, wait_until, ...``.

test/ is on sys.path because test/conftest.py lives there (pytest puts a rootdir conftest's
folder first on the path), the same way test/ros/localize_result.py and
test/executor/spring_arm.py are found by the tests beside them.

- ``tool(name)``: the path of one of this environment's console scripts.
- ``wait_until(predicate, timeout, what)``: poll a condition that nothing signals.
- ``node_argv(exe, params_file=None, **params)``: a node's command line with ROS parameters.
- ``localize_argv(**overrides)``: touch-localize's command line for one goal.
- ``call_with_retry(executor, spin_until, make_request, total)``: a request until answered.
- ``live_count(path, topic)``: messages of a topic in a recorder's file as it is on disk now.
- ``popen(argv, env)``: a child process whose output (stdout and stderr) is one text pipe.
- ``child(argv, env)``: ``popen`` for a with block, killed if it still runs at the block's end.
- ``stop_process(proc, sig, timeout)``: signal a child, wait (kill it if it hangs), its output.
- ``on_domain(domain)``, ``end_leaks(domain)``: the processes a test started on its ROS domain
  that still run; ending them (test/conftest.py does when a test releases its domain).

A child process's environment is the ``ros_env`` fixture (test/conftest.py): this test's own
ROS domain, discovery on this machine.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from touch_localizer.processes.domain_ids import HELD_ENV, held_ids
from touch_localizer.replay.recording import RecordingError, read_recording

BIN = Path(sys.executable).parent


def tool(name: str) -> str:
    """The console script ``name`` of this environment (.venv/bin), else the one on PATH."""
    path = BIN / name
    if os.access(path, os.X_OK):
        return str(path)
    found = shutil.which(name)
    assert found, f"no console script {name!r} in {BIN} or on PATH: run scripts/setup.sh"
    return found


def wait_until(predicate, timeout: float, what: str, step: float = 0.02) -> None:
    """Poll ``predicate()`` until it holds; fail naming ``what`` after ``timeout`` s.

    For states that no event announces (a file's contents, another process's log, a
    subscription count). Where a thread can set an Event or a future can call back, wait on
    that instead."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(step)
    if not predicate():  # once more: the deadline may have passed during a slow check
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def call_with_retry(executor, spin_until, make_request, total: float, per_try: float = 5.0):
    """Send ``make_request() -> Future`` until one is answered; return its Future or None.

    ``spin_until`` is the conftest fixture. Why retry: a service reply is lost when the
    server has not yet matched the client's reply reader (discovery is asynchronous on each
    side; client.service_is_ready() only shows the client's side). On a loaded machine that
    window lasts seconds. Only for requests that are safe to repeat (a read, an idempotent
    goal); any answered one counts.
    """
    futures = []
    deadline = time.monotonic() + total
    while time.monotonic() < deadline:
        futures.append(make_request())
        if spin_until(
            executor,
            lambda: any(f.done() for f in futures),
            min(per_try, deadline - time.monotonic()),
        ):
            return next(f for f in futures if f.done())
    return None


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if not isinstance(value, (str, int, float, Path)):  # a tuple, list, array
        return "[" + ", ".join(_ros_value(v) for v in value) + "]"
    return str(value)


def node_argv(exe: str, params_file: str | Path | None = None, **params) -> list[str]:
    """``exe --ros-args [--params-file F] -p name:=value ...`` in the order given."""
    argv = [tool(exe), "--ros-args"]
    if params_file is not None:
        argv += ["--params-file", str(params_file)]
    for name, value in params.items():
        argv += ["-p", f"{name}:={_ros_value(value)}"]
    return argv


# The goal most end-to-end tests send: the audio socket where the sim puts it by default
# (config/sim.yaml: guess [0.5, 0.0, 0.07], base_height 0.05), a 5 s touch timeout.
LOCALIZE_DEFAULTS = {
    "map": "audio_socket",
    "guess": (0.5, 0.0, 0.07),
    "base_height": 0.05,
    "touch_timeout": 5.0,
}


def localize_argv(**overrides) -> list[str]:
    """touch-localize's command line: LOCALIZE_DEFAULTS with ``overrides`` applied.

    A keyword is the option's name with ``_`` for ``-`` (``max_touches=200`` is
    ``--max-touches 200``); a tuple or list gives several values, True a bare flag, and None
    or False leaves the option out (``base_height=None``: the base height is unknown). Options
    keep the defaults' order, new ones follow in the order given."""
    argv = [tool("touch-localize")]
    for name, value in {**LOCALIZE_DEFAULTS, **overrides}.items():
        if value is None or value is False:
            continue
        argv.append("--" + name.replace("_", "-"))
        if value is not True:
            several = not isinstance(value, (str, int, float, Path))  # a tuple, list, array
            argv += [str(v) for v in (value if several else [value])]
    return argv


def live_count(path: Path, topic: str) -> int:
    """Messages of ``topic`` in touch-record's file as it is on disk now (0 before its header):
    what a test awaits before it stops the recorder, which writes what it has received."""
    try:
        return read_recording(path).counts().get(topic, 0)
    except RecordingError:
        return 0


def popen(argv: list[str], env: dict, **kw) -> subprocess.Popen:
    """Start ``argv`` with its stdout and stderr on one text pipe (read it line by line), or
    on the file ``stdout=`` names (an open file: a node's log)."""
    opts = {"stdout": subprocess.PIPE, "stderr": subprocess.STDOUT, "text": True, **kw}
    return subprocess.Popen(argv, env=env, **opts)


@contextlib.contextmanager
def child(argv: list[str], env: dict, **kw):
    """``with child(argv, env) as proc:`` -- ``popen``, and a child still running when the block
    ends (a failed assertion, a timeout) is killed, so that no test leaves one behind."""
    proc = popen(argv, env, **kw)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def stop_process(proc: subprocess.Popen, sig=signal.SIGINT, timeout: float = 20.0) -> str:
    """Send ``sig`` to a child that still runs and wait for it to exit; one that outlives
    ``timeout`` s is killed (its return code then says so). Returns what it wrote to a pipe
    (``popen``), '' for one that writes to a file."""
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out or ""


#: s a test's processes get to exit after it ends (a node's ROS shutdown under load)
LEAK_GRACE_S = 15.0


def started_on(environ: bytes, domain: int) -> bool:
    """Whether a /proc environ is a test's child's on ``domain``: ROS_DOMAIN_ID and the held
    list name it (a shell's ROS_DOMAIN_ID alone, pytest's own, does not count)."""
    env = dict(v.split(b"=", 1) for v in environ.split(b"\0") if b"=" in v)
    held = env.get(HELD_ENV.encode(), b"").decode(errors="replace")
    return env.get(b"ROS_DOMAIN_ID") == str(domain).encode() and domain in held_ids(
        {HELD_ENV: held}
    )


def on_domain(domain: int) -> list[tuple[int, str]]:
    """(pid, command line) of this user's live processes that a test started on ``domain``,
    other than this one (a zombie's environ reads empty)."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            if started_on((d / "environ").read_bytes(), domain):
                found.append((int(d.name), (d / "cmdline").read_bytes().replace(b"\0", b" ")))
        except OSError:  # gone meanwhile, or another user's
            continue
    return [(pid, cmd.decode(errors="replace").strip()) for pid, cmd in found]


def end_leaks(domain: int, grace: float = LEAK_GRACE_S) -> list[str]:
    """Wait ``grace`` s for the processes a test left on its domain, kill the rest; return
    their command lines. A survivor would serve the next holder of the domain: a stray
    localizer answers its goals (seen: 'goal not accepted' where no server was started)."""
    deadline = time.monotonic() + grace
    while (left := on_domain(domain)) and time.monotonic() < deadline:
        time.sleep(0.1)  # polling /proc: no event tells that another process exited
    for pid, _cmd in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    return [cmd for _pid, cmd in left]
