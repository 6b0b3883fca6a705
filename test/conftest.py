"""Shared pytest setup for every test module (keep generic; tests of all issues live beside it).

- Two tiers. ``SECOND_TIER`` below, the one place that says which tests are in the second,
  marks them ``slow``: scripts/test.sh runs ``-m "not slow"`` (the default tier, a few
  minutes); ``scripts/test.sh -m slow`` runs the second tier, ``scripts/test.sh --all`` both
  (.ci/run runs both). Also registers the ``property`` marker (every hypothesis test carries
  it: ``scripts/test.sh -m property``).
- Hypothesis profiles: ``ci``, the default (scripts/test.sh, .ci/run, plain pytest), is
  derandomized with no example database, so every run and every fresh clone checks the same
  examples; ``explore`` draws new ones and is chosen by ``--hypothesis-seed=N`` (reproducible
  for that N). ``--hypothesis-profile`` picks either explicitly.
- Forces ROS discovery onto loopback for this process and every child it starts.
- ``ros_domain_id`` fixture: a ROS_DOMAIN_ID no other process on this machine holds (reserved
  by touch_localizer/processes/domain_ids.py, which ``sim_bench --workers``, demo.sh and every
  console script use too). While held it is listed in os.environ's TOUCH_ROS_DOMAINS_HELD, so
  the console scripts a test starts run on it without registering it again.
- ``ros_env`` fixture: an environment dict for child processes (LOCALHOST, that domain).
- ``rclpy_context`` fixture: a fresh rclpy Context on that domain, shut down afterwards.
- ``spin_until`` fixture: ``spin_until(executor, predicate, timeout)`` spins with a deadline.
"""

import os
import time
from pathlib import Path

import pytest
from helpers import end_leaks
from hypothesis import settings

from touch_localizer.processes.domain_ids import claim_domain_id, mark_held

# Reproducible: the same examples on every run and machine (a test's own max_examples stays).
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
# Exploration: new examples for each --hypothesis-seed; nothing stored between runs either.
settings.register_profile("explore", derandomize=False, database=None, print_blob=True)

# Discovery stays on this machine for the test process and everything it starts.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


TEST_DIR = Path(__file__).resolve().parent

#: The second tier: each test here starts several of our processes together (a demo, the
#: MuJoCo sim with the executor or the localizer, touch-commission against the sim), a ray
#: cluster, a colcon build or a fresh set-up. Keys are paths relative to test/: a folder
#: ("e2e/"), a file, or "file::test_name" (every parametrization of that test). The default
#: tier keeps the unit, method, bench (the results reference too) and replay tests and a ROS
#: smoke set: the localizer's action plumbing with a stand-in method (ros/), touch_executor
#: against a spring arm (ros/), sim_node's targets, faults and insertion (sim/), messages and
#: actions across processes and every node started and stopped as a console script (env/).
SECOND_TIER = {
    "e2e/": "several of our processes end to end (demo.sh, the sim, the executor)",
    "env/test_env_colcon.py::test_colcon_build_of_the_workspace": "a colcon build",
    "env/test_env_setup.py::test_setup_fresh_idempotent_broken_and_changed_interfaces": "setup.sh",
    "env/test_your_part.py::test_the_walkthrough_builds_looks_at_and_benchmarks_the_part": (
        "two map builds, a render and 20 bench trials (226 s at load 12)"
    ),
    "env/test_your_part.py::test_the_whole_walkthrough_ends_with_a_demo_on_the_part": "a demo",
    "bench/test_parallel.py::test_ray_local_gives_the_results_of_one_worker": "a ray cluster",
    "bench/test_parallel.py::test_local_ray_workers_run_at_the_drivers_priority": "a ray cluster",
}


def _in_second_tier(path: str, name: str) -> bool:
    return name in SECOND_TIER or any(
        path == key or (key.endswith("/") and path.startswith(key)) for key in SECOND_TIER
    )


def _tier_key(item) -> tuple[str, str]:
    path = Path(str(item.path)).resolve().relative_to(TEST_DIR).as_posix()
    return path, f"{path}::{getattr(item, 'originalname', item.name)}"


@pytest.hookimpl(tryfirst=True)  # before -m deselects: the marks must be there by then
def pytest_collection_modifyitems(config, items):
    """Mark the second tier ``slow``. An entry naming a test its module does not define is an
    error: a renamed test would otherwise move to the default tier unnoticed."""
    modules = {}
    for item in items:
        path, name = _tier_key(item)
        modules[path] = getattr(item, "module", None)
        if _in_second_tier(path, name):
            item.add_marker(pytest.mark.slow)
    stale = [
        key
        for key in SECOND_TIER
        if "::" in key
        and key.split("::")[0] in modules
        and not hasattr(modules[key.split("::")[0]], key.split("::")[1])
    ]
    if stale:
        raise pytest.UsageError(f"test/conftest.py SECOND_TIER names no test: {stale}")


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "slow: the second tier (test/conftest.py SECOND_TIER); scripts/test.sh --all or -m slow",
    )
    config.addinivalue_line(
        "markers", "property: a property-based (hypothesis) test; scripts/test.sh -m property"
    )
    # Before collection, so the settings objects the test modules create inherit the profile.
    if config.getoption("hypothesis_profile", None) is None:
        explore = config.getoption("hypothesis_seed", None) is not None
        settings.load_profile("explore" if explore else "ci")


def _held_domain():
    """Reserve a domain; list it as held for this process's children until released. A test
    that leaves processes on it fails (they are killed before the domain is released)."""
    domain, release = claim_domain_id()
    mark_held(os.environ, domain)
    try:
        yield domain
    finally:
        mark_held(os.environ, domain, held=False)
        leaks = end_leaks(domain)
        release()
    if leaks:
        pytest.fail(f"left processes on ROS domain {domain} (killed): {leaks}")


@pytest.fixture
def ros_domain_id():
    """A ROS_DOMAIN_ID for this test alone (held until the test ends)."""
    yield from _held_domain()


@pytest.fixture
def ros_env(ros_domain_id):
    """Environment for child processes of this test: LOCALHOST discovery, this test's domain."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(ros_domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def rclpy_context(ros_domain_id):
    """A fresh rclpy Context on this test's domain; shut down after the test."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    yield context
    rclpy.try_shutdown(context=context)


def _spin_until(executor, predicate, timeout, step=0.05):
    """Spin ``executor`` until ``predicate()`` holds or ``timeout`` s pass; return predicate()."""
    deadline = time.monotonic() + timeout
    while not predicate():
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return bool(predicate())
        executor.spin_once(timeout_sec=min(step, remaining))
    return True


@pytest.fixture
def spin_until():
    """``spin_until(executor, predicate, timeout) -> bool``: spin with a deadline, never sleep."""
    return _spin_until


@pytest.fixture(scope="module")
def module_ros_domain_id():
    """A ROS_DOMAIN_ID held by one test module for all its tests: for a module-scoped fixture
    that keeps ROS nodes up across tests (one harness, one recording)."""
    yield from _held_domain()


@pytest.fixture(scope="module")
def socket():
    """The shipped audio socket map (maps/audio_socket.yaml), loaded once per test module."""
    from touch_localizer.core.region_map import load_map

    return load_map("audio_socket")
