"""Run a benchmark's trials in parallel: in-process, on a process pool, or on a Ray cluster.

Every trial is seeded by ``[seed, trial]`` alone (see :mod:`touch_localizer.bench.runner`), so
where and in which order trials run changes nothing but the timings: the results of
``workers=4`` or of a Ray cluster are those of ``workers=1``, trial for trial. The timing
columns are measured inside :func:`run_trial`, that is inside the workers.

The plan (map, rows, knobs) goes to each worker ONCE: the pool's initializer receives it, and
on Ray it is put in the object store and handed to one actor per CPU. A worker thus keeps one
map object for all its trials, so the methods' per-map caches (the infogain stack and its
planner statics) are built once per worker, not per trial. With the process backend the
driver is one of the ``workers``: it runs batches beside ``workers`` - 1 pool processes
(``_run_pool``).
"""

from __future__ import annotations

import os
import time
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from multiprocessing import get_context

from threadpoolctl import threadpool_limits

from touch_localizer.bench.runner import OracleKnobs, TrialResult, run_trial
from touch_localizer.core.goal import MAX_TOUCHES_LIMIT, check_touch_budget
from touch_localizer.core.parent_watch import DRIVER_PID_ENV, exit_with_parent
from touch_localizer.core.region_map import RegionMap

BACKENDS = ("process", "ray")


@dataclass(frozen=True)
class BenchRow:
    """One row of a benchmark table: a method, its parameters and the oracle's knobs."""

    method: str
    params: dict = field(default_factory=dict)
    knobs: OracleKnobs = field(default_factory=OracleKnobs)


@dataclass(frozen=True)
class BenchPlan:
    """Everything a worker needs to run any trial of the benchmark."""

    region_map: RegionMap
    rows: dict  # label -> BenchRow
    seed: int
    trials: int
    initial_error: float | None = None
    max_touches: int = MAX_TOUCHES_LIMIT  # each trial's budget, within a goal's limit

    def __post_init__(self):
        check_touch_budget(self.max_touches)  # refused before any worker starts

    def jobs(self) -> list:
        """(row label, trial index) of every trial, trial by trial (every row's trial 0,
        then trial 1, ...): a slow row's trials spread over every batch instead of filling
        the last ones (``batches``)."""
        return [(label, k) for k in range(self.trials) for label in self.rows]

    def run(self, label: str, k: int) -> TrialResult:
        row = self.rows[label]
        return run_trial(
            row.method,
            self.region_map,
            self.seed,
            k,
            params=row.params,
            knobs=row.knobs,
            initial_error=self.initial_error,
            max_touches=self.max_touches,
        )

    def run_batch(self, batch: Iterable) -> list:
        return [(label, k, self.run(label, k)) for label, k in batch]


def default_workers() -> int:
    """The CPUs this process may run on (the affinity mask, not the machine's count)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def check_execution(workers: int, backend: str, address: str | None) -> None:
    """A ValueError naming the bad option, before anything runs."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r} (valid: {', '.join(BACKENDS)})")
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    if address is not None and backend != "ray":
        raise ValueError("--address needs --backend ray")


def run_plan(
    plan: BenchPlan,
    *,
    workers: int = 1,
    backend: str = "process",
    address: str | None = None,
    progress: Callable[[int], None] | None = None,
    worker_cpu: dict | None = None,
) -> dict:
    """Run every trial of ``plan``; returns {row label: [TrialResult of trial 0, 1, ...]}.

    ``workers`` = 1 with the process backend runs in this process (no pool). ``address``
    (Ray only) joins an existing cluster instead of starting a local one with ``workers``
    CPUs. ``progress(n)`` is called as n more trials finish. ``worker_cpu`` (a pool only):
    filled with {worker pid: (its start-up CPU seconds, its CPU seconds from its start to
    its last batch, the wall seconds from the pool's start to its last batch's result)}.
    """
    check_execution(workers, backend, address)
    progress = progress or (lambda n: None)
    jobs = plan.jobs()
    if backend == "ray":
        done = _run_ray(plan, jobs, workers, address, progress)
    elif workers == 1:
        done = []
        with one_blas_thread():
            for label, k in jobs:
                done.append((label, k, plan.run(label, k)))
                progress(1)
    else:
        done = _run_pool(plan, jobs, workers, progress, {} if worker_cpu is None else worker_cpu)
    results = {label: [None] * plan.trials for label in plan.rows}
    for label, k, r in done:
        results[label][k] = r
    return results


def cpu_accounting(driver_before_trials: float, worker_cpu: dict) -> dict:
    """The JSON's CPU accounting of a run (a shared machine's wall clock says little):
    ``cpu_s``, this process's CPU seconds before the trials (``driver_before_trials``) and up
    to now (its own batches included), each pool process's start-up (its interpreter,
    imports and the plan) and its whole CPU up to its last batch; ``workers_done_s``, when
    (wall seconds from the pool's start) each worker's last batch came back: how evenly
    the workers ended (``run_plan``'s ``worker_cpu``)."""
    per_worker = sorted(worker_cpu.values())
    return {
        "cpu_s": {
            "driver_before_trials": round(driver_before_trials, 3),
            "driver": round(time.process_time(), 3),
            "worker_start": [round(c[0], 3) for c in per_worker],
            "workers": [round(c[1], 3) for c in per_worker],
        },
        "workers_done_s": [round(c[2], 3) for c in per_worker],
    }


def batches(jobs: list, workers: int) -> list:
    """Batches that shrink as the jobs run out (guided self-scheduling): each takes
    1 / (4 workers) of the jobs not yet batched, so the first are large (few messages) and
    the last are single trials, which keep every worker busy until the end. Equal batches
    of 1 / (8 workers) of the jobs, row by row, left one worker running a batch of the
    slowest row (37 infogain trials, about 4 s) while the other had finished."""
    out, i, n = [], 0, len(jobs)
    while i < n:
        size = max(1, (n - i) // (4 * workers))
        out.append(jobs[i : i + size])
        i += size
    return out


# The plan of this pool worker, set once by the pool's initializer, and the worker's CPU
# seconds when it was ready (its start-up: the interpreter, the imports, the plan).
_WORKER_PLAN: BenchPlan | None = None
_WORKER_READY_CPU = 0.0


def _init_worker(plan: BenchPlan) -> None:
    global _WORKER_PLAN, _WORKER_READY_CPU
    exit_with_parent()  # a killed driver's workers stop, not at the end of their batch
    _WORKER_PLAN = plan
    _WORKER_READY_CPU = time.process_time()


def _run_in_worker(batch: list) -> tuple:
    """(this worker's pid, (its start-up CPU seconds, its CPU seconds so far), the batch's
    results)."""
    out = _WORKER_PLAN.run_batch(batch)
    return os.getpid(), (_WORKER_READY_CPU, time.process_time()), out


#: BLAS thread counts a pool's workers start with, unless the caller's environment sets
#: them: N workers already keep N cores busy, and OpenBLAS's own threads (one per core in
#: each worker) only oversubscribe them. 100 audio_socket trials of alg1, probabilistic
#: and infogain on 2 cores: 11.9 s with 2 workers as they were, 8.1 s with one thread each
#: (12.4 s in one process).
WORKER_BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def one_blas_thread():
    """This process's BLAS at one thread while the trials run, unless the caller's environment
    chose (WORKER_BLAS_THREADS' variables): the trials' small products gain nothing from
    OpenBLAS's thread per core, which only spins. 200 audio_socket trials of alg1,
    probabilistic and infogain in one process on 2 idle cores: 19.1-20.2 s wall (19 s CPU)
    with one thread, 22.8-26.1 s (42-47 s CPU) with two (docs/benchmarks.md)."""
    if any(k in os.environ for k in WORKER_BLAS_THREADS):
        return nullcontext()
    return threadpool_limits(limits=1)


@contextmanager
def worker_environment():
    """The environment the pool's workers are spawned with (WORKER_BLAS_THREADS added
    where unset, and this driver's pid, with which they end: core.parent_watch); the
    caller's environment is restored on exit."""
    added = {k: v for k, v in WORKER_BLAS_THREADS.items() if k not in os.environ}
    added[DRIVER_PID_ENV] = str(os.getpid())
    before = {k: os.environ[k] for k in added if k in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)
        os.environ.update(before)


#: Batches queued for each pool worker beyond the one it runs: the driver runs batches too,
#: and a worker must not run dry while the driver is inside one (``batches`` shrink by about
#: 1 / (4 workers) each, so two queued outlast the driver's next).
QUEUED_PER_WORKER = 2


def _run_pool(plan, jobs, workers, progress, worker_cpu) -> list:
    """``workers`` - 1 pool processes and this one share the batches. The driver has its
    imports, the map and the methods' first builds (the parameter checks) behind it when
    the trials start, so it runs batches at once while the pool's workers start (about 2 s
    each: the interpreter, the imports, numba's kernels; docs/benchmarks.md). Its BLAS runs
    one thread meanwhile, as the workers' do (WORKER_BLAS_THREADS)."""
    # spawn, not fork: the caller may hold threads (tqdm's monitor), which fork does not copy
    ctx = get_context("spawn")
    todo, done, pending, t0 = deque(batches(jobs, workers)), [], set(), time.perf_counter()

    def collect(finished) -> None:
        for f in finished:
            pid, (start_cpu, cpu_s), out = f.result()
            worker_cpu[pid] = (start_cpu, cpu_s, time.perf_counter() - t0)
            done.extend(out)
            progress(len(out))

    with (
        one_blas_thread(),  # (before worker_environment sets the variables it looks for)
        worker_environment(),
        ProcessPoolExecutor(
            max_workers=min(workers - 1, len(jobs)),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(plan,),
        ) as pool,
    ):
        while todo or pending:
            while todo and len(pending) < QUEUED_PER_WORKER * (workers - 1):
                pending.add(pool.submit(_run_in_worker, todo.popleft()))
            if todo:  # the driver's own batch, then whatever the workers have returned
                out = plan.run_batch(todo.popleft())
                done.extend(out)
                progress(len(out))
            finished, pending = wait(pending, 0 if todo else None, FIRST_COMPLETED)
            collect(finished)
    return done


class _PlanHolder:
    """A Ray actor's state: the plan, fetched from the object store once per actor."""

    def __init__(self, plan: BenchPlan):
        self.plan = plan

    def run_batch(self, batch: list) -> list:
        return self.plan.run_batch(batch)


#: Ray's system settings for the local instance that --backend ray starts without --address.
#: Ray runs its workers at niceness 15 by default, so that a cluster's own services stay
#: responsive. Here the workers ARE the job, and the driver only waits on them. Under other
#: load they got about 5 % of a core each: 12 audio_socket trials, with two busy loops
#: beside them on this 2-core machine, took 59 s at niceness 15 and 10 s at the driver's.
LOCAL_RAY_SYSTEM_CONFIG = {"worker_niceness": 0}


def start_local_ray(workers: int) -> None:
    """A new local Ray instance with ``workers`` CPUs, whose workers run at this process's
    priority (LOCAL_RAY_SYSTEM_CONFIG)."""
    import ray

    # "local": a new instance, even when this machine runs a cluster (ray start), which a
    # bare ray.init() would join
    ray.init(
        address="local",
        num_cpus=workers,
        include_dashboard=False,
        log_to_driver=False,
        _system_config=LOCAL_RAY_SYSTEM_CONFIG,
    )


@contextmanager
def ray_session(workers: int, address: str | None):
    """Ray, connected: a new local instance with ``workers`` CPUs (``address`` None) or the
    cluster at ``address``, unless this process is connected already; yields the ``ray``
    module and disconnects on exit what it connected."""
    import ray  # heavy optional dependency (seconds to import): only for --backend ray

    started = not ray.is_initialized()
    if started:
        if address is None:
            start_local_ray(workers)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def _run_ray(plan, jobs, workers, address, progress) -> list:
    from ray.util import ActorPool

    with ray_session(workers, address) as ray:
        n_actors = int(ray.cluster_resources().get("CPU", workers)) if address else workers
        n_actors = max(1, min(n_actors, len(jobs)))
        plan_ref = ray.put(plan)  # once; every actor reads it from the object store
        holder = ray.remote(num_cpus=1)(_PlanHolder)
        pool = ActorPool([holder.remote(plan_ref) for _ in range(n_actors)])
        done = []
        for out in pool.map_unordered(lambda a, b: a.run_batch.remote(b), batches(jobs, n_actors)):
            done.extend(out)
            progress(len(out))
        return done
