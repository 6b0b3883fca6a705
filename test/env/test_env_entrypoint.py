"""Every rclpy process shares one main() body (touch_localizer.ros.entrypoint): no other module
initialises the process-wide rclpy context, installs signal handlers or spins by itself."""

from __future__ import annotations

import ast
import signal
from pathlib import Path

import pytest

from touch_localizer.ros.entrypoint import StopRequest

SRC = Path(__file__).resolve().parents[2] / "src"
ENTRYPOINT = SRC / "touch_localizer" / "ros" / "entrypoint.py"
# Not a node's main(): a benchmark driver that starts the nodes as processes and steps its own
# loop against a deadline (Ctrl-C must interrupt it at once).
DRIVERS = {SRC / "touch_sim_fr3" / "ros" / "executor_bench.py"}


def calls(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            yield ast.unparse(node.func), {k.arg for k in node.keywords}, node.lineno


def offending(path: Path) -> list[str]:
    out = []
    for name, keywords, line in calls(path):
        global_init = name == "rclpy.init" and "context" not in keywords
        if global_init or name in ("signal.signal", "rclpy.spin"):
            out.append(f"{path.relative_to(SRC)}:{line}: {name}")
    return out


def test_only_the_entrypoint_inits_rclpy_handles_signals_and_spins():
    paths = [p for p in sorted(SRC.rglob("*.py")) if p != ENTRYPOINT and p not in DRIVERS]
    found = [f for p in paths for f in offending(p)]
    assert not found, "use touch_localizer.ros.entrypoint (run_node / init_rclpy): " + str(found)
    assert offending(ENTRYPOINT), "the checker must see the entry point's own calls"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stop_signal_sets_the_flag_and_names_the_exit_code(sig, code):
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        stop = StopRequest().install()
        assert not stop.is_set() and stop.exit_code == 0
        signal.raise_signal(sig)
        assert stop.wait(5.0) and stop.exit_code == code and stop.signal_name == sig.name
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
