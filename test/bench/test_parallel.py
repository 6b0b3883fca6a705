"""touch-bench in parallel: a process pool and a local Ray instance give the results of
--workers 1 trial for trial; sweeps; Ray is imported only for --backend ray."""

import json
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import pytest

import touch_localizer.cli.bench as bench_cli
from touch_localizer.bench.parallel import (
    WORKER_BLAS_THREADS,
    batches,
    one_blas_thread,
    start_local_ray,
    worker_environment,
)

SMALL = ["--map", "audio_socket", "--methods", "alg1,infogain", "--trials", "6", "--seed", "4"]


def _timeless(doc: dict) -> dict:
    """The JSON without what may differ between runs: timings and how the trials ran."""
    doc = dict(doc)
    doc.pop("execution")
    doc["results"] = {
        row: {k: v for k, v in r.items() if not k.endswith(("_ms_p50", "_ms_p95"))}
        for row, r in doc["results"].items()
    }
    return doc


def _bench(tmp_path, name: str, *extra) -> dict:
    out = tmp_path / f"{name}.json"
    assert bench_cli.main(SMALL + ["--no-progress", "--json", str(out), *extra]) == 0
    return json.loads(out.read_text())


def test_two_workers_give_the_results_of_one(tmp_path):
    one = _bench(tmp_path, "one", "--workers", "1")
    two = _bench(tmp_path, "two", "--workers", "2")
    assert two["execution"]["workers"] == 2 and one["execution"]["workers"] == 1
    # the driver runs batches beside one pool process, whose CPU is accounted apart
    assert len(two["execution"]["cpu_s"]["workers"]) == 1
    assert one["execution"]["cpu_s"]["workers"] == [] and one["execution"]["cpu_s"]["driver"] > 0
    for row in ("alg1", "infogain"):
        assert two["results"][row]["per_trial"] == one["results"][row]["per_trial"]
        assert two["results"][row]["update_ms_p50"] > 0  # measured in the workers
    assert _timeless(two) == _timeless(one)


def test_batches_cover_every_job_once_in_order_and_shrink_to_single_trials():
    for n, workers in ((600, 2), (7, 3), (1, 4), (100, 1)):
        jobs = list(range(n))
        out = batches(jobs, workers)
        assert [j for b in out for j in b] == jobs
        sizes = [len(b) for b in out]
        assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
        assert sizes[0] == max(1, n // (4 * workers))
    assert len(batches(list(range(600)), 2)) < 60  # few messages: 600 trials in 44 batches


def test_pool_workers_start_with_one_blas_thread_unless_the_caller_chose(monkeypatch):
    """N workers keep N cores busy: OpenBLAS threads per worker would oversubscribe them.
    A thread count the caller set is kept, and the caller's environment is restored."""
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    with worker_environment():
        with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool:
            seen = [
                pool.submit(os.getenv, k).result()
                for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
            ]
    assert seen == ["1", "3"]
    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"


def test_ray_local_gives_the_results_of_one_worker(tmp_path):
    one = _bench(tmp_path, "one", "--workers", "1")
    ray_doc = _bench(tmp_path, "ray", "--workers", "2", "--backend", "ray")
    assert ray_doc["execution"]["backend"] == "ray"
    assert _timeless(ray_doc) == _timeless(one)


def test_local_ray_workers_run_at_the_drivers_priority():
    """Ray's default (niceness 15) starved the trials whenever anything else was running."""
    import ray

    start_local_ray(1)
    try:
        worker_nice = ray.get(ray.remote(lambda: os.nice(0)).remote())
    finally:
        ray.shutdown()
    assert worker_nice == os.nice(0)


def test_cli_and_process_pool_do_not_import_ray():
    code = (
        "import sys, touch_localizer.cli.bench as b\n"
        "assert 'ray' not in sys.modules, 'importing the CLI imported ray'\n"
        "rc = b.main(['--map', 'audio_socket', '--methods', 'alg1', '--trials', '2',"
        " '--workers', '2', '--no-progress'])\n"
        "assert rc == 0 and 'ray' not in sys.modules, 'a process-pool run imported ray'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_sweep_grid_rows_json_and_plot(tmp_path):
    plots = tmp_path / "plots"
    doc = _bench(
        tmp_path,
        "sweep",
        "--workers",
        "2",
        "--sweep",
        "infogain.n_samples=8,32",
        "--sweep",
        "height_noise=0,0.0001",
        "--plots",
        str(plots),
    )
    rows = doc["sweep"]["rows"]
    # alg1: one row per knob value; infogain: the whole 2 x 2 grid
    assert set(rows) == {
        "alg1[height_noise=0]",
        "alg1[height_noise=0.0001]",
        "infogain[n_samples=8,height_noise=0]",
        "infogain[n_samples=8,height_noise=0.0001]",
        "infogain[n_samples=32,height_noise=0]",
        "infogain[n_samples=32,height_noise=0.0001]",
    }
    assert set(doc["results"]) == set(rows)
    assert rows["infogain[n_samples=32,height_noise=0]"]["values"] == {
        "infogain.n_samples": 32,
        "height_noise": 0,
    }
    for label, r in rows.items():
        t = [p["touches"] for p in doc["results"][label]["per_trial"]]
        assert r["touches_mean"] == pytest.approx(sum(t) / len(t))
        assert min(t) <= r["touches_p95"] <= max(t)
    assert (plots / "sweep_touches.png").stat().st_size > 0
    # a sweep row is the same trials as the plain run with that parameter
    plain = _bench(tmp_path, "plain", "--workers", "1", "--param", "infogain.n_samples=8")
    assert (
        doc["results"]["infogain[n_samples=8,height_noise=0]"]["per_trial"]
        == plain["results"]["infogain"]["per_trial"]
    )


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--workers", "0"], "--workers must be >= 1"),
        (["--address", "auto"], "--address needs --backend ray"),
        (["--sweep", "infogain.n_samples"], "expected PARAM=V1,V2"),
        (["--sweep", "alg9.x=1,2"], "not in --methods"),
        (["--sweep", "noise=1,2"], "oracle knob"),
        (["--sweep", "infogain.bogus=1,2"], "valid parameters"),
        (["--sweep", "height_noise=0,0"], "repeated value"),
        (["--sweep", "infogain.n_samples=8,16", "--param", "infogain.n_samples=4"], "--param"),
    ],
)
def test_parallel_and_sweep_user_errors(extra, needle, capsys):
    assert bench_cli.main(SMALL + ["--no-progress", *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_trials_in_this_process_run_one_blas_thread_unless_the_caller_chose(monkeypatch):
    """OpenBLAS's thread per core only spins on the trials' small products (docs/benchmarks.md):
    run_plan's in-process trials and the driver's batches get one, unless the caller set a
    count; outside, the count is as it was."""
    import numpy  # noqa: F401 (loads OpenBLAS, whose threads threadpoolctl reports)
    from threadpoolctl import threadpool_info

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    for k in WORKER_BLAS_THREADS:
        monkeypatch.delenv(k, raising=False)
    with one_blas_thread():
        assert blas_threads() and set(blas_threads()) == {1}
    assert blas_threads() == before
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    with one_blas_thread():
        assert blas_threads() == before
