"""Tasks run by a pool of worker processes, one ROS domain each: `sim_bench --workers N`.

A worker is a long-lived child process started from ``argv`` with ``ROS_DOMAIN_ID`` set to
its own reserved id (domain_ids.py) and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so the
ROS graphs of different workers never see each other. The protocol is JSON lines: the
driver writes ``{"index": i, "task": {...}}`` to the worker's stdin, the worker answers
``{"index": i, "result": {...}}`` on its stdout, one task at a time; EOF on stdin means stop.
The worker's stderr goes to ``worker_<slot>.log`` in the log folder.

Results come back in task order, whatever order the workers finish in. A run whose worker
dies (or answers nothing within ``run_timeout``, or garbles the protocol) gets
``failed(task, reason)`` instead of a hang: the worker's whole process group (it runs in its
own session, so every process it started, e.g. a sim) is killed and a fresh worker takes its
domain for the remaining tasks. A driver killed before it could stop them (SIGKILL, SIGTERM)
leaves no worker behind: each gets the driver's pid (``core.parent_watch.DRIVER_PID_ENV``)
and kills its group once the driver is gone (the worker program calls
``core.parent_watch.exit_with_parent``). ROS-free: the driver only starts processes and reads
pipes.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import subprocess
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from touch_localizer.core.parent_watch import DRIVER_PID_ENV
from touch_localizer.processes.domain_ids import child_env

#: s a worker gets to exit after EOF on its stdin before its process group is killed.
STOP_GRACE_S = 20.0


@dataclass
class _Worker:
    slot: int
    domain_id: int
    proc: subprocess.Popen
    log: Path
    buffer: bytearray = field(default_factory=bytearray)
    index: int | None = None  # the task in flight
    deadline: float = float("inf")


def worker_env(domain_id: int, env: dict | None = None) -> dict:
    """The environment of the worker on ``domain_id``: its domain, discovery on loopback."""
    out = child_env(domain_id, env)  # the driver holds the domain: the worker's nodes join it
    out.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    out[DRIVER_PID_ENV] = str(os.getpid())  # the worker ends with this driver (parent_watch)
    return out


def _log_tail(path: Path, lines: int = 3) -> str:
    try:
        tail = path.read_text(errors="replace").strip().splitlines()[-lines:]
    except OSError:
        return ""
    return " / ".join(t.strip() for t in tail)


def _kill_group(proc: subprocess.Popen) -> None:
    # the worker leads its own session: its pid is the group of everything it started
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


class WorkerPool:
    """Runs ``tasks`` on one worker per domain id; see the module docstring."""

    def __init__(
        self,
        argv: list[str],
        domain_ids: list[int],
        failed: Callable[[dict, str], dict],
        run_timeout: float,
        log_dir: Path,
        env: dict | None = None,
    ):
        if not domain_ids:
            raise ValueError("a worker pool needs at least one domain id")
        if len(set(domain_ids)) != len(domain_ids):
            raise ValueError(f"domain ids must be distinct, got {domain_ids}")
        if not run_timeout > 0:
            raise ValueError(f"run_timeout must be > 0 s, got {run_timeout}")
        self.argv, self.domain_ids, self.failed = list(argv), list(domain_ids), failed
        self.run_timeout, self.env = float(run_timeout), env
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)

    def run(self, tasks: list[dict], on_result: Callable[[int, dict], None] | None = None):
        """Results of ``tasks``, in task order; ``on_result(index, result)`` as each arrives."""
        self._tasks, self._results = list(tasks), [None] * len(tasks)
        self._pending, self._on_result = deque(range(len(tasks))), on_result
        self._sel = selectors.DefaultSelector()
        workers = [self._start(s, d) for s, d in enumerate(self.domain_ids[: len(tasks)])]
        grace = 0.0  # interrupted (Ctrl-C, an error here): kill the workers at once
        try:
            for w in workers:
                self._dispatch(w)
            while self._open(workers):
                self._step(workers)
            grace = STOP_GRACE_S
        finally:
            for w in workers:
                self._stop(w, grace)
            self._sel.close()
        return self._results

    # ------------------------------------------------------------------ workers
    def _start(self, slot: int, domain_id: int) -> _Worker:
        log = self.log_dir / f"worker_{slot}.log"
        with open(log, "ab") as err:
            proc = subprocess.Popen(
                self.argv,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=err,
                env=worker_env(domain_id, self.env),
                start_new_session=True,
            )
        w = _Worker(slot, domain_id, proc, log)
        self._sel.register(proc.stdout, selectors.EVENT_READ, w)
        return w

    def _stop(self, w: _Worker, grace: float) -> None:
        if w.proc.stdin and not w.proc.stdin.closed:
            try:
                w.proc.stdin.close()  # EOF: the worker's loop ends
            except OSError:
                pass
        try:
            w.proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            pass
        _kill_group(w.proc)  # also whatever it left behind
        if w.proc.stdout:
            try:
                self._sel.unregister(w.proc.stdout)
            except (KeyError, ValueError):
                pass
            w.proc.stdout.close()

    def _open(self, workers) -> bool:
        return any(w.index is not None for w in workers) or bool(self._pending)

    def _dispatch(self, w: _Worker) -> None:
        if w.index is not None or not self._pending:
            return
        i = self._pending.popleft()
        w.index, w.deadline = i, time.monotonic() + self.run_timeout
        line = json.dumps({"index": i, "task": self._tasks[i]}) + "\n"
        try:
            w.proc.stdin.write(line.encode())
            w.proc.stdin.flush()
        except OSError:  # it died before reading: the next read sees EOF and says why
            pass

    # ------------------------------------------------------------------ events
    def _step(self, workers) -> None:
        now = time.monotonic()
        busy = [w for w in workers if w.index is not None]
        wait = max(0.0, min((w.deadline for w in busy), default=now + 1.0) - now)
        for key, _ in self._sel.select(timeout=min(wait, 1.0)):
            self._read(key.data, workers)
        now = time.monotonic()
        for w in list(workers):
            if w.index is not None and now > w.deadline:
                self._replace(
                    w, workers, f"no result within {self.run_timeout:g} s (worker killed)"
                )

    def _read(self, w: _Worker, workers) -> None:
        data = os.read(w.proc.stdout.fileno(), 1 << 16)
        if not data:
            try:
                code = w.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:  # closed its stdout but lives on
                code = "none (it closed its stdout)"
            tail = _log_tail(w.log)
            why = f"worker on ROS domain {w.domain_id} exited with code {code}"
            self._replace(w, workers, why + (f": {tail}" if tail else ""))
            return
        w.buffer += data
        while b"\n" in w.buffer and w in workers:
            line, _, rest = w.buffer.partition(b"\n")
            w.buffer = bytearray(rest)
            try:
                reply = json.loads(line)
                index, result = int(reply["index"]), dict(reply["result"])
            except (ValueError, KeyError, TypeError):
                self._replace(w, workers, f"worker sent a malformed line: {line[:200]!r}")
                return
            if index != w.index:
                self._replace(w, workers, f"worker answered task {index}, not {w.index}")
                return
            w.index = None
            self._finish(index, result)
            self._dispatch(w)

    def _finish(self, index: int, result: dict) -> None:
        self._results[index] = result
        if self._on_result is not None:
            self._on_result(index, result)

    def _replace(self, w: _Worker, workers, reason: str) -> None:
        """Fail ``w``'s run with ``reason``, kill it and start a fresh worker on its domain."""
        self._sel.unregister(w.proc.stdout)
        _kill_group(w.proc)
        w.proc.stdout.close()
        if w.proc.stdin:
            try:
                w.proc.stdin.close()
            except OSError:
                pass
        if w.index is not None:
            self._finish(w.index, self.failed(self._tasks[w.index], reason))
        workers.remove(w)
        if self._pending:
            fresh = self._start(w.slot, w.domain_id)
            workers.append(fresh)
            self._dispatch(fresh)
